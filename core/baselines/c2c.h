// Cloud-to-cloud (C2C) distances (Girardeau-Montaut et al. 2005, as CloudCompare computes them):
// for every epoch-2 point, the distance to its nearest epoch-1 point, optionally refined by a
// least-squares plane fitted on the k nearest epoch-1 neighbours of that nearest point
// (CloudCompare's "local model: least squares plane", kNN mode), optionally split into a signed
// vertical component dz = z2 − z1 and a horizontal one. The paper binarises C2C with Otsu
// (baselines/otsu.h) to get y_sim for DC3DCD-V2 (reference-method.md §4.7, §7).
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

// Channel names written by addC2CChannels (extra dimensions in LAS/PLY).
namespace attr {
inline constexpr const char* C2C = "c2c";
inline constexpr const char* C2CDz = "c2c_dz";
inline constexpr const char* C2CDxy = "c2c_dxy";
}  // namespace attr

enum class C2CModel {
  NearestNeighbour,    // plain nearest-point distance (CloudCompare's default)
  LeastSquaresPlane,   // distance to a plane fitted on the nearest point's k nearest neighbours
};

struct C2COptions {
  C2CModel model = C2CModel::NearestNeighbour;
  // k of the local model (CloudCompare's "-MODEL LS KNN k"; its dialog default is 6). >= 3.
  std::size_t localModelNeighbours = 6;
  // Fill C2CResult::dz / dxy (vertical / horizontal components of the vector from the nearest
  // epoch-1 point — or from the nearest point of the local plane when that plane is used — to the
  // epoch-2 point).
  bool splitComponents = false;
};

struct C2CResult {
  std::vector<float> distance;         // >= 0, metres, one per compared point
  std::vector<float> dz;               // signed z2 − z1; empty unless splitComponents
  std::vector<float> dxy;              // horizontal distance; empty unless splitComponents
  std::vector<std::uint32_t> nearest;  // index of the nearest reference (epoch-1) point
  // Points whose distance came from the local plane (it is used only where it is smaller than the
  // nearest-point distance, as CloudCompare does: the model may only remove sampling noise).
  std::size_t localModelCount = 0;
};

// Distances from every epoch-2 point to epoch 1. Builds the epoch-1 k-d tree once.
C2CResult computeC2C(const EpochPair& pair, const C2COptions& options = {},
                     Progress& progress = noProgress());
// Between raw interleaved float xyz arrays in one frame (builds a Z-ordered reference tree).
C2CResult computeC2C(const float* reference, std::size_t referenceCount, const float* queries,
                     std::size_t count, const C2COptions& options = {}, Progress& progress = noProgress());
// Against a prebuilt reference tree; `queries` are interleaved float xyz in the tree's frame.
C2CResult computeC2C(const KdTree& reference, const float* queries, std::size_t count,
                     const C2COptions& options = {}, Progress& progress = noProgress());

// Adds float32 channels `c2c` (and `c2c_dz`, `c2c_dxy` when present) to `cloud`, which must have
// one point per distance (normally a copy of epoch 2). Throws Error on a size mismatch.
void addC2CChannels(PointCloud& cloud, const C2CResult& result);

}  // namespace dc3dcd
