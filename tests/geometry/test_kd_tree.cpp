// k-d tree against brute force: kNN, radius (ball and 2-D cylinder), counts, cross-epoch
// queries, batch vs single, radiusBatch keeping the nearest at the limit.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/rng.h"
#include "geometry/kd_tree.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
std::vector<float> randomPoints(Rng& rng, std::size_t n, float extent, float height) {
  std::vector<float> p(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    p[3 * i] = float(extent * uniform01(rng));
    p[3 * i + 1] = float(extent * uniform01(rng));
    p[3 * i + 2] = float(height * uniform01(rng));
  }
  return p;
}

// Same float arithmetic as nanoflann's L2_Simple_Adaptor (sum of squared float differences).
float sqDist(const float* a, const float* b, int dims) {
  float s = 0;
  for (int d = 0; d < dims; ++d) s += (a[d] - b[d]) * (a[d] - b[d]);
  return s;
}

// (sqDistance, index) of every point, sorted by distance then index.
std::vector<std::pair<float, std::uint32_t>> bruteSorted(const std::vector<float>& pts, const float* q, int dims) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::size_t i = 0; i < pts.size() / 3; ++i) all.push_back({sqDist(&pts[3 * i], q, dims), std::uint32_t(i)});
  std::sort(all.begin(), all.end());
  return all;
}

std::vector<std::uint32_t> bruteRadius(const std::vector<float>& pts, const float* q, float r, int dims) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < pts.size() / 3; ++i)
    if (sqDist(&pts[3 * i], q, dims) <= r * r) out.push_back(std::uint32_t(i));
  return out;
}
}  // namespace

TEST_CASE("kNN equals brute force (3-D and 2-D), sorted, k > n truncated") {
  Rng rng(11);
  const std::vector<float> pts = randomPoints(rng, 2000, 50, 20);
  for (int dims : {3, 2}) {
    KdTree tree(pts.data(), pts.size() / 3, dims);
    CHECK_EQ(tree.size(), std::size_t(2000));
    for (int t = 0; t < 100; ++t) {
      const std::vector<float> q = randomPoints(rng, 1, 60, 25);
      const auto ref = bruteSorted(pts, q.data(), dims);
      std::uint32_t idx[16];
      float dist[16];
      REQUIRE(tree.knn(q.data(), 16, idx, dist) == 16);
      for (int k = 0; k < 16; ++k) {
        CHECK_NEAR(dist[k], ref[k].first, 1e-6 * (1 + ref[k].first));
        CHECK_NEAR(sqDist(&pts[3 * idx[k]], q.data(), dims), ref[k].first, 1e-6 * (1 + ref[k].first));
      }
      float d = 0;
      CHECK_EQ(tree.nearest(q.data(), &d), ref[0].second);
    }
  }
  const std::vector<float> few = randomPoints(rng, 5, 1, 1);
  KdTree small(few.data(), 5);
  std::uint32_t idx[8];
  float dist[8];
  CHECK_EQ(small.knn(few.data(), 8, idx, dist), std::size_t(5));
  CHECK_EQ(idx[0], 0u);  // the query point itself
  CHECK_EQ(dist[0], 0.0f);
}

TEST_CASE("knnByIndex: the first k by (distance, index) on a grid full of ties, whatever the tree") {
  // Integer grid cells with holes: many cells at each distance. A tree over all of them and one
  // over a band of rows (smrf.cpp's strips) must answer alike where the band holds the k-th's
  // distance; brute force says which.
  Rng rng(13);
  std::vector<float> grid, band;
  std::vector<std::uint32_t> bandToGrid;
  for (int r = 0; r < 60; ++r)
    for (int c = 0; c < 40; ++c) {
      if (uniform01(rng) < 0.3) continue;
      if (r >= 20 && r < 45) {
        bandToGrid.push_back(std::uint32_t(grid.size() / 3));
        band.insert(band.end(), {float(c), float(r - 20), 0.0f});
      }
      grid.insert(grid.end(), {float(c), float(r), 0.0f});
    }
  const KdTree whole(grid.data(), grid.size() / 3, 2), part(band.data(), band.size() / 3, 2);
  std::size_t tiesAtK = 0;
  for (int t = 0; t < 300; ++t) {
    const float q[3] = {float(int(40 * uniform01(rng))), float(26 + int(12 * uniform01(rng))), 0.0f};
    const auto ref = bruteSorted(grid, q, 2);
    std::uint32_t idx[8], bidx[8];
    float dist[8], bdist[8];
    REQUIRE(whole.knnByIndex(q, 8, idx, dist) == 8);
    tiesAtK += ref[8].first == ref[7].first;
    for (int k = 0; k < 8; ++k) {
      CHECK_EQ(idx[k], ref[std::size_t(k)].second);
      CHECK_EQ(dist[k], ref[std::size_t(k)].first);
    }
    const float qb[3] = {q[0], q[1] - 20, 0.0f};
    REQUIRE(part.knnByIndex(qb, 8, bidx, bdist) == 8);
    for (int k = 0; k < 8; ++k) CHECK_EQ(bandToGrid[bidx[k]], idx[k]);
  }
  CHECK(tiesAtK > 50);  // the case that knn leaves to the tree
  std::uint32_t idx[8];
  float dist[8];
  CHECK_EQ(whole.knnByIndex(grid.data(), 0, idx, dist), std::size_t(0));
  const KdTree none(grid.data(), 0, 2);
  CHECK_EQ(none.knnByIndex(grid.data(), 8, idx, dist), std::size_t(0));
}

