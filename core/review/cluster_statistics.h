// Per-cluster statistics of epoch 2, in ONE place: the studio's cluster table and `dc3dcd predict
// --stats` both call computeClusterStatistics. What an analyst needs to name a pseudo-cluster
// without looking at every point: its size and plan area, how much its surface moved up or down
// since epoch 1, how much of it is new (no epoch-1 point near), where it is, and the mean of the
// hand-crafted features when the cloud carries them.
//
// Definitions (all lengths in metres, absolute coordinates):
// - height change of an epoch-2 point: its z minus the z of the PLANAR-nearest epoch-1 point
//   (nearest in x, y). Planar, because the question is "what was below/above this point before":
//   a new building's roof gets + its height (the 3-D nearest epoch-1 point of a roof edge would
//   be a ground point beside it, and a roof centre's might be anywhere); a demolished building's
//   ground gets − its height. The cluster's value is the mean over its points.
// - share without epoch 1: fraction of the cluster's points with no epoch-1 point within
//   `newPointRadius` (3-D distance, inclusive), the usual sign of something that appeared.
// - share outside epoch 1: fraction with no epoch-1 point within `coverageRadius` in plan:
//   epoch 1 never surveyed there, so "without epoch 1" says nothing about change.
// - plan area: number of occupied `cellSize` × `cellSize` cells of the (x, y) plane, times the
//   cell area (cells on a grid anchored at the pair's origin, so clusters are comparable).
// Deterministic: the neighbour searches are per point, and every sum is accumulated in point
// order in double precision, whatever the number of threads.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"

namespace dc3dcd {

class PlanarGrid;

struct ClusterStatisticsOptions {
  double newPointRadius = 1.0;  // m, 3-D: "no epoch-1 point within"
  double cellSize = 1.0;        // m, plan-area cells
  double coverageRadius = 5.0;  // m, in plan: "epoch 1 surveyed here" (a point nearer than this)
};

// One row of the cluster table.
struct ClusterStats {
  std::int32_t id = 0;
  std::int64_t points = 0;
  double planArea = 0;                 // m²
  double meanHeightChange = 0;         // m (epoch 2 − planar-nearest epoch 1)
  double shareWithoutEpoch1 = 0;       // in [0, 1]
  // In [0, 1]: points with no epoch-1 point within coverageRadius in plan, where epoch 1 did not
  // survey (epoch 2 reaching past it, a gap in its flight lines): no change can be told there.
  double shareOutsideEpoch1 = 0;
  Box3d bounds;                        // absolute
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // absolute
  std::vector<double> meanFeatures;    // f0..f9 when epoch 2 carries them, else empty
  // Mean `cluster_margin` (predict's per-point confidence) when epoch 2 carries it, else NaN.
  double meanMargin = std::numeric_limits<double>::quiet_NaN();
};


struct ClusterStatsTable {
  std::vector<ClusterStats> clusters;  // clusters with at least one point, by increasing id
  std::int64_t points = 0;             // epoch-2 points
  std::int64_t unclusteredPoints = 0;  // points with no cluster (id < 0)
  bool hasFeatures = false;
  ClusterStatisticsOptions options;

  // The row of cluster `id`, or nullptr.
  const ClusterStats* find(std::int32_t id) const;
  // {"points", "unclustered_points", "options", "clusters": [{"id", "points", "plan_area_m2",
  //  "mean_height_change_m", "share_without_epoch1", "bounds": {"min", "max"}, "centroid",
  //  "mean_features": {"f0": ...} (when present), "mean_margin" (when known)}]}
  nlohmann::json toJson() const;
  // Reads toJson()'s form back; throws Error naming `source` and the field.
  static ClusterStatsTable fromJson(const nlohmann::json& j, const std::string& source);
};

// What kind of change a cluster is, as numbers (the space the tree and the suggestions compare
// clusters in, before standardisation): mean height change, share without epoch 1, then the 10
// mean features when `withFeatures` (zeros when the row has none).
std::vector<double> changeDescriptor(const ClusterStats& s, bool withFeatures);

// The descriptor standardised over a table (z-score per column; a constant column gets scale 1):
// fitted once on the clusters under review, then applied to any row (a group's, a sub-cluster's).
struct DescriptorScaling {
  bool withFeatures = false;
  std::vector<double> mean, scale;

