#include "baselines/c2c.h"

#include <cmath>
#include <limits>

#include "common/parallel_chunks.h"
#include "geometry/spatial_order.h"
#include "common/error.h"
#include "geometry/local_shape.h"

namespace dc3dcd {

namespace {

struct LocalModelScratch {
  std::vector<std::uint32_t> index;
  std::vector<float> sqDistance;
};

// The point of the least-squares plane through the k nearest reference neighbours of `nearest`
// that is closest to `query`, or nothing when the neighbourhood defines no plane (fewer than 3
// points, coincident or collinear points).
bool nearestPointOnLocalPlane(const KdTree& reference, std::uint32_t nearest, const float* query,
                              std::size_t k, LocalModelScratch& scratch, Eigen::Vector3d& onPlane) {
  scratch.index.resize(k);
  scratch.sqDistance.resize(k);
  const float* centre = reference.points() + 3 * std::size_t(nearest);
  const std::size_t found = reference.knn(centre, k, scratch.index.data(), scratch.sqDistance.data());
  const LocalShape shape = analyseNeighbourhood(reference.points(), scratch.index.data(), found);
  if (!shape.valid || !(shape.eigenvalues[1] > 0)) return false;
  const Eigen::Vector3d q(query[0], query[1], query[2]);
  onPlane = q - (q - shape.centroid).dot(shape.normal) * shape.normal;
  return true;
}

}  // namespace

C2CResult computeC2C(const KdTree& reference, const float* queries, std::size_t count,
                     const C2COptions& options, Progress& progress) {
  if (reference.dims() != 3) throw Error("C2C: the reference k-d tree must be 3-D");
  if (reference.size() == 0) throw Error("C2C: the reference epoch has no points");
  const bool localModel = options.model == C2CModel::LeastSquaresPlane;
  if (localModel && options.localModelNeighbours < 3)
    throw UsageError("C2C local model: need at least 3 neighbours (got " +
                     std::to_string(options.localModelNeighbours) + ")");

  C2CResult result;
  result.distance.assign(count, 0.0f);
  result.nearest.assign(count, kNoNeighbour);
  if (options.splitComponents) {
    result.dz.assign(count, 0.0f);
    result.dxy.assign(count, 0.0f);
  }
  std::vector<std::uint8_t> usedModel(localModel ? count : 0, 0);
  const float* ref = reference.points();

  parallelForIndices<LocalModelScratch>(
      count, 64, progress, "C2C distances", spatialOrder(queries, count, MortonGrid::PerAxis),
      [&](std::size_t i, LocalModelScratch& scratch) {
        const float* q = queries + 3 * i;
        float sq = 0;
        const std::uint32_t n = reference.nearest(q, &sq);
        result.nearest[i] = n;
        const float* p = ref + 3 * std::size_t(n);
        Eigen::Vector3d from(p[0], p[1], p[2]);
        double distance = std::sqrt(double(sq));
        Eigen::Vector3d onPlane;
        if (localModel &&
            nearestPointOnLocalPlane(reference, n, q, options.localModelNeighbours, scratch, onPlane)) {
          const double planeDistance = (Eigen::Vector3d(q[0], q[1], q[2]) - onPlane).norm();
          // CloudCompare keeps the smaller of the two: a badly shaped model must not add noise.
          if (planeDistance < distance) {
            distance = planeDistance;
            from = onPlane;
            usedModel[i] = 1;
          }
        }
        result.distance[i] = float(distance);
        if (options.splitComponents) {
          const Eigen::Vector3d v = Eigen::Vector3d(q[0], q[1], q[2]) - from;
          result.dz[i] = float(v.z());
          result.dxy[i] = float(std::hypot(v.x(), v.y()));
        }
      });
  for (std::uint8_t u : usedModel) result.localModelCount += u;
  return result;
}

C2CResult computeC2C(const float* referenceXyz, std::size_t referenceCount, const float* queries,
                     std::size_t count, const C2COptions& options, Progress& progress) {
  progress.report(0.0, "C2C: reference k-d tree");
  const SortedKdTree reference(referenceXyz, referenceCount, MortonGrid::PerAxis);  // its ties: spatial_order.h
  SubProgress queryProgress(progress, 0.1, 1.0);
  C2CResult result = computeC2C(reference.tree(), queries, count, options, queryProgress);
  for (std::uint32_t& n : result.nearest) n = reference.original()[n];
  return result;
}

C2CResult computeC2C(const EpochPair& pair, const C2COptions& options, Progress& progress) {
  return computeC2C(pair.epoch1().positions(), pair.epoch1().size(), pair.epoch2().positions(),
                    pair.epoch2().size(), options, progress);
}

void addC2CChannels(PointCloud& cloud, const C2CResult& result) {
  if (cloud.size() != result.distance.size())
    throw Error("C2C channels: the cloud has " + std::to_string(cloud.size()) +
                " points but there are " + std::to_string(result.distance.size()) + " distances");
  cloud.add(attr::C2C, result.distance, "C2C distance to epoch 1 (m)");
  if (!result.dz.empty()) cloud.add(attr::C2CDz, result.dz, "C2C vertical z2 - z1 (m)");
  if (!result.dxy.empty()) cloud.add(attr::C2CDxy, result.dxy, "C2C horizontal component (m)");
}

}  // namespace dc3dcd
