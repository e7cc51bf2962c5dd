// Benchmark (label bench): quality of the k-means baseline on three simulated scenes — mIoU_ch and
// mAcc after majority mapping, for K = 50 and K = 1000, mean and spread over 5 k-means seeds, with
// raw and with standardised features. Clusters the dl0 (1 m) points, as the workflow does.
// One JSON line per (scene, K, scaling).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "eval/eval_report.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

namespace {

struct Spread {
  double mean = 0, sd = 0, min = 1e9, max = -1e9;
};
Spread spread(const std::vector<double>& v) {
  Spread s;
  for (double x : v) {
    s.mean += x / double(v.size());
    s.min = std::min(s.min, x);
    s.max = std::max(s.max, x);
  }
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / double(std::max<std::size_t>(v.size() - 1, 1));
  s.sd = std::sqrt(s.sd);
  return s;
}

}  // namespace

TEST_CASE("k-means baseline quality on simulated scenes") {
  for (std::uint64_t scene : {1, 2, 3}) {
    CitySimOptions sim;
    sim.seed = scene;
    SimulatedPair s = simulateCityPair(sim);
    const std::vector<std::int32_t> truth = integerValues(s.epoch2, attr::ChangeLabel);
    EpochPair pair(std::move(s.epoch1), std::move(s.epoch2));
    const auto t0 = std::chrono::steady_clock::now();
    ensureFeatureChannels(pair, {});
    const double featureSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (int k : {50, 1000}) {
      for (bool standardize : {false, true}) {
        std::vector<double> miou, macc;
        double clusterSeconds = 0;
        for (std::uint64_t seed = 1; seed <= 5; ++seed) {
          BaselineOptions o;
          o.k = k;
          o.seed = seed;
          o.standardize = standardize;
          EpochPair copy = pair;
          const BaselineResult r = runKMeansBaseline(copy, o);
          clusterSeconds += r.clusterSeconds;
          const EvalReport e = evaluateClustering(r.clusterOfPoint, truth, ClassSchema::urb3dcd(), {k, true, seed, {}});
          miou.push_back(100 * e.metrics.mIoUChange);
          macc.push_back(100 * e.metrics.mAcc);
        }
        const Spread m = spread(miou), a = spread(macc);
        nlohmann::json j = {{"bench", "kmeans_baseline_quality"}, {"scene_seed", scene}, {"k", k},
                            {"features", standardize ? "standardized" : "raw"}, {"clustered", "dl0 1 m"},
                            {"points", truth.size()}, {"miou_ch_mean", m.mean}, {"miou_ch_sd", m.sd},
                            {"miou_ch_min", m.min}, {"miou_ch_max", m.max}, {"macc_mean", a.mean},
                            {"macc_sd", a.sd}, {"feature_s", featureSeconds}, {"kmeans_s_mean", clusterSeconds / 5}};
        std::printf("%s\n", j.dump().c_str());
        std::fflush(stdout);
        // The figures themselves are pinned in tests/workflow/test_baseline_quality.cpp; here only
        // what makes them meaningless (a NaN from an empty class, a score outside 0..100) fails.
        CHECK(std::isfinite(m.mean) && m.min >= 0 && m.max <= 100);
        CHECK(std::isfinite(a.mean) && a.min >= 0 && a.max <= 100);
      }
    }
  }
}
