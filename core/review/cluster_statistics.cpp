#include "review/cluster_statistics.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "common/error.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"
#include "geometry/planar_grid.h"

namespace dc3dcd {

namespace {

// Row of each point (index into the sorted list of cluster ids present), -1 for no cluster.
struct RowIndex {
  std::vector<std::int32_t> ids;         // present cluster ids, increasing
  std::vector<std::int32_t> rowOfPoint;  // per point
};

RowIndex indexRows(const std::vector<std::int32_t>& clusterOf) {
  RowIndex r;
  r.rowOfPoint.assign(clusterOf.size(), -1);
  std::int32_t maxId = -1;
  for (std::int32_t c : clusterOf) maxId = std::max(maxId, c);
  if (maxId < 0) return r;
  // Dense lookup for the usual ids (k-means: 0..K-1); a hash map for sparse huge ids.
  if (maxId <= (1 << 24)) {
    std::vector<std::int32_t> row(std::size_t(maxId) + 1, -1);
    for (std::int32_t c : clusterOf)
      if (c >= 0) row[std::size_t(c)] = 0;
    for (std::int32_t id = 0; id <= maxId; ++id)
      if (row[std::size_t(id)] == 0) {
        row[std::size_t(id)] = std::int32_t(r.ids.size());
        r.ids.push_back(id);
      }
    for (std::size_t i = 0; i < clusterOf.size(); ++i)
      if (clusterOf[i] >= 0) r.rowOfPoint[i] = row[std::size_t(clusterOf[i])];
  } else {
    for (std::int32_t c : clusterOf)
      if (c >= 0) r.ids.push_back(c);
    std::sort(r.ids.begin(), r.ids.end());
    r.ids.erase(std::unique(r.ids.begin(), r.ids.end()), r.ids.end());
    std::unordered_map<std::int32_t, std::int32_t> row;
    for (std::size_t k = 0; k < r.ids.size(); ++k) row[r.ids[k]] = std::int32_t(k);
    for (std::size_t i = 0; i < clusterOf.size(); ++i)
      if (clusterOf[i] >= 0) r.rowOfPoint[i] = row[clusterOf[i]];
  }
  return r;
}

nlohmann::json vec3(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

[[noreturn]] void fieldError(const std::string& source, const std::string& field, const std::string& what) {
  throw Error(source + ": " + field + ": " + what);
}

double number(const nlohmann::json& j, const char* key, const std::string& source, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) fieldError(source, where + "." + key, "expected a number");
  return j[key].get<double>();
}

Eigen::Vector3d readVec3(const nlohmann::json& j, const char* key, const std::string& source,
                         const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    fieldError(source, where + "." + key, "expected [x, y, z]");
  Eigen::Vector3d v;
  for (int d = 0; d < 3; ++d) {
    if (!j[key][d].is_number()) fieldError(source, where + "." + key, "expected [x, y, z] numbers");
    v[d] = j[key][d].get<double>();
  }
  return v;
}

}  // namespace

const ClusterStats* ClusterStatsTable::find(std::int32_t id) const {
  auto it = std::lower_bound(clusters.begin(), clusters.end(), id,
                             [](const ClusterStats& s, std::int32_t v) { return s.id < v; });
  return it != clusters.end() && it->id == id ? &*it : nullptr;
}

nlohmann::json ClusterStatsTable::toJson() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const ClusterStats& s : clusters) {
    nlohmann::json row = {{"id", s.id},
                          {"points", s.points},
                          {"plan_area_m2", s.planArea},
                          {"mean_height_change_m", s.meanHeightChange},
                          {"share_without_epoch1", s.shareWithoutEpoch1},
                          {"share_outside_epoch1", s.shareOutsideEpoch1},
                          {"bounds", {{"min", vec3(s.bounds.min)}, {"max", vec3(s.bounds.max)}}},
                          {"centroid", vec3(s.centroid)}};
    if (std::isfinite(s.meanMargin)) row["mean_margin"] = s.meanMargin;
    if (!s.meanFeatures.empty()) {
      nlohmann::json f = nlohmann::json::object();
      for (std::size_t k = 0; k < s.meanFeatures.size(); ++k) f[featureName(int(k))] = s.meanFeatures[k];
      row["mean_features"] = f;
    }
    rows.push_back(std::move(row));
  }
  return {{"points", points},
          {"unclustered_points", unclusteredPoints},
          {"has_features", hasFeatures},
          {"options",
           {{"new_point_radius_m", options.newPointRadius},
            {"cell_size_m", options.cellSize},
            {"coverage_radius_m", options.coverageRadius}}},
          {"clusters", rows}};
}

