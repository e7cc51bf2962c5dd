// Per-cluster statistics against hand-computed values on a tiny scene (a new building, a
// demolished one) and against a brute-force reference on every cluster; deterministic whatever
// the thread count; the JSON round trip; clusterIdsOf's no-data handling.
#include <cmath>
#include <omp.h>
#include <map>
#include <set>

#include "common/error.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"
#include "geometry/planar_grid.h"
#include "review/cluster_statistics.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

const Eigen::Vector3d kCorner(842000.0, 6519000.0, 0.0);

// A reproducible jitter in [-a, a] (no std::rand: same values everywhere).
double jitter(std::uint64_t& state, double a) {
  state = state * 6364136223846793005ULL + 1442695040888963407ULL;
  return a * (double(state >> 11) / double(1ULL << 53) * 2 - 1);
}

struct Scene {
  EpochPair pair;
  std::vector<std::int32_t> clusters;
};

// 20 m x 20 m at 0.5 m spacing. Epoch 1: ground at 100 m, and a roof at 108 m over [12, 16)^2.
// Epoch 2 (jittered by 0.1 m in plan): a roof at 110 m over [5, 9)^2 (cluster 1, new building),
// ground where the old roof was (cluster 2, demolition), the rest ground in clusters 0 and 3 (by
// x), a strip of unclustered points (-1) along y < 1.
Scene makeScene() {
  PointCloud e1, e2;
  e1.setOrigin(kCorner);
  e2.setOrigin(kCorner);
  std::vector<std::int32_t> clusters;
  std::uint64_t rng = 7;
  for (int ix = 0; ix < 40; ++ix)
    for (int iy = 0; iy < 40; ++iy) {
      const double x = 0.25 + 0.5 * ix, y = 0.25 + 0.5 * iy;
      const bool oldRoof = x > 12 && x < 16 && y > 12 && y < 16;
      const bool newRoof = x > 5 && x < 9 && y > 5 && y < 9;
      e1.appendPoint(kCorner + Eigen::Vector3d(x, y, oldRoof ? 108 : 100));
      const double jx = jitter(rng, 0.1), jy = jitter(rng, 0.1);
      e2.appendPoint(kCorner + Eigen::Vector3d(x + jx, y + jy, newRoof ? 110 : 100));
      clusters.push_back(y < 1 ? -1 : newRoof ? 1 : oldRoof ? 2 : x < 10 ? 0 : 3);
    }
  return {EpochPair(std::move(e1), std::move(e2)), clusters};
}

// The definitions of cluster_statistics.h, computed the slow way.
struct Reference {
  std::int64_t points = 0, isolated = 0;
  double dz = 0;
  std::set<std::pair<long, long>> cells;
};

std::map<std::int32_t, Reference> bruteForce(const Scene& s) {
  const PointCloud& e1 = s.pair.epoch1();
  const PointCloud& e2 = s.pair.epoch2();
  std::map<std::int32_t, Reference> ref;
  for (std::size_t i = 0; i < e2.size(); ++i) {
    if (s.clusters[i] < 0) continue;
    const Eigen::Vector3d p = e2.position(i);
    double best2 = 1e300, best3 = 1e300, zBelow = 0;
    for (std::size_t j = 0; j < e1.size(); ++j) {
      const Eigen::Vector3d q = e1.position(j);
      const double d2 = (p - q).head<2>().squaredNorm(), d3 = (p - q).squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        zBelow = q.z();
      }
      best3 = std::min(best3, d3);
    }
    Reference& r = ref[s.clusters[i]];
    ++r.points;
    r.dz += p.z() - zBelow;
    r.isolated += best3 > 1.0;
    const Eigen::Vector3d off = p - s.pair.origin();
    r.cells.insert({long(std::floor(off.x())), long(std::floor(off.y()))});
  }
  return ref;
}

}  // namespace

