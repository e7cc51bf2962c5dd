#include <chrono>
#include <cstdio>

#include "sim/city_simulator.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("smoke") {
  CitySimOptions o;
  o.seed = 1;
  o.surfaceAttribute = true;
  auto t0 = std::chrono::steady_clock::now();
  SimulatedPair p = simulateCityPair(o);
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s\n%.3f s\n", p.description.c_str(), s);
}