ClusterStatsTable ClusterStatsTable::fromJson(const nlohmann::json& j, const std::string& source) try {
  if (!j.is_object()) fieldError(source, "clusters", "expected an object");
  ClusterStatsTable t;
  t.points = std::int64_t(number(j, "points", source, "clusters"));
  t.unclusteredPoints = j.contains("unclustered_points") ? std::int64_t(number(j, "unclustered_points", source, "clusters")) : 0;
  t.hasFeatures = j.value("has_features", false);
  if (j.contains("options") && j["options"].is_object()) {
    t.options.newPointRadius = j["options"].value("new_point_radius_m", t.options.newPointRadius);
    t.options.cellSize = j["options"].value("cell_size_m", t.options.cellSize);
    t.options.coverageRadius = j["options"].value("coverage_radius_m", t.options.coverageRadius);
  }
  if (!j.contains("clusters") || !j["clusters"].is_array())
    fieldError(source, "clusters.clusters", "expected an array of cluster rows");
  for (std::size_t k = 0; k < j["clusters"].size(); ++k) {
    const nlohmann::json& r = j["clusters"][k];
    const std::string where = "clusters.clusters[" + std::to_string(k) + "]";
    if (!r.is_object()) fieldError(source, where, "expected an object");
    ClusterStats s;
    if (!r.contains("id") || !r["id"].is_number_integer() || r["id"].get<long long>() < 0 ||
        r["id"].get<long long>() > std::numeric_limits<std::int32_t>::max())
      fieldError(source, where + ".id", "expected a non-negative integer");
    s.id = r["id"].get<std::int32_t>();
    if (!r.contains("points") || !r["points"].is_number_integer() || r["points"].get<long long>() < 1)
      fieldError(source, where + ".points", "expected a positive integer");
    s.points = r["points"].get<std::int64_t>();
    s.planArea = number(r, "plan_area_m2", source, where);
    s.meanHeightChange = number(r, "mean_height_change_m", source, where);
    s.shareWithoutEpoch1 = number(r, "share_without_epoch1", source, where);
    // Tables written before the coverage share: 0 (as if epoch 1 covered everything).
    if (r.contains("share_outside_epoch1")) s.shareOutsideEpoch1 = number(r, "share_outside_epoch1", source, where);
    if (!r.contains("bounds") || !r["bounds"].is_object()) fieldError(source, where + ".bounds", "expected {min, max}");
    s.bounds.min = readVec3(r["bounds"], "min", source, where + ".bounds");
    s.bounds.max = readVec3(r["bounds"], "max", source, where + ".bounds");
    s.centroid = readVec3(r, "centroid", source, where);
    if (r.contains("mean_margin")) s.meanMargin = number(r, "mean_margin", source, where);
    if (r.contains("mean_features")) {
      const nlohmann::json& f = r["mean_features"];
      for (int q = 0; q < kHandCraftedFeatures; ++q) {
        if (!f.is_object() || !f.contains(featureName(q)) || !f[featureName(q)].is_number())
          fieldError(source, where + ".mean_features." + featureName(q), "expected a number");
        s.meanFeatures.push_back(f[featureName(q)].get<double>());
      }
    }
    if (!t.clusters.empty() && s.id <= t.clusters.back().id)
      fieldError(source, where + ".id", "cluster ids must be increasing (" + std::to_string(s.id) + " after " +
                                            std::to_string(t.clusters.back().id) + ")");
    t.clusters.push_back(std::move(s));
  }
  return t;
} catch (const nlohmann::json::exception& e) {
  // A field of another JSON type than expected (an object for a string): still one clean error.
  throwFileError(source, std::string("clusters: a field has an unexpected type: ") + e.what());
}

