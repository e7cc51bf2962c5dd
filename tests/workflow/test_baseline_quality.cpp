// The k-means baseline's result pinned on a seeded scene (bench_baseline_quality reports the
// figures at full size; this keeps them from drifting unnoticed): a 100 m simulated tile, seed 1,
// K = 50, k-means seed 1, raw features, clustered at dl0 = 1 m, scored after majority mapping.
#include "eval/eval_report.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

namespace {
struct Scores {
  std::vector<std::int32_t> clusters;
  double miouChange = 0, macc = 0;
};
Scores runBaseline() {
  CitySimOptions sim;
  sim.seed = 1;
  sim.size = 100;
  SimulatedPair s = simulateCityPair(sim);
  const std::vector<std::int32_t> truth = integerValues(s.epoch2, attr::ChangeLabel);
  EpochPair pair(std::move(s.epoch1), std::move(s.epoch2));
  BaselineOptions o;
  o.k = 50;
  o.seed = 1;
  const BaselineResult r = runKMeansBaseline(pair, o);
  const EvalReport e = evaluateClustering(r.clusterOfPoint, truth, ClassSchema::urb3dcd(), {50, true, 1, {}});
  return {r.clusterOfPoint, 100 * e.metrics.mIoUChange, 100 * e.metrics.mAcc};
}
}  // namespace

TEST_CASE("k-means baseline on the seeded 100 m scene: pinned mIoU_ch and mAcc, same seed same clusters") {
  const Scores a = runBaseline();
  std::printf("  mIoU_ch %.3f %%, mAcc %.3f %%\n", a.miouChange, a.macc);
  // Measured when pinned (the same with 1 and 2 threads); the tolerance absorbs compilers, not a
  // change of features, seeding or mapping.
  CHECK_NEAR(a.miouChange, 11.975, 1.0);
  CHECK_NEAR(a.macc, 28.961, 1.0);
  const Scores b = runBaseline();
  CHECK(a.clusters == b.clusters);
}
