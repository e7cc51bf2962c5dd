#include "geometry/local_shape.h"

#include <Eigen/Eigenvalues>
#include <limits>

namespace dc3dcd {

LocalShape analyseNeighbourhood(const float* xyz, const std::uint32_t* indices, std::size_t count,
                                bool withNormal) {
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
  // The closed form (computeDirect) is ~4× faster than the iterative solver and agrees with it
  // to ~1e-11 λ1 on centred double covariances; that absolute error matters only where λ3 is
  // itself tiny (flat neighbourhoods: omnivariance, planarity) or the two smallest eigenvalues
  // nearly coincide (the closed form loses digits there and the normal is ill-conditioned), so
  // those fall back to the iterative solver.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov, withNormal ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  Eigen::Vector3d ev = solver.eigenvalues().cwiseMax(0.0);  // ascending
  const bool wellConditioned = ev[0] > 1e-6 * ev[2] && ev[1] - ev[0] > 1e-3 * ev[2];
  if (!wellConditioned && ev[2] > 0) {
    solver.compute(cov, withNormal ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
    ev = solver.eigenvalues().cwiseMax(0.0);
  }
  if (!(ev[2] > 0)) return shape;
  shape.eigenvalues = Eigen::Vector3d(ev[2], ev[1], ev[0]);
  if (withNormal) shape.normal = solver.eigenvectors().col(0).normalized();
  shape.valid = true;
  return shape;
}

}  // namespace dc3dcd