  static DescriptorScaling fit(const ClusterStatsTable& table);
  int dims() const { return int(mean.size()); }
  std::vector<float> apply(const ClusterStats& row) const;
};

// clusterOfPoint2[i]: cluster id of epoch-2 point i (< 0: none). Throws Error on a length
// mismatch or a non-positive radius / cell size. Epoch 1 may not be empty (EpochPair checks).
ClusterStatsTable computeClusterStatistics(const EpochPair& pair, const std::vector<std::int32_t>& clusterOfPoint2,
                                           const ClusterStatisticsOptions& options = {},
                                           Progress& progress = noProgress());
// Per epoch-2 point: height change (as above) and whether no epoch-1 point lies within the radius.
struct PointChange {
  std::vector<float> heightChange;
  std::vector<std::uint8_t> withoutEpoch1;
  std::vector<std::uint8_t> outsideEpoch1;  // no epoch-1 point within coverageRadius in plan
};
// Both measures for every epoch-2 point, against a planar grid of epoch 1 (the studio builds one
// for its height-change colours too); `planarSq`: each point's squared planar distance to its
// planar-nearest epoch-1 point (the one its height change is measured to).
PointChange pointChangeOf(const EpochPair& pair, const PlanarGrid& grid1, const ClusterStatisticsOptions& options = {},
                          std::vector<float>* planarSq = nullptr);
// The same two measures for the listed epoch-2 points only, against epoch 1 cropped around them
// (a split's points: no tree over the whole of epoch 1).
PointChange pointChangeOf(const EpochPair& pair, const std::vector<std::uint32_t>& points2,
                          const ClusterStatisticsOptions& options = {});
// The table of `e2`'s clusters from per-point measures (computeClusterStatistics' second half;
// `e2` may be a subset of epoch 2 with `change` of its points).
ClusterStatsTable statisticsFromPointChange(const PointCloud& e2, const std::vector<std::int32_t>& clusterOfPoint2,
                                            const PointChange& change, const ClusterStatisticsOptions& options);

// Each group's occupied cellSize² plan cells, gathered over parts of a cloud (a tile written cell
// by cell): a group's area is planAreaByGroup's over the whole. The grid is anchored at the first
// part's origin (a part with another origin is shifted onto it). Memory: the distinct cells.
class OccupiedPlanCells {
 public:
  explicit OccupiedPlanCells(double cellSize = 1.0);
  // The points of group g in [0, groups) join g's cells; other ids are skipped.
  void add(const PointCloud& cloud, const std::vector<std::int32_t>& groupOfPoint, std::int32_t groups);
  double area(std::int32_t group) const;  // m²; 0 for a group with no point yet

 private:
  double cellSize_;
  bool anchored_ = false;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  // A cell's column and row, 32 bits each, as one key: 8 bytes per distinct cell of a group.
  std::uint64_t cellKey(double x, double y) const;
  std::vector<std::vector<std::uint64_t>> cells_;  // per group, sorted
};

// The same table from parts of epoch 2 added one after the other (a tile predicted cell by cell):
// each cluster's sums in the parts' order, its plan area over the distinct cells of all parts.
// Parts that share one origin give the whole's table but for the rounding of the sums' order.
// Memory: a row per cluster and its occupied plan cells, not the points.
class ClusterStatsAccumulator {
 public:
  explicit ClusterStatsAccumulator(const ClusterStatisticsOptions& options = {});
  // `change`: the part's own (pointChangeOf); the part's channels say whether features and
  // margins are averaged, and must be the first part's.
  void add(const PointCloud& e2, const std::vector<std::int32_t>& clusterOfPoint2, const PointChange& change);
  ClusterStatsTable table() const;

 private:
  struct Row {
    std::int64_t count = 0, isolated = 0, outside = 0;
    double dz = 0, marginSum = 0;
    std::array<double, 3> sum{};
    std::array<double, 10> features{};  // f0..f9
    Box3d box;  // offsets from the first part's origin
    std::int32_t group = 0;  // its plan cells' group in cells_
  };
  ClusterStatisticsOptions options_;
  std::map<std::int32_t, Row> rows_;
  OccupiedPlanCells cells_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::int64_t points_ = 0, unclustered_ = 0;
  std::size_t parts_ = 0;
  bool hasFeatures_ = false, hasMargin_ = false;
};

// Plan area per group: occupied cellSize² cells of the points of each group id in [0, groups)
// (points with another id are skipped), on a grid anchored at the cloud's origin. Used for the
// cluster table and for the per-class areas of an exported change map.
std::vector<double> planAreaByGroup(const PointCloud& cloud, const std::vector<std::int32_t>& groupOfPoint,
                                    std::int32_t groups, double cellSize = 1.0);

// The cluster ids of a cloud's `cluster_id` channel, one per point, with the channel's no-data
// value (65535 in our files) and negative values as -1. Throws Error naming `sourceName` when the
// cloud has no `cluster_id`.
std::vector<std::int32_t> clusterIdsOf(const PointCloud& cloud, const std::string& sourceName = "the cloud");

}  // namespace dc3dcd