OccupiedPlanCells::OccupiedPlanCells(double cellSize) : cellSize_(cellSize) {
  if (!(cellSize > 0)) throw Error("plan area: the cell size must be positive");
}

void OccupiedPlanCells::add(const PointCloud& cloud, const std::vector<std::int32_t>& groupOfPoint, std::int32_t groups) {
  if (groupOfPoint.size() != cloud.size())
    throw Error("plan area: " + std::to_string(groupOfPoint.size()) + " group ids for " +
                std::to_string(cloud.size()) + " points");
  if (!anchored_) origin_ = cloud.origin(), anchored_ = true;
  const Eigen::Vector3d shift = cloud.origin() - origin_;  // 0 for parts of one cloud: the whole's cells
  const std::size_t G = std::size_t(std::max(groups, 0));
  if (cells_.size() < G) cells_.resize(G);
  // The points of each group together (a counting sort on the group), then each group's cells
  // sorted on their own: distinct cells are occupied ones. Per-group sorts stay in cache (10 M
  // points: 4x faster than one sort of (group, cell x, cell y) triples).
  std::vector<std::size_t> count(G, 0);
  for (std::int32_t g : groupOfPoint)
    if (g >= 0 && g < groups) ++count[std::size_t(g)];
  std::vector<std::vector<std::uint64_t>> part(G);
  for (std::size_t g = 0; g < G; ++g) part[g].reserve(count[g]);
  const float* p = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::int32_t g = groupOfPoint[i];
    if (g < 0 || g >= groups) continue;
    part[std::size_t(g)].push_back(cellKey(double(p[3 * i]) + shift.x(), double(p[3 * i + 1]) + shift.y()));
  }
  const std::ptrdiff_t groupCount = std::ptrdiff_t(G);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::ptrdiff_t g = 0; g < groupCount; ++g) {
    std::vector<std::uint64_t>& mine = part[std::size_t(g)];
    if (mine.empty()) continue;
    std::sort(mine.begin(), mine.end());
    mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
    std::vector<std::uint64_t>& all = cells_[std::size_t(g)];
    std::vector<std::uint64_t> merged;  // exactly as long as it is: a tile's cells are held for its whole prediction
    merged.reserve(all.size() + mine.size());
    std::set_union(all.begin(), all.end(), mine.begin(), mine.end(), std::back_inserter(merged));
    merged.shrink_to_fit();
    all.swap(merged);
  }
}

std::uint64_t OccupiedPlanCells::cellKey(double x, double y) const {
  const double cx = std::floor(x / cellSize_), cy = std::floor(y / cellSize_);
  constexpr double kReach = 2147483647.0;
  if (!(std::abs(cx) <= kReach && std::abs(cy) <= kReach))
    throw Error("plan area: a point more than 2^31 cells of " + std::to_string(cellSize_) + " m from the cloud's origin");
  return std::uint64_t(std::uint32_t(std::int32_t(cx))) << 32 | std::uint32_t(std::int32_t(cy));
}

double OccupiedPlanCells::area(std::int32_t group) const {
  if (group < 0 || std::size_t(group) >= cells_.size()) return 0.0;
  return double(cells_[std::size_t(group)].size()) * cellSize_ * cellSize_;
}

std::vector<double> planAreaByGroup(const PointCloud& cloud, const std::vector<std::int32_t>& groupOfPoint,
                                    std::int32_t groups, double cellSize) {
  OccupiedPlanCells cells(cellSize);
  cells.add(cloud, groupOfPoint, groups);
  std::vector<double> area(std::size_t(std::max(groups, 0)), 0.0);
  for (std::int32_t g = 0; g < groups; ++g) area[std::size_t(g)] = cells.area(g);
  return area;
}