TEST_CASE("radius and countWithin equal brute force (ball and vertical cylinder)") {
  Rng rng(12);
  const std::vector<float> pts = randomPoints(rng, 3000, 40, 30);
  for (int dims : {3, 2}) {
    KdTree tree(pts.data(), pts.size() / 3, dims);
    std::vector<std::uint32_t> found;
    std::vector<float> dist;
    for (int t = 0; t < 100; ++t) {
      const std::vector<float> q = randomPoints(rng, 1, 40, 30);
      const float r = float(0.5 + 6 * uniform01(rng));
      const std::vector<std::uint32_t> ref = bruteRadius(pts, q.data(), r, dims);
      tree.radius(q.data(), r, found, &dist);
      std::sort(found.begin(), found.end());
      CHECK(found == ref);
      CHECK_EQ(tree.countWithin(q.data(), r), ref.size());
      tree.radius(q.data(), r, found, &dist, true);
      CHECK(std::is_sorted(dist.begin(), dist.end()));
      CHECK_EQ(found.size(), ref.size());
    }
  }
}

TEST_CASE("radius is inclusive: a point exactly at r is found") {
  const std::vector<float> pts = {3, 4, 0, 0, 0, 7, 6, 8, 0};
  KdTree t3(pts.data(), 3, 3), t2(pts.data(), 3, 2);
  const float q[3] = {0, 0, 0};
  CHECK_EQ(t3.countWithin(q, 5), std::size_t(1));  // (0,0,7) is 7 away in 3-D
  CHECK_EQ(t2.countWithin(q, 5), std::size_t(2));  // ... but 0 in plan
  CHECK_EQ(t2.countWithin(q, 10), std::size_t(3));
  std::vector<std::uint32_t> found;
  t3.radius(q, 5, found);
  CHECK(found == (std::vector<std::uint32_t>{0}));
}

TEST_CASE("cross-epoch queries: queries from another cloud") {
  Rng rng(13);
  const std::vector<float> a = randomPoints(rng, 1500, 30, 10), b = randomPoints(rng, 700, 30, 10);
  KdTree tree(a.data(), a.size() / 3);
  std::vector<float> d;
  const std::vector<std::uint32_t> nn = tree.nearestBatch(b.data(), b.size() / 3, &d);
  for (std::size_t i = 0; i < b.size() / 3; ++i) {
    const auto ref = bruteSorted(a, &b[3 * i], 3);
    CHECK_EQ(nn[i], ref[0].second);
    CHECK_NEAR(d[i], ref[0].first, 1e-6);
  }
  KdTree empty(a.data(), 0);
  CHECK_EQ(empty.nearest(b.data()), kNoNeighbour);
  CHECK_EQ(empty.countWithin(b.data(), 100), std::size_t(0));
  const std::vector<std::uint32_t> none = empty.nearestBatch(b.data(), 2);
  CHECK_EQ(none[1], kNoNeighbour);
}

TEST_CASE("knnBatch equals single queries") {
  Rng rng(14);
  const std::vector<float> pts = randomPoints(rng, 4000, 30, 10);
  KdTree tree(pts.data(), pts.size() / 3);
  const NeighbourTable t = tree.knnBatch(pts.data(), 4000, 10);
  CHECK_EQ(t.rows, std::size_t(4000));
  CHECK_EQ(t.cols, std::size_t(10));
  std::uint32_t idx[10];
  float dist[10];
  for (std::size_t q = 0; q < 4000; q += 7) {
    tree.knn(&pts[3 * q], 10, idx, dist);
    for (int k = 0; k < 10; ++k) {
      CHECK_EQ(t.at(q, k), idx[k]);
      CHECK_EQ(t.sqDistance[q * 10 + k], dist[k]);
    }
    CHECK_EQ(t.count(q), std::size_t(10));
  }
}

TEST_CASE("radiusBatch: all within r, or the nearest maxNeighbours when the limit is reached") {
  Rng rng(15);
  const std::vector<float> pts = randomPoints(rng, 3000, 20, 5);
  const std::vector<float> queries = randomPoints(rng, 300, 24, 6);
  KdTree tree(pts.data(), pts.size() / 3);
  for (float r : {0.3f, 1.0f, 2.5f}) {
    const std::size_t maxN = 12;
    const NeighbourTable t = tree.radiusBatch(queries.data(), 300, r, maxN);
    bool sawFull = false, sawPartial = false;
    for (std::size_t q = 0; q < 300; ++q) {
      const auto ref = bruteSorted(pts, &queries[3 * q], 3);
      std::size_t within = 0;
      while (within < ref.size() && ref[within].first <= r * r) ++within;
      const std::size_t expect = std::min(within, maxN);
      REQUIRE(t.count(q) == expect);
      sawFull |= within > maxN;
      sawPartial |= within < maxN;
      for (std::size_t c = 0; c < expect; ++c) {
        CHECK_NEAR(t.sqDistance[q * maxN + c], ref[c].first, 1e-6);
        CHECK(t.sqDistance[q * maxN + c] <= r * r);
      }
      for (std::size_t c = expect; c < maxN; ++c) CHECK_EQ(t.at(q, c), kNoNeighbour);
    }
    if (r > 2) CHECK(sawFull);
    if (r < 0.5f) CHECK(sawPartial);
  }
  const NeighbourTable none = tree.radiusBatch(queries.data(), 3, 1, 0);
  CHECK_EQ(none.cols, std::size_t(0));
}

TEST_CASE("the tree can be built from a PointCloud and moved") {
  PointCloud c;
  c.appendPoint({1, 2, 3});
  c.appendPoint({4, 5, 6});
  KdTree a(c);
  KdTree b(std::move(a));
  const float q[3] = {4, 5, 6.1f};
  CHECK_EQ(b.nearest(q), 1u);
  CHECK_THROWS_WITH(KdTree(c.positions(), c.size(), 4), "dims");
}
