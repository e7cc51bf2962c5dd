// Grid (voxel) subsampling as the reference does it (reference-method.md §1.3, §2.4): voxel key =
// round(p / d) per axis on ABSOLUTE coordinates (voxels centred on multiples of d, so both epochs
// share one grid), position = barycentre of the voxel's points, real-valued attributes = mean,
// categorical attributes (classes, labels, ids, return numbers, flags) = majority, ties to the
// smallest value. The map from every input point to its voxel lets predictions come back to every
// original point.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"

namespace dc3dcd {

struct GridSubsampling {
  PointCloud cloud;                    // one point per occupied voxel, same origin as the input
  std::vector<std::uint32_t> voxelOf;  // input point i -> index of its voxel in `cloud`
};

// Voxels are ordered by their (x, y, z) key, so the result does not depend on input order.
GridSubsampling gridSubsample(const PointCloud& cloud, double voxelSize);
// Positions and the voxel map alone, no channel reduced.
GridSubsampling gridSubsamplePoints(const PointCloud& cloud, double voxelSize);

// The channels `names` of `cloud` reduced over the voxels of its subsampling (voxelOf, `voxels`
// of them) as gridSubsample reduces them, handed to `take` one at a time with their index in
// `names`: a table of a few channels built without a subsampled cloud of all of them at once.
// Names the cloud lacks are handed as nullptr.
void reduceChannelsOverVoxels(const PointCloud& cloud, const std::vector<std::uint32_t>& voxelOf, std::size_t voxels,
                              const std::vector<std::string>& names,
                              const std::function<void(std::size_t, const AttributeChannel*)>& take);

// Positions only, on interleaved float xyz in the frame whose origin is `origin` (for the network
// pyramid, where points are already cylinder-normalised: pass origin = 0 and the grid is aligned
// on that frame). Returns barycentres; fills voxelOf if given.
std::vector<float> gridSubsamplePositions(const float* xyz, std::size_t count, double voxelSize,
                                          const Eigen::Vector3d& origin = Eigen::Vector3d::Zero(),
                                          std::vector<std::uint32_t>* voxelOf = nullptr);

// Majority label per voxel (ties to the smallest label), for labels carried outside a PointCloud
// (pseudo-labels): voxelOf[i] < voxels is the voxel of point i (as GridSubsampling::voxelOf).
std::vector<std::int32_t> voxelMajority(const std::vector<std::uint32_t>& voxelOf, std::size_t voxels,
                                        const std::int32_t* labels);

// True for channels averaged in a voxel (intensity, colours, scan angle, GPS time, floating
// extra dimensions); false for channels whose majority is kept (classes, labels, ids, flags).
bool isRealValuedAttribute(const AttributeInfo& info);

}  // namespace dc3dcd