std::vector<std::int32_t> clusterIdsOf(const PointCloud& cloud, const std::string& sourceName) {
  const AttributeChannel* c = cloud.find(attr::ClusterId);
  if (!c) throw Error(sourceName + ": no 'cluster_id' attribute (run dc3dcd baseline or predict first)");
  std::vector<std::int32_t> ids(cloud.size());
  const std::optional<double> noData = c->info().noData;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const double raw = c->raw(i);
    const double v = c->value(i);
    ids[i] = (noData && raw == *noData) || v < 0 || !std::isfinite(v) ? -1 : std::int32_t(v);
  }
  return ids;
}

std::vector<double> changeDescriptor(const ClusterStats& s, bool withFeatures) {
  std::vector<double> d{s.meanHeightChange, s.shareWithoutEpoch1};
  if (withFeatures)
    for (int f = 0; f < kHandCraftedFeatures; ++f)
      d.push_back(std::size_t(f) < s.meanFeatures.size() ? s.meanFeatures[std::size_t(f)] : 0.0);
  return d;
}

DescriptorScaling DescriptorScaling::fit(const ClusterStatsTable& table) {
  DescriptorScaling z;
  z.withFeatures = table.hasFeatures;
  std::vector<std::vector<double>> rows;
  for (const ClusterStats& s : table.clusters) rows.push_back(changeDescriptor(s, z.withFeatures));
  const std::size_t d = changeDescriptor(ClusterStats{}, z.withFeatures).size();
  const double n = double(rows.size());
  z.mean.assign(d, 0.0);
  z.scale.assign(d, 1.0);
  for (std::size_t c = 0; c < d; ++c) {
    double var = 0;
    for (const auto& r : rows) z.mean[c] += r[c] / n;
    for (const auto& r : rows) var += (r[c] - z.mean[c]) * (r[c] - z.mean[c]) / n;
    if (var > 0) z.scale[c] = std::sqrt(var);
  }
  return z;
}

std::vector<float> DescriptorScaling::apply(const ClusterStats& row) const {
  const std::vector<double> raw = changeDescriptor(row, withFeatures);
  std::vector<float> out(raw.size());
  for (std::size_t c = 0; c < raw.size(); ++c) out[c] = float((raw[c] - mean[c]) / scale[c]);
  return out;
}

namespace {
// Both measures for `n` query points (offsets in the frame of `xyz1`, which `grid1` buckets).
PointChange pointChangeAgainst(const PlanarGrid& grid1, const float* xyz1, const float* queries, std::size_t n,
                               const ClusterStatisticsOptions& options, std::vector<float>* planarSqOut) {
  PointChange out;
  std::vector<float> planarSq;
  const std::vector<std::uint32_t> below = grid1.nearestInPlanAnywhere(queries, n, &planarSq);
  out.withoutEpoch1 = grid1.anyWithinBatch(queries, n, options.newPointRadius);
  out.heightChange.resize(n);
  out.outsideEpoch1.resize(n);
  const double cover2 = options.coverageRadius * options.coverageRadius;
  for (std::size_t k = 0; k < n; ++k) {
    out.heightChange[k] = queries[3 * k + 2] - xyz1[3 * std::size_t(below[k]) + 2];
    out.outsideEpoch1[k] = double(planarSq[k]) > cover2;
  }
  for (auto& w : out.withoutEpoch1) w = !w;
  if (planarSqOut) *planarSqOut = std::move(planarSq);
  return out;
}
}  // namespace

PointChange pointChangeOf(const EpochPair& pair, const PlanarGrid& grid1, const ClusterStatisticsOptions& options,
                          std::vector<float>* planarSq) {
  if (grid1.size() != pair.epoch1().size())
    throw Error(pair.name1() + ": a planar grid of " + std::to_string(grid1.size()) + " points for " +
                std::to_string(pair.epoch1().size()));
  const PointCloud& e2 = pair.epoch2();
  return pointChangeAgainst(grid1, pair.epoch1().positions(), e2.positions(), e2.size(), options, planarSq);
}