TEST_CASE("a new building and a demolition: hand-computed statistics") {
  const Scene s = makeScene();
  const ClusterStatsTable t = computeClusterStatistics(s.pair, s.clusters);
  REQUIRE(t.clusters.size() == 4);
  CHECK_EQ(t.points, std::int64_t(1600));
  CHECK_EQ(t.unclusteredPoints, std::int64_t(80));  // two rows of 40 with y < 1
  const ClusterStats* roof = t.find(1);
  REQUIRE(roof != nullptr);
  CHECK_EQ(roof->points, std::int64_t(64));
  CHECK_NEAR(roof->meanHeightChange, 10.0, 1e-4);   // roof 110 over ground 100
  CHECK_NEAR(roof->shareWithoutEpoch1, 1.0, 0);     // 10 m above everything of epoch 1
  CHECK_NEAR(roof->planArea, 16.0, 0);              // 4 x 4 cells of 1 m
  CHECK_NEAR(roof->centroid.z(), 110.0, 1e-4);
  CHECK_NEAR(roof->centroid.x(), kCorner.x() + 7.0, 0.05);  // absolute coordinates
  CHECK_NEAR(roof->bounds.min.z(), 110.0, 1e-4);
  CHECK(roof->bounds.min.x() > kCorner.x() + 5.0 && roof->bounds.max.x() < kCorner.x() + 9.0);
  const ClusterStats* gone = t.find(2);
  REQUIRE(gone != nullptr);
  CHECK_NEAR(gone->meanHeightChange, -8.0, 1e-4);  // ground 100 under a vanished roof at 108
  // Its inner points have no epoch-1 point within 1 m (the roof is 8 m up), the rim has ground.
  CHECK(gone->shareWithoutEpoch1 > 0.2 && gone->shareWithoutEpoch1 < 0.8);
  const ClusterStats* ground = t.find(0);
  CHECK_NEAR(ground->meanHeightChange, 0.0, 1e-4);
  CHECK_NEAR(ground->shareWithoutEpoch1, 0.0, 0);
  CHECK(t.find(5) == nullptr);
  CHECK(!t.hasFeatures);
  CHECK(roof->meanFeatures.empty());
}

TEST_CASE("every cluster matches a brute-force reference") {
  const Scene s = makeScene();
  const ClusterStatsTable t = computeClusterStatistics(s.pair, s.clusters);
  const auto ref = bruteForce(s);
  REQUIRE(ref.size() == t.clusters.size());
  for (const ClusterStats& c : t.clusters) {
    const Reference& r = ref.at(c.id);
    CHECK_EQ(c.points, r.points);
    CHECK_NEAR(c.meanHeightChange, r.dz / double(r.points), 1e-4);
    CHECK_NEAR(c.shareWithoutEpoch1, double(r.isolated) / double(r.points), 1e-12);
    CHECK_NEAR(c.planArea, double(r.cells.size()), 0);
  }
  // Coarser cells, larger radius: the options are honoured.
  ClusterStatisticsOptions o;
  o.cellSize = 2.0;
  o.newPointRadius = 20.0;
  const ClusterStatsTable coarse = computeClusterStatistics(s.pair, s.clusters, o);
  CHECK_NEAR(coarse.find(1)->planArea, 36.0, 0);  // (5.15, 8.85) spans 2 m cells 2, 3, 4
  CHECK_NEAR(coarse.find(1)->shareWithoutEpoch1, 0.0, 0);
}

