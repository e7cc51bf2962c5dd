#include "dl_workflow/dcva_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "baselines/otsu.h"
#include "common/error.h"
#include "common/stopwatch.h"
#include "dl_workflow/dc3dcd_job.h"
#include "features/hand_crafted.h"
#include "predict/grid_pass.h"

namespace dc3dcd {

namespace {

// Below this share of the mean feature norm, a change-vector magnitude is float rounding.
constexpr double kRoundingShare = 1e-4;

// Epoch 2 as its own epoch 1: the same points, hand-crafted features dropped so that they are
// computed for this pair (they compare the two epochs).
EpochPair unchangedPair(const EpochPair& pair) {
  PointCloud e2 = pair.epoch2();
  for (int f = 0; f < kHandCraftedFeatures; ++f) e2.removeAttribute(featureName(f));
  PointCloud copy = e2;
  return EpochPair(std::move(copy), std::move(e2), pair.name2(), pair.name2());
}

}  // namespace

DcvaResult runDcva(ChangeSegmentationModel& model, const EpochPair& pair, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<EpochPair> pairs;
  pairs.push_back(pair);
  pairs.push_back(unchangedPair(pair));
  SubProgress preparing(progress, 0.0, 0.3), passing(progress, 0.3, 1.0);
  const TrainingData data =
      trainingDataFromPairs(std::move(pairs), {{"", "", "pair"}, {"", "", "unchanged"}}, model.config(), {}, preparing);
  const DatasetTile& real = data.dataset->tile(0);
  const std::size_t n = real.dl0Second.size();
  if (data.dataset->tile(1).dl0Second.size() != n) throw Error("DCVA: the two passes subsampled epoch 2 differently");
  const int dim = model.config().network.headWidth;
  std::vector<double> sum[2] = {std::vector<double>(n * std::size_t(dim), 0.0), std::vector<double>(n * std::size_t(dim), 0.0)};
  std::vector<std::uint32_t> count[2] = {std::vector<std::uint32_t>(n, 0), std::vector<std::uint32_t>(n, 0)};
  GridPassOptions pass;
  pass.logProbs = false;
  runGridPass(model, *data.dataset, identityOrder(data.dataset->gridCylinders().size()), pass,
              [&](const NetworkBatch& batch, const ModelOutput& out) {
                const std::vector<std::uint32_t> tile = tileOfRows(batch);
                for (std::size_t r = 0; r < tile.size(); ++r) {
                  const std::size_t i = batch.sourceIndex2[r];
                  for (int d = 0; d < dim; ++d) sum[tile[r]][i * std::size_t(dim) + std::size_t(d)] += out.features[r * std::size_t(dim) + std::size_t(d)];
                  ++count[tile[r]][i];
                }
              },
              passing);
  std::vector<float> voxelMagnitude(n, std::nanf(""));
  double normSum = 0, largest = 0;
  std::size_t covered = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!count[0][i] || !count[1][i]) continue;
    double s = 0, norm = 0;
    for (int d = 0; d < dim; ++d) {
      const std::size_t k = i * std::size_t(dim) + std::size_t(d);
      const double unchanged = sum[1][k] / count[1][i], v = sum[0][k] / count[0][i] - unchanged;
      s += v * v;
      norm += unchanged * unchanged;
    }
    voxelMagnitude[i] = float(std::sqrt(s));
    normSum += std::sqrt(norm);
    largest = std::max(largest, double(voxelMagnitude[i]));
    ++covered;
  }
  DcvaResult r;
  r.magnitude.resize(real.voxelOfRaw2.size());
  for (std::size_t p = 0; p < r.magnitude.size(); ++p) {
    r.magnitude[p] = voxelMagnitude[real.voxelOfRaw2[p]];
    r.uncoveredPoints += std::isnan(r.magnitude[p]);
  }
  // Otsu always splits; magnitudes that are all rounding (the two passes batch the same points
  // differently) are no change at all, not two classes of noise.
  const bool onlyRounding = covered > 0 && largest <= kRoundingShare * normSum / double(covered);
  r.threshold = onlyRounding ? largest : otsuThreshold(r.magnitude);
  r.changed = changedAbove(r.magnitude, r.threshold);
  r.seconds = secondsSince(t0);
  return r;
}

}  // namespace dc3dcd
