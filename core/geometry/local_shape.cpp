#include "geometry/local_shape.h"

#include <Eigen/Eigenvalues>
#include <limits>

namespace dc3dcd {

LocalShape analyseNeighbourhood(const float* xyz, const std::uint32_t* indices, std::size_t count) {
  LocalShape shape;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t k = 0; k < count; ++k) {
    if (indices[k] == std::numeric_limits<std::uint32_t>::max()) continue;
    const float* p = xyz + 3 * std::size_t(indices[k]);
    sum += Eigen::Vector3d(p[0], p[1], p[2]);
    ++n;
  }
  shape.count = n;
  if (n == 0) return shape;
  shape.centroid = sum / double(n);
  if (n < 3) return shape;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    if (indices[k] == std::numeric_limits<std::uint32_t>::max()) continue;
    const float* p = xyz + 3 * std::size_t(indices[k]);
    const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - shape.centroid;
    cov.noalias() += d * d.transpose();
  }
  cov /= double(n - 1);
  // The iterative solver, not computeDirect(): the closed form loses the small eigenvalues of
  // flat neighbourhoods, and planarity/omnivariance depend on exactly those.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  const Eigen::Vector3d ev = solver.eigenvalues().cwiseMax(0.0);  // ascending
  if (!(ev[2] > 0)) return shape;
  shape.eigenvalues = Eigen::Vector3d(ev[2], ev[1], ev[0]);
  shape.normal = solver.eigenvectors().col(0).normalized();
  shape.valid = true;
  return shape;
}

}  // namespace dc3dcd
