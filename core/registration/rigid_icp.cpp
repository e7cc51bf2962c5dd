#include "registration/rigid_icp.h"

#include "common/error.h"

#ifdef DC3DCD_HAVE_PCL
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#endif

namespace dc3dcd {

#ifdef DC3DCD_HAVE_PCL

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const float* xyz, std::size_t count) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(count);
  for (std::size_t i = 0; i < count; ++i) (*cloud)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  return cloud;
}

template <class Icp>
RigidIcpResult align(Icp& icp, const std::vector<float>& source, const std::vector<float>& target,
                     const Eigen::Matrix4d& initial, const RigidIcpOptions& options) {
  icp.setInputSource(toPcl(source.data(), source.size() / 3));
  icp.setInputTarget(toPcl(target.data(), target.size() / 3));
  icp.setMaxCorrespondenceDistance(options.maxCorrespondence);
  icp.setMaximumIterations(options.maxIterations);
  // Sub-millimetre steps: the clouds are in metres, offsets from an origin inside the tile.
  icp.setTransformationEpsilon(1e-10);
  icp.setEuclideanFitnessEpsilon(1e-10);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned, initial.cast<float>());
  RigidIcpResult r;
  r.transform = icp.getFinalTransformation().template cast<double>();
  r.converged = icp.hasConverged();
  r.fitness = icp.getFitnessScore(options.maxCorrespondence);
  return r;
}

}  // namespace

RigidIcpResult rigidIcp(const std::vector<float>& source, const std::vector<float>& target,
                        const Eigen::Matrix4d& initial, const RigidIcpOptions& options) {
  if (options.generalized) {
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    return align(gicp, source, target, initial, options);
  }
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  return align(icp, source, target, initial, options);
}

std::vector<std::uint8_t> statisticalOutlierFlags(const float* xyz, std::size_t count, int meanK, double stdMul) {
  std::vector<std::uint8_t> outlier(count, 0);
  if (count == 0) return outlier;
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor(/*extract_removed_indices=*/true);
  sor.setInputCloud(toPcl(xyz, count));
  sor.setMeanK(meanK);
  sor.setStddevMulThresh(stdMul);
  pcl::Indices kept;
  sor.filter(kept);
  for (const auto i : *sor.getRemovedIndices()) outlier[std::size_t(i)] = 1;
  return outlier;
}

#else

RigidIcpResult rigidIcp(const std::vector<float>&, const std::vector<float>&, const Eigen::Matrix4d&,
                        const RigidIcpOptions&) {
  throw UsageError("rigid ICP / GICP needs a build with PCL 1.13 (libpcl-dev); this build offers --method vertical only");
}

std::vector<std::uint8_t> statisticalOutlierFlags(const float*, std::size_t, int, double) {
  throw UsageError("--remove-outliers needs a build with PCL 1.13 (libpcl-dev, StatisticalOutlierRemoval)");
}

#endif

}  // namespace dc3dcd