PointChange pointChangeOf(const EpochPair& pair, const std::vector<std::uint32_t>& points2,
                          const ClusterStatisticsOptions& options) {
  const PointCloud& e1 = pair.epoch1();
  const PointCloud& e2 = pair.epoch2();
  PointChange out;
  if (points2.empty()) return out;
  // Epoch 1 cropped to the points' plan box grown by a margin: the planar-nearest epoch-1 point
  // of a point inside is the global one unless epoch 1 has a hole wider than the margin there.
  Box3d box;
  for (std::uint32_t i : points2) box.extend(e2.offsetAt(i).cast<double>());
  const double margin = std::max(25.0, 2 * options.newPointRadius);
  // Positions only (no attribute copies): the trees and queries need nothing else.
  std::vector<float> near1, mine;
  for (std::size_t j = 0; j < e1.size(); ++j) {
    const auto q = e1.offsetAt(j);
    if (q.x() >= box.min.x() - margin && q.x() <= box.max.x() + margin && q.y() >= box.min.y() - margin &&
        q.y() <= box.max.y() + margin)
      near1.insert(near1.end(), {q.x(), q.y(), q.z()});
  }
  if (near1.empty()) near1 = e1.positionVector();
  for (std::uint32_t i : points2) mine.insert(mine.end(), e2.positions() + 3 * std::size_t(i), e2.positions() + 3 * std::size_t(i) + 3);
  const PlanarGrid grid(near1.data(), near1.size() / 3);
  return pointChangeAgainst(grid, near1.data(), mine.data(), points2.size(), options, nullptr);
}

namespace {

void checkStatisticsInputs(const EpochPair& pair, const std::vector<std::int32_t>& clusterOfPoint2,
                           const ClusterStatisticsOptions& options) {
  if (clusterOfPoint2.size() != pair.epoch2().size())
    throw Error(pair.name2() + ": " + std::to_string(clusterOfPoint2.size()) + " cluster ids for " +
                std::to_string(pair.epoch2().size()) + " points");
  if (!(options.newPointRadius > 0) || !(options.cellSize > 0) || !(options.coverageRadius > 0))
    throw Error("cluster statistics: the radius and the cell size must be positive");
}

}  // namespace

ClusterStatsTable computeClusterStatistics(const EpochPair& pair, const std::vector<std::int32_t>& clusterOfPoint2,
                                           const ClusterStatisticsOptions& options, Progress& progress) {
  checkStatisticsInputs(pair, clusterOfPoint2, options);
  progress.checkCancel();
  progress.report(0.0, "cluster statistics: epoch-1 neighbours of each point");
  const PlanarGrid grid1(pair.epoch1().positions(), pair.epoch1().size());
  const PointChange change = pointChangeOf(pair, grid1, options);
  progress.checkCancel();
  progress.report(0.7, "cluster statistics: per cluster");
  ClusterStatsTable t = statisticsFromPointChange(pair.epoch2(), clusterOfPoint2, change, options);
  progress.report(1.0, "cluster statistics: done");
  return t;
}

ClusterStatsAccumulator::ClusterStatsAccumulator(const ClusterStatisticsOptions& options)
    : options_(options), cells_(options.cellSize) {}

