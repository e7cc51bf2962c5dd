// The shape of a local neighbourhood from the eigen-decomposition of its covariance: the
// eigenvalues λ1 ≥ λ2 ≥ λ3 and the normal (eigenvector of λ3). Shared by the hand-crafted
// features (reference-method.md §5.1), M3C2 normals and anything else that needs local PCA.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

namespace dc3dcd {

struct LocalShape {
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // descending, >= 0
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();      // unit, eigenvector of the smallest
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::size_t count = 0;
  // False for fewer than 3 points or an all-coincident neighbourhood: eigenvalues are then 0 and
  // the normal is +z (callers turn that into defined feature values, never NaN).
  bool valid = false;
};

// Sample covariance (denominator n − 1, as numpy.cov in the reference) of the points
// xyz[3*indices[k] ...], k < count. Indices equal to UINT32_MAX (padding) are skipped.
// `withNormal = false` skips the eigenvector (the normal stays +z): eigenvalues only, faster.
LocalShape analyseNeighbourhood(const float* xyz, const std::uint32_t* indices, std::size_t count,
                                bool withNormal = true);

}  // namespace dc3dcd
