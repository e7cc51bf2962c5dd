// The PCL part of registration, kept in one translation unit (PCL's registration headers are
// heavy to compile). Only built with PCL (DC3DCD_HAVE_PCL); callers check
// fullRegistrationAvailable() first.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace dc3dcd {

struct RigidIcpOptions {
  bool generalized = true;        // GICP (plane-to-plane) or plain point-to-point ICP
  double maxCorrespondence = 1.0; // m
  int maxIterations = 100;
};
struct RigidIcpResult {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  // source → target
  bool converged = false;
  double fitness = 0;
};
// Aligns `source` on `target` (interleaved float xyz in one frame), starting from `initial`.
RigidIcpResult rigidIcp(const std::vector<float>& source, const std::vector<float>& target,
                        const Eigen::Matrix4d& initial, const RigidIcpOptions& options);

// PCL's StatisticalOutlierRemoval: 1 for the points whose mean distance to their `meanK`
// neighbours exceeds the cloud's mean of those distances by more than `stdMul` standard deviations.
std::vector<std::uint8_t> statisticalOutlierFlags(const float* xyz, std::size_t count, int meanK, double stdMul);

}  // namespace dc3dcd
