#include "data/prediction_accumulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {
constexpr std::size_t kBlockRows = 1024;
}

PredictionAccumulator::PredictionAccumulator(std::size_t points, int clusters, std::vector<std::uint16_t> expectedCover,
                                             std::size_t maxLiveFloats)
    : points_(points), clusters_(clusters), expected_(std::move(expectedCover)) {
  if (clusters < 1) throw Error("prediction: the number of clusters must be >= 1");
  if (!expected_.empty() && expected_.size() != points)
    throw Error("prediction: " + std::to_string(expected_.size()) + " cover counts for " + std::to_string(points) +
                " points");
  maxRows_ = std::max<std::size_t>(1, maxLiveFloats / std::size_t(clusters));
  rowOf_.assign(points, -1);
  result_.cluster.assign(points, -1);
  result_.covered.assign(points, 0);
  result_.margin.assign(points, std::numeric_limits<float>::quiet_NaN());
  result_.confidence.assign(points, std::numeric_limits<float>::quiet_NaN());
}

PredictionAccumulator::~PredictionAccumulator() = default;

float* PredictionAccumulator::allocateRow(std::uint32_t point) {
  std::int32_t row;
  if (!freeRows_.empty()) {
    row = freeRows_.back();
    freeRows_.pop_back();
  } else {
    if (allocatedRows_ >= maxRows_)
      throw Error("prediction: more than " + std::to_string(maxRows_) + " points (" + std::to_string(clusters_) +
                  " clusters each) waiting for their last cylinder; give the grid cover counts and visit the "
                  "grid cylinders in spatial order, or raise the memory cap");
    if (allocatedRows_ % kBlockRows == 0)
      blocks_.push_back(std::make_unique<float[]>(kBlockRows * std::size_t(clusters_)));
    row = std::int32_t(allocatedRows_++);
  }
  rowOf_[point] = row;
  float* sums = blocks_[std::size_t(row) / kBlockRows].get() + (std::size_t(row) % kBlockRows) * std::size_t(clusters_);
  std::fill_n(sums, clusters_, 0.0f);
  peakRows_ = std::max(peakRows_, ++liveRows_);
  return sums;
}

void PredictionAccumulator::finalise(std::uint32_t point) {
  const std::int32_t row = rowOf_[point];
  const float* sums = blocks_[std::size_t(row) / kBlockRows].get() + (std::size_t(row) % kBlockRows) * std::size_t(clusters_);
  // First maximum: ties to the smallest cluster id.
  const int best = int(std::max_element(sums, sums + clusters_) - sums);
  float second = -std::numeric_limits<float>::infinity();
  for (int k = 0; k < clusters_; ++k)
    if (k != best) second = std::max(second, sums[k]);
  result_.cluster[point] = best;
  result_.margin[point] = clusters_ == 1 ? 0.0f : (sums[best] - second) / float(result_.covered[point]);
  result_.confidence[point] = std::exp(sums[best] / float(result_.covered[point]));
  rowOf_[point] = -1;
  freeRows_.push_back(row);
  --liveRows_;
}

void PredictionAccumulator::add(const std::uint32_t* pointIndex, std::size_t n, const float* logProbs) {
  if (finished_) throw Error("prediction: add() after finish()");
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t p = pointIndex[r];
    if (p >= points_) throw Error("prediction: point index " + std::to_string(p) + " out of range");
    float* sums = rowOf_[p] < 0 ? allocateRow(p)
                                : blocks_[std::size_t(rowOf_[p]) / kBlockRows].get() +
                                      (std::size_t(rowOf_[p]) % kBlockRows) * std::size_t(clusters_);
    const float* lp = logProbs + r * std::size_t(clusters_);
    for (int k = 0; k < clusters_; ++k) sums[k] += lp[k];
    const std::uint32_t seen = ++result_.covered[p];
    if (expected_.empty()) continue;
    if (seen > expected_[p])
      throw Error("prediction: point " + std::to_string(p) + " seen by more cylinders (" + std::to_string(seen) +
                  ") than its cover count (" + std::to_string(expected_[p]) + ")");
    if (seen == expected_[p]) finalise(p);
  }
}

CloudPrediction PredictionAccumulator::finish() {
  if (finished_) throw Error("prediction: finish() called twice");
  for (std::uint32_t p = 0; p < points_; ++p)
    if (rowOf_[p] >= 0) finalise(p);
  finished_ = true;
  blocks_.clear();
  freeRows_.clear();
  return std::move(result_);
}

std::vector<std::int32_t> transferToRawPoints(const CloudPrediction& prediction, const float* dl0Xyz,
                                              const float* rawXyz, const std::vector<std::uint32_t>& voxelOfRaw) {
  const std::size_t voxels = prediction.cluster.size();
  std::vector<std::int32_t> out(voxelOfRaw.size(), -1);
  std::vector<std::uint32_t> uncovered;
  for (std::size_t i = 0; i < voxelOfRaw.size(); ++i) {
    if (voxelOfRaw[i] >= voxels) throw Error("prediction: raw point " + std::to_string(i) + " maps to no dl0 point");
    out[i] = prediction.cluster[voxelOfRaw[i]];
    if (out[i] < 0) uncovered.push_back(std::uint32_t(i));
  }
  if (uncovered.empty()) return out;
  std::vector<std::uint32_t> coveredIds;
  for (std::uint32_t v = 0; v < voxels; ++v)
    if (prediction.cluster[v] >= 0) coveredIds.push_back(v);
  if (coveredIds.empty()) return out;
  std::vector<float> coveredXyz(3 * coveredIds.size());
  for (std::size_t k = 0; k < coveredIds.size(); ++k) std::copy_n(dl0Xyz + 3 * std::size_t(coveredIds[k]), 3, &coveredXyz[3 * k]);
  const KdTree tree(coveredXyz.data(), coveredIds.size(), 3);
  std::vector<float> queries(3 * uncovered.size());
  for (std::size_t k = 0; k < uncovered.size(); ++k) std::copy_n(rawXyz + 3 * std::size_t(uncovered[k]), 3, &queries[3 * k]);
  const std::vector<std::uint32_t> nn = tree.nearestBatch(queries.data(), uncovered.size());
  for (std::size_t k = 0; k < uncovered.size(); ++k) out[uncovered[k]] = prediction.cluster[coveredIds[nn[k]]];
  return out;
}

}  // namespace dc3dcd