void ClusterStatsAccumulator::add(const PointCloud& e2, const std::vector<std::int32_t>& clusterOfPoint2,
                                  const PointChange& change) {
  if (clusterOfPoint2.size() != e2.size() || change.heightChange.size() != e2.size() || change.withoutEpoch1.size() != e2.size())
    throw Error("cluster statistics: per-point measures of another length than the " + std::to_string(e2.size()) + " points");
  const bool features = hasFeatureChannels(e2);
  const AttributeChannel* margin = e2.find("cluster_margin");
  if (parts_ == 0) {
    origin_ = e2.origin();
    hasFeatures_ = features;
    hasMargin_ = margin != nullptr;
  } else if (features != hasFeatures_ || (margin != nullptr) != hasMargin_) {
    throw Error("cluster statistics: a part of epoch 2 with other channels than the first (internal)");
  }
  ++parts_;
  points_ += std::int64_t(e2.size());
  // Offsets from the first part's origin: parts that share it add exactly what the whole would.
  const Eigen::Vector3d shift = e2.origin() - origin_;
  const RowIndex rows = indexRows(clusterOfPoint2);
  std::vector<Row*> row(rows.ids.size());
  for (std::size_t r = 0; r < rows.ids.size(); ++r) {
    const auto [it, added] = rows_.try_emplace(rows.ids[r]);
    if (added) it->second.group = std::int32_t(rows_.size() - 1);
    row[r] = &it->second;
  }
  const bool haveCoverage = change.outsideEpoch1.size() == e2.size();
  for (std::size_t i = 0; i < e2.size(); ++i) {
    const std::int32_t r = rows.rowOfPoint[i];
    if (r < 0) {
      ++unclustered_;
      continue;
    }
    Row& s = *row[std::size_t(r)];
    const Eigen::Vector3d off = e2.offsetAt(i).cast<double>() + shift;
    ++s.count;
    s.dz += double(change.heightChange[i]);
    s.isolated += change.withoutEpoch1[i];
    if (haveCoverage) s.outside += change.outsideEpoch1[i];
    for (int d = 0; d < 3; ++d) s.sum[std::size_t(d)] += off[d];
    s.box.extend(off);
    if (margin) s.marginSum += margin->value(i);
  }
  // Feature sums channel by channel, in point order (no copy of the N × 10 matrix).
  for (int f = 0; features && f < kHandCraftedFeatures; ++f) {
    const AttributeChannel& ch = e2.attribute(featureName(f));
    for (std::size_t i = 0; i < e2.size(); ++i) {
      const std::int32_t r = rows.rowOfPoint[i];
      if (r >= 0) row[std::size_t(r)]->features[std::size_t(f)] += ch.value(i);
    }
  }
  std::vector<std::int32_t> group(e2.size(), -1);  // each point's cluster's plan cells
  for (std::size_t i = 0; i < e2.size(); ++i)
    if (rows.rowOfPoint[i] >= 0) group[i] = row[std::size_t(rows.rowOfPoint[i])]->group;
  cells_.add(e2, group, std::int32_t(rows_.size()));
}

ClusterStatsTable ClusterStatsAccumulator::table() const {
  ClusterStatsTable t;
  t.options = options_;
  t.points = points_;
  t.unclusteredPoints = unclustered_;
  t.hasFeatures = hasFeatures_;
  for (const auto& [id, r] : rows_) {
    ClusterStats s;
    const double n = double(r.count);
    s.id = id;
    s.points = r.count;
    s.planArea = cells_.area(r.group);
    s.meanHeightChange = r.dz / n;
    s.shareWithoutEpoch1 = double(r.isolated) / n;
    s.shareOutsideEpoch1 = double(r.outside) / n;
    s.centroid = origin_ + Eigen::Vector3d(r.sum[0], r.sum[1], r.sum[2]) / n;
    s.bounds.min = origin_ + r.box.min;
    s.bounds.max = origin_ + r.box.max;
    if (hasMargin_) s.meanMargin = r.marginSum / n;
    if (hasFeatures_)
      for (int f = 0; f < kHandCraftedFeatures; ++f) s.meanFeatures.push_back(r.features[std::size_t(f)] / n);
    t.clusters.push_back(std::move(s));
  }
  return t;
}

ClusterStatsTable statisticsFromPointChange(const PointCloud& e2, const std::vector<std::int32_t>& clusterOfPoint2,
                                            const PointChange& change, const ClusterStatisticsOptions& options) {
  ClusterStatsAccumulator whole(options);
  whole.add(e2, clusterOfPoint2, change);
  return whole.table();
}

}  // namespace dc3dcd
