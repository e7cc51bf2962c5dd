// Benchmark (label bench): the city simulator at the default size, seeds 1, 2, 3, and varied pairs
// (--vary 1-8 on 150 m tiles and sized for 125 k epoch-2 points): what it generated and how long
// it took (wall and CPU), one JSON line per pair.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>

#include "sim/city_simulator.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

void timed(const CitySimOptions& o, nlohmann::json j) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  const SimulatedPair p = simulateCityPair(o);
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s\n", p.description.c_str());
  j.update({{"bench", "city_simulator"}, {"seed", o.seed}, {"size_m", p.options.size},
            {"points_epoch1", p.epoch1.size()}, {"points_epoch2", p.epoch2.size()}, {"wall_s", s}, {"cpu_s", cpu},
            {"threads", omp_get_max_threads()}});
  std::printf("%s\n", j.dump().c_str());
  CHECK(p.epoch1.size() > 0 && p.epoch2.size() > 0);
}

}  // namespace

TEST_CASE("simulator: seeds 1, 2, 3 at the default size") {
  for (std::uint64_t seed : {1, 2, 3}) {
    CitySimOptions o;
    o.seed = seed;
    timed(o, nlohmann::json::object());
  }
}

TEST_CASE("simulator: varied pairs, 150 m and sized for 125 k epoch-2 points") {
  for (std::uint64_t vary = 1; vary <= 8; ++vary) {
    CitySimOptions o;
    o.size = 150;
    timed(variedCitySimOptions(vary, o), {{"vary", vary}});
    o.targetPoints2 = 125000;
    timed(variedCitySimOptions(vary, o), {{"vary", vary}, {"target_points2", o.targetPoints2}});
  }
}
