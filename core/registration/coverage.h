// Coverage: whether epoch 1 has data around an epoch-2 point. Real epochs rarely cover the same
// ground (the Toronto pair: epoch 2 reaches ~120 m beyond epoch 1), and an uncovered point's C2C
// distance is the distance to the far edge of epoch 1 — tens of metres that say nothing about
// change but would drag an Otsu threshold up. Coverage uses the vertical cylinder of the
// hand-crafted features' stability (radius 5 m by default, features/hand_crafted.h): a point is
// covered when epoch 1 has at least one point within that radius in plan.
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"

namespace dc3dcd {

namespace attr {
inline constexpr const char* Coverage = "coverage";  // uint8: 1 covered by epoch 1, 0 not
}  // namespace attr

// 1 per epoch-2 point with an epoch-1 point within `radius` in plan, else 0.
std::vector<std::uint8_t> epoch2Coverage(const EpochPair& pair, float radius);
std::size_t uncoveredCount(const std::vector<std::uint8_t>& coverage);
// A copy of `values` with NaN ("no data") where coverage is 0: what Otsu and the change
// statistics see by default. Throws Error on a size mismatch.
std::vector<float> coveredOnly(const std::vector<float>& values, const std::vector<std::uint8_t>& coverage);
// Adds the uint8 channel `coverage` to the cloud (one value per point).
void addCoverageChannel(PointCloud& cloud, const std::vector<std::uint8_t>& coverage);

}  // namespace dc3dcd
