#include "review/cluster_split.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "cluster/kmeans.h"
#include "cluster/nearest_centroid.h"
#include "common/error.h"
#include "features/hand_crafted.h"

namespace dc3dcd {

namespace {

std::vector<std::uint32_t> pointsOf(const std::vector<std::int32_t>& clusterOfPoint2, const std::vector<std::int32_t>& sources) {
  const std::set<std::int32_t> wanted(sources.begin(), sources.end());
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < clusterOfPoint2.size(); ++i)
    if (wanted.count(clusterOfPoint2[i])) out.push_back(std::uint32_t(i));
  return out;
}

std::vector<std::string> columnsOf(const PointCloud& e2) {
  std::vector<std::string> c;
  if (hasFeatureChannels(e2))
    for (int f = 0; f < kHandCraftedFeatures; ++f) c.push_back(featureName(f));
  else
    c = {"x", "y", "z"};
  c.push_back("dz");
  c.push_back("new");
  return c;
}

// Raw feature rows (points × columns) of the listed points.
std::vector<double> rawRows(const EpochPair& pair, const std::vector<std::uint32_t>& points,
                            const std::vector<std::string>& columns, const PointChange& change) {
  const PointCloud& e2 = pair.epoch2();
  const std::size_t d = columns.size(), n = points.size();
  std::vector<double> rows(n * d);
  for (std::size_t c = 0; c < d; ++c) {
    const std::string& name = columns[c];
    const AttributeChannel* ch = name.size() == 2 && name[0] == 'f' ? &e2.attribute(name) : nullptr;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t i = points[k];
      double v;
      if (ch) v = ch->value(i);
      else if (name == "x") v = e2.offsetAt(i).x();
      else if (name == "y") v = e2.offsetAt(i).y();
      else if (name == "z") v = e2.offsetAt(i).z();
      else if (name == "dz") v = change.heightChange[k];
      else v = change.withoutEpoch1[k];
      rows[k * d + c] = v;
    }
  }
  return rows;
}

std::vector<float> standardised(const std::vector<double>& rows, const ClusterSplit& s) {
  const std::size_t d = s.columns.size();
  std::vector<float> out(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) out[k] = float((rows[k] - s.mean[k % d]) / s.scale[k % d]);
  return out;
}

}  // namespace

ClusterSplit planSplit(const EpochPair& pair, const std::vector<std::int32_t>& clusterOfPoint2, const SplitRequest& request,
                       const ClusterStatisticsOptions& options, Progress& progress) {
  const PointCloud& e2 = pair.epoch2();
  if (clusterOfPoint2.size() != e2.size())
    throw Error("split: " + std::to_string(clusterOfPoint2.size()) + " cluster ids for " + std::to_string(e2.size()) +
                " points of " + pair.name2());
  if (request.parts < 2) throw Error("split: at least 2 parts");
  if (request.sources.empty()) throw Error("split: no cluster to split");
  ClusterSplit s;
  s.sources = request.sources;
  std::sort(s.sources.begin(), s.sources.end());
  s.sources.erase(std::unique(s.sources.begin(), s.sources.end()), s.sources.end());
  s.seed = request.seed;
  s.columns = columnsOf(e2);
  const std::vector<std::uint32_t> points = pointsOf(clusterOfPoint2, s.sources);
  if (points.size() < std::size_t(request.parts))
    throw Error("split: " + std::to_string(points.size()) + " points cannot make " + std::to_string(request.parts) + " parts");
  progress.report(0.0, "split: point features");
  const PointChange change = pointChangeOf(pair, points, options);
  const std::vector<double> rows = rawRows(pair, points, s.columns, change);
  const std::size_t d = s.columns.size(), n = points.size();
  s.mean.assign(d, 0.0);
  s.scale.assign(d, 1.0);
  for (std::size_t c = 0; c < d; ++c) {
    double var = 0;
    for (std::size_t k = 0; k < n; ++k) s.mean[c] += rows[k * d + c] / double(n);
    for (std::size_t k = 0; k < n; ++k) var += std::pow(rows[k * d + c] - s.mean[c], 2) / double(n);
    if (var > 1e-12) s.scale[c] = std::sqrt(var);
  }
  const std::vector<float> x = standardised(rows, s);
  progress.checkCancel();
  progress.report(0.3, "split: k-means");
  KMeansOptions km;
  km.k = request.parts;
  km.init = KMeansInit::PlusPlus;
  km.seed = request.seed;
  km.iterations = 20;
  const KMeansResult r = kmeans(x.data(), std::int64_t(n), int(d), km);
  // The parts are what the nearest-centroid rule gives (what applySplits reproduces); empty ones go.
  std::vector<std::int32_t> part = nearestCentroids(x.data(), std::int64_t(n), int(d), r.centroids);
  std::vector<std::int64_t> size(std::size_t(r.k), 0);
  for (std::int32_t p : part) ++size[std::size_t(p)];
  std::vector<std::int32_t> renumber(std::size_t(r.k), -1);
  for (int p = 0; p < r.k; ++p) {
    if (size[std::size_t(p)] == 0) continue;
    renumber[std::size_t(p)] = s.parts();
    s.ids.push_back(request.firstNewId + s.parts());
    s.centroids.insert(s.centroids.end(), r.centroids.begin() + std::ptrdiff_t(p * d), r.centroids.begin() + std::ptrdiff_t((p + 1) * d));
  }
  if (s.parts() < 2) throw Error("split: the points of cluster(s) are all alike; nothing to split");
  if (s.parts() < r.k) part = nearestCentroids(x.data(), std::int64_t(n), int(d), s.centroids);
  progress.report(0.8, "split: statistics");
  std::vector<std::int32_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) ids[k] = s.ids[std::size_t(part[k])];
  const PointCloud mine = e2.subset(points);
  const ClusterStatsTable t = statisticsFromPointChange(mine, ids, change, options);
  s.stats = t.clusters;  // increasing ids = parts order
  progress.report(1.0, "split: done");
  return s;
}