TEST_CASE("deterministic whatever the number of threads; features averaged; errors") {
  Scene s = makeScene();
  // f_k = k + cluster id: the mean of f_k over a cluster is k + id.
  for (int f = 0; f < kHandCraftedFeatures; ++f) {
    std::vector<float> v(s.clusters.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(f + std::max(0, s.clusters[i]));
    s.pair.epoch2().add(featureName(f), v);
  }
  omp_set_num_threads(1);
  const nlohmann::json one = computeClusterStatistics(s.pair, s.clusters).toJson();
  omp_set_num_threads(2);
  const ClusterStatsTable t = computeClusterStatistics(s.pair, s.clusters);
  CHECK(t.toJson() == one);
  CHECK(t.hasFeatures);
  REQUIRE(t.find(3)->meanFeatures.size() == std::size_t(kHandCraftedFeatures));
  CHECK_NEAR(t.find(3)->meanFeatures[9], 12.0, 1e-9);
  CHECK_NEAR(t.find(1)->meanFeatures[0], 1.0, 1e-9);
  // JSON round trip (what a session stores).
  const ClusterStatsTable back = ClusterStatsTable::fromJson(t.toJson(), "s.json");
  CHECK(back.toJson() == t.toJson());
  CHECK_THROWS_WITH(ClusterStatsTable::fromJson(nlohmann::json::object(), "s.json"), "s.json: clusters.points");
  std::vector<std::int32_t> shorter(s.clusters.begin(), s.clusters.end() - 1);
  CHECK_THROWS_WITH(computeClusterStatistics(s.pair, shorter), "1599 cluster ids for 1600 points");
}

TEST_CASE("plan area by group and cluster ids with no data") {
  PointCloud c;
  for (double x : {0.1, 0.9, 1.1, 5.5}) c.appendPoint({x, 0.5, 0});
  const std::vector<double> a = planAreaByGroup(c, {0, 0, 0, 1}, 2, 1.0);
  CHECK_NEAR(a[0], 2.0, 0);  // cells 0 and 1
  CHECK_NEAR(a[1], 1.0, 0);
  CHECK_NEAR(planAreaByGroup(c, {0, 0, 0, 1}, 2, 0.5)[0], 0.75, 0);  // three 0.5 m cells
  std::uint16_t* id = c.addAttribute({attr::ClusterId, ScalarType::UInt16, "", 1.0, 0.0, 65535.0}).data<std::uint16_t>();
  id[0] = 3;
  id[1] = 65535;
  id[2] = 0;
  id[3] = 65534;
  CHECK(clusterIdsOf(c) == std::vector<std::int32_t>({3, -1, 0, 65534}));
  c.removeAttribute(attr::ClusterId);
  CHECK_THROWS_WITH(clusterIdsOf(c, "km.las"), "km.las: no 'cluster_id' attribute");
}

TEST_CASE("a cancelled computation stops with Cancelled") {
  struct CancelAtOnce : Progress {
    void report(double, const std::string&) override {}
    bool cancelRequested() const override { return true; }
  } cancel;
  const Scene s = makeScene();
  bool cancelled = false;
  try {
    computeClusterStatistics(s.pair, s.clusters, {}, cancel);
  } catch (const Cancelled&) {
    cancelled = true;
  }
  CHECK(cancelled);
}

TEST_CASE("the per-point measures on a planar grid are the k-d trees' definitions") {
  const Scene s = makeScene();
  const PointCloud& e1 = s.pair.epoch1();
  const PointCloud& e2 = s.pair.epoch2();
  const PlanarGrid grid1(e1.positions(), e1.size());
  std::vector<float> gridSq;
  const PointChange change = pointChangeOf(s.pair, grid1, {}, &gridSq);
  const KdTree planar(e1, 2), spatial(e1, 3);
  REQUIRE(change.heightChange.size() == e2.size());
  REQUIRE(gridSq.size() == e2.size());
  std::size_t unique = 0;
  for (std::size_t i = 0; i < e2.size(); ++i) {
    std::uint32_t j[2];
    float planarSq[2], spatialSq;
    planar.knn(e2.positions() + 3 * i, 2, j, planarSq);
    spatial.nearest(e2.positions() + 3 * i, &spatialSq);
    CHECK_EQ(gridSq[i], planarSq[0]);
    if (planarSq[0] < planarSq[1]) {  // one planar-nearest point: the height change is to it
      CHECK_EQ(change.heightChange[i], e2.positions()[3 * i + 2] - e1.positions()[3 * j[0] + 2]);
      ++unique;
    }
    CHECK_EQ(bool(change.withoutEpoch1[i]), double(spatialSq) > 1.0);
  }
  CHECK(unique > e2.size() / 2);
  // The table from them is computeClusterStatistics' table.
  CHECK(statisticsFromPointChange(e2, s.clusters, change, {}).toJson() == computeClusterStatistics(s.pair, s.clusters).toJson());
  // The demolished roof's ground: epoch 1 had the roof 8 m above it.
  CHECK_NEAR(computeClusterStatistics(s.pair, s.clusters).find(2)->meanHeightChange, -8.0, 1e-4);
  const PlanarGrid part(e1.positions(), 100);
  CHECK_THROWS_WITH(pointChangeOf(s.pair, part), "epoch 1: a planar grid of 100 points for 1600");
}

TEST_CASE("share outside epoch 1: where epoch 1 has no point within the coverage radius in plan") {
  // Epoch 1 surveyed x < 10 only; epoch 2 reaches x < 20 (flat ground everywhere, no change).
  PointCloud e1, e2;
  e1.setOrigin(kCorner);
  e2.setOrigin(kCorner);
  std::vector<std::int32_t> clusters;
  for (int ix = 0; ix < 40; ++ix)
    for (int iy = 0; iy < 20; ++iy) {
      const double x = 0.25 + 0.5 * ix, y = 0.25 + 0.5 * iy;
      if (x < 10) e1.appendPoint(kCorner + Eigen::Vector3d(x, y, 100));
      e2.appendPoint(kCorner + Eigen::Vector3d(x, y, 100));
      clusters.push_back(x < 10 ? 0 : x < 15 ? 1 : 2);  // surveyed, within 5 m of it, beyond
    }
  const EpochPair pair(std::move(e1), std::move(e2));
  const ClusterStatsTable t = computeClusterStatistics(pair, clusters);
  CHECK_EQ(t.find(0)->shareOutsideEpoch1, 0.0);
  CHECK_EQ(t.find(1)->shareOutsideEpoch1, 0.0);  // up to 5.0 m from epoch 1's last column (inclusive)
  CHECK_EQ(t.find(2)->shareOutsideEpoch1, 1.0);  // 5.5 m and beyond
  CHECK_EQ(t.find(2)->shareWithoutEpoch1, 1.0);  // "new", though nothing changed
  ClusterStatisticsOptions wide;
  wide.coverageRadius = 11.0;
  CHECK_EQ(computeClusterStatistics(pair, clusters, wide).find(2)->shareOutsideEpoch1, 0.0);
  // Round trip; a table written before the field reads 0.
  nlohmann::json j = t.toJson();
  CHECK_EQ(ClusterStatsTable::fromJson(j, "t.json").find(2)->shareOutsideEpoch1, 1.0);
  for (auto& row : j["clusters"]) row.erase("share_outside_epoch1");
  CHECK_EQ(ClusterStatsTable::fromJson(j, "t.json").find(2)->shareOutsideEpoch1, 0.0);
  wide.coverageRadius = 0;
  CHECK_THROWS_WITH(computeClusterStatistics(pair, clusters, wide), "the radius and the cell size must be positive");
}

// A tile predicted cell by cell adds its cells' statistics one after the other: the whole's table
// (the same counts, plan areas, boxes; means but for the rounding of the sums' order), in any
// order of parts and wherever a cell's edge cuts a plan cell.
TEST_CASE("statistics added part by part are the whole's") {
  Scene s = makeScene();
  for (int f = 0; f < kHandCraftedFeatures; ++f) {
    std::vector<float> v(s.clusters.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(f) + 0.01f * float(i % 13);
    s.pair.epoch2().add(featureName(f), v);
  }
  std::vector<float> margin(s.clusters.size());
  for (std::size_t i = 0; i < margin.size(); ++i) margin[i] = 0.1f * float(i % 7);
  s.pair.epoch2().add("cluster_margin", margin);
  const PlanarGrid grid1(s.pair.epoch1().positions(), s.pair.epoch1().size());
  const PointChange change = pointChangeOf(s.pair, grid1);
  const ClusterStatsTable whole = statisticsFromPointChange(s.pair.epoch2(), s.clusters, change, {});
  // Cells of 3.3 m in plan (their edges cut the 1 m plan cells), added from the last.
  const PointCloud& e2 = s.pair.epoch2();
  std::map<std::pair<int, int>, std::vector<std::uint32_t>> cells;
  for (std::uint32_t i = 0; i < e2.size(); ++i) {
    const Eigen::Vector3f p = e2.offsetAt(i);
    cells[{int(std::floor(p.x() / 3.3)), int(std::floor(p.y() / 3.3))}].push_back(i);
  }
  REQUIRE(cells.size() > 30);
  ClusterStatsAccumulator parts;
  for (auto c = cells.rbegin(); c != cells.rend(); ++c) {
    std::vector<std::int32_t> ids;
    PointChange mine;
    for (std::uint32_t i : c->second) {
      ids.push_back(s.clusters[i]);
      mine.heightChange.push_back(change.heightChange[i]);
      mine.withoutEpoch1.push_back(change.withoutEpoch1[i]);
      mine.outsideEpoch1.push_back(change.outsideEpoch1[i]);
    }
    parts.add(e2.subset(c->second), ids, mine);
  }
  const ClusterStatsTable t = parts.table();
  CHECK_EQ(t.points, whole.points);
  CHECK_EQ(t.unclusteredPoints, whole.unclusteredPoints);
  CHECK(t.hasFeatures);
  REQUIRE(t.clusters.size() == whole.clusters.size());
  for (std::size_t r = 0; r < t.clusters.size(); ++r) {
    const ClusterStats &a = t.clusters[r], &b = whole.clusters[r];
    CHECK_EQ(a.id, b.id);
    CHECK_EQ(a.points, b.points);
    CHECK_EQ(a.planArea, b.planArea);
    CHECK_EQ(a.shareWithoutEpoch1, b.shareWithoutEpoch1);
    CHECK((a.bounds.min - b.bounds.min).norm() == 0 && (a.bounds.max - b.bounds.max).norm() == 0);
    CHECK_NEAR(a.meanHeightChange, b.meanHeightChange, 1e-9);
    CHECK_NEAR((a.centroid - b.centroid).norm(), 0.0, 1e-6);
    CHECK_NEAR(a.meanMargin, b.meanMargin, 1e-9);
    for (int f = 0; f < kHandCraftedFeatures; ++f) CHECK_NEAR(a.meanFeatures[std::size_t(f)], b.meanFeatures[std::size_t(f)], 1e-9);
  }
  CHECK(whole.find(2)->planArea > 10);  // the demolition's cells: areas that can differ
  ClusterStatsAccumulator odd;
  odd.add(e2, s.clusters, change);
  PointCloud bare = e2.subset({0, 1});
  bare.removeAttribute("cluster_margin");
  CHECK_THROWS_WITH(odd.add(bare, {0, 0}, PointChange{{0, 0}, {0, 0}, {0, 0}}), "other channels than the first");
}
