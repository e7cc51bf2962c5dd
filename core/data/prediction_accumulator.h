// Whole-cloud prediction (reference-method.md §1.9): per epoch-2 dl0 point, the K
// log-probabilities of every grid cylinder that contains it are summed; the predicted cluster is
// the argmax of the sum (ties to the smallest id), only for points covered at least once. Then
// every raw point takes the prediction of its own dl0 voxel.
//
// Memory: an exact argmax of the sum needs all K sums of a point until its last covering cylinder
// is done (K = 1000 and 1e6 points would be 4 GB as one dense buffer). Rows of K floats are
// therefore allocated on a point's first visit and — when the expected cover counts are given
// (CylinderDataset::gridCoverCounts) — finalised and recycled as soon as the point has seen all
// its cylinders. Visiting the grid in spatial order (CylinderDataset::gridCylinders(), x-major)
// keeps only a strip ~2.5 r wide alive. Without cover counts every visited point stays alive until
// finish(). Either way, more live floats than `maxLiveFloats` is an Error (not a silent swap).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace dc3dcd {

struct CloudPrediction {
  std::vector<std::int32_t> cluster;   // per dl0 point: argmax cluster, −1 when never covered
  std::vector<std::uint32_t> covered;  // per dl0 point: number of cylinders that contained it
  // Per dl0 point: (largest − second largest summed log-probability) / covered, i.e. the mean
  // per-cylinder log-probability margin of the winner — a confidence the studio sorts by. 0 when
  // K = 1, NaN when never covered.
  std::vector<float> margin;
  // Per dl0 point: exp(summed log-probability of the winner / covered), the geometric mean of its
  // probability over the cylinders (a supervised model's per-point confidence); NaN when never
  // covered.
  std::vector<float> confidence;
};

class PredictionAccumulator {
 public:
  // `points` dl0 points of one tile's epoch 2, `clusters` K. `expectedCover` empty or one count
  // per point. Default cap: 2.5e8 floats (1 GB).
  PredictionAccumulator(std::size_t points, int clusters, std::vector<std::uint16_t> expectedCover = {},
                        std::size_t maxLiveFloats = 250'000'000);
  ~PredictionAccumulator();

  // Adds one cylinder's (or several cylinders') log-probabilities: row r of `logProbs` ([n, K],
  // row-major) belongs to dl0 point pointIndex[r].
  void add(const std::uint32_t* pointIndex, std::size_t n, const float* logProbs);

  // Finalises every point still alive and returns the prediction; the accumulator is spent.
  CloudPrediction finish();

  int clusters() const { return clusters_; }
  std::size_t livePoints() const { return liveRows_; }
  std::size_t peakLivePoints() const { return peakRows_; }

 private:
  float* allocateRow(std::uint32_t point);
  void finalise(std::uint32_t point);

  std::size_t points_;
  int clusters_;
  std::vector<std::uint16_t> expected_;
  std::size_t maxRows_;
  std::vector<std::int32_t> rowOf_;  // live row of a point, −1 when none
  std::vector<std::unique_ptr<float[]>> blocks_;  // rows of K floats, kBlockRows per block
  std::vector<std::int32_t> freeRows_;
  std::size_t liveRows_ = 0, peakRows_ = 0, allocatedRows_ = 0;
  CloudPrediction result_;
  bool finished_ = false;
};

// Raw-point transfer: raw point i takes the prediction of its own dl0 voxel voxelOfRaw[i]. This
// differs from the reference's 3-D 1-NN transfer only where a raw point is nearer to a
// neighbouring voxel's barycentre than to its own (rare, at voxel boundaries): here the
// voxel a point was averaged into decides. Raw points whose voxel was never covered fall back to
// the nearest covered dl0 point (3-D); −1 only if no dl0 point was covered at all.
// `dl0Xyz` / `rawXyz`: interleaved float offsets on the same origin.
std::vector<std::int32_t> transferToRawPoints(const CloudPrediction& prediction, const float* dl0Xyz,
                                              const float* rawXyz, const std::vector<std::uint32_t>& voxelOfRaw);

}  // namespace dc3dcd