std::vector<std::int32_t> applySplits(const EpochPair& pair, std::vector<std::int32_t> clusterOfPoint2,
                                      const std::vector<ClusterSplit>& splits, const ClusterStatisticsOptions& options) {
  if (clusterOfPoint2.size() != pair.epoch2().size())
    throw Error("split: " + std::to_string(clusterOfPoint2.size()) + " cluster ids for " +
                std::to_string(pair.epoch2().size()) + " points of " + pair.name2());
  for (const ClusterSplit& s : splits) {
    if (s.columns != columnsOf(pair.epoch2()))
      throw Error(pair.name2() + ": a split of cluster " + std::to_string(s.sources.front()) +
                  " was made on other per-point features than this epoch 2 carries");
    const std::vector<std::uint32_t> points = pointsOf(clusterOfPoint2, s.sources);
    if (points.empty()) continue;
    const std::vector<float> x = standardised(rawRows(pair, points, s.columns, pointChangeOf(pair, points, options)), s);
    const std::vector<std::int32_t> part =
        nearestCentroids(x.data(), std::int64_t(points.size()), int(s.columns.size()), s.centroids);
    for (std::size_t k = 0; k < points.size(); ++k) clusterOfPoint2[points[k]] = s.ids[std::size_t(part[k])];
  }
  return clusterOfPoint2;
}

// ---- JSON -------------------------------------------------------------------------------------------

nlohmann::json ClusterSplit::toJson() const {
  ClusterStatsTable t;
  t.clusters = stats;
  return {{"sources", sources}, {"columns", columns}, {"mean", mean},   {"scale", scale},
          {"centroids", centroids}, {"ids", ids},     {"seed", seed},   {"stats", t.toJson()["clusters"]}};
}

ClusterSplit ClusterSplit::fromJson(const nlohmann::json& j, const std::string& source, const std::string& field) {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw Error(source + ": " + field + "." + key + ": " + what);
  };
  if (!j.is_object()) fail("", "expected a split record");
  ClusterSplit s;
  try {
    s.sources = j.at("sources").get<std::vector<std::int32_t>>();
    s.columns = j.at("columns").get<std::vector<std::string>>();
    s.mean = j.at("mean").get<std::vector<double>>();
    s.scale = j.at("scale").get<std::vector<double>>();
    s.centroids = j.at("centroids").get<std::vector<float>>();
    s.ids = j.at("ids").get<std::vector<std::int32_t>>();
    s.seed = j.at("seed").get<std::uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    fail("", std::string("malformed split record (") + e.what() + ")");
  }
  const std::size_t d = s.columns.size();
  if (s.sources.empty()) fail("sources", "expected at least one cluster");
  if (d == 0 || s.mean.size() != d || s.scale.size() != d) fail("mean", "expected one mean and scale per column");
  for (double v : s.scale)
    if (!(v > 0)) fail("scale", "expected positive scales");
  if (s.ids.size() < 2 || s.centroids.size() != s.ids.size() * d) fail("centroids", "expected parts × columns values");
  if (!j.contains("stats")) fail("stats", "missing");
  const ClusterStatsTable t = ClusterStatsTable::fromJson({{"points", 0}, {"clusters", j["stats"]}}, source + ": " + field + ".stats");
  s.stats = t.clusters;
  if (s.stats.size() != s.ids.size()) fail("stats", "expected one row per part");
  for (std::size_t p = 0; p < s.ids.size(); ++p)
    if (s.stats[p].id != s.ids[p]) fail("stats", "rows must be the parts' ids in order");
  return s;
}

}  // namespace dc3dcd
