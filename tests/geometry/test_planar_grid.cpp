// The planar grid's searches against brute force and the k-d tree (same float arithmetic):
// nearest in plan within a radius, any point within a 3-D radius, and the nearest at any
// distance (queries far outside the cloud go to the k-d tree fallback).
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/rng.h"
#include "geometry/kd_tree.h"
#include "geometry/planar_grid.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
// The lowest index among the planar-nearest points within r (kNoNeighbour: none), by brute force.
std::uint32_t bruteNearest(const std::vector<float>& p, const float* q, float r, float* sq) {
  std::uint32_t best = kNoNeighbour;
  float bestSq = r * r;
  for (std::size_t i = 0; i < p.size() / 3; ++i) {
    const float dx = p[3 * i] - q[0], dy = p[3 * i + 1] - q[1];
    const float d = dx * dx + dy * dy;
    if (d < bestSq || (d == bestSq && best == kNoNeighbour)) bestSq = d, best = std::uint32_t(i);
  }
  *sq = bestSq;
  return best;
}

bool bruteAny(const std::vector<float>& p, const float* q, double r) {
  for (std::size_t i = 0; i < p.size() / 3; ++i) {
    const float dx = p[3 * i] - q[0], dy = p[3 * i + 1] - q[1], dz = p[3 * i + 2] - q[2];
    if (double(dx * dx + dy * dy + dz * dz) <= r * r) return true;
  }
  return false;
}

// A tile-like cloud: ground with holes (no points in a disc), walls (many points on one x, y),
// and far-off coordinates.
std::vector<float> tile(Rng& rng, int n) {
  std::vector<float> pts;
  for (int i = 0; i < n; ++i) {
    const float x = float(1200 + 80 * uniform01(rng)), y = float(-800 + 50 * uniform01(rng));
    if (std::hypot(x - 1240, y - 775) < 6) continue;
    const float z = uniform01(rng) < 0.8 ? float(0.3 * uniform01(rng)) : float(12 * uniform01(rng));
    pts.insert(pts.end(), {x, y, z});
  }
  for (int k = 0; k < 50; ++k) pts.insert(pts.end(), {1210.5f, -790.25f, float(k) * 0.2f});
  return pts;
}
}  // namespace

TEST_CASE("nearest in plan within a radius equals brute force, ties to the lowest index") {
  Rng rng(41);
  const std::vector<float> pts = tile(rng, 12000);
  for (float cell : {0.0f, 0.3f, 4.0f}) {
    const PlanarGrid grid(pts.data(), pts.size() / 3, cell);
    CHECK_EQ(grid.size(), pts.size() / 3);
    for (int t = 0; t < 600; ++t) {
      float q[3] = {float(1190 + 100 * uniform01(rng)), float(-810 + 70 * uniform01(rng)), 0};
      if (t == 0) q[0] = 1210.5f, q[1] = -790.25f;  // on the wall: 50 points at distance 0
      if (t == 1) q[0] = 1240, q[1] = -775;         // in the hole
      for (float r : {0.5f, 2.0f, 7.0f}) {
        float a, b;
        const std::uint32_t got = grid.nearestInPlan(q, r, &a);
        const std::uint32_t want = bruteNearest(pts, q, r, &b);
        CHECK_EQ(got, want);
        if (want != kNoNeighbour) CHECK_EQ(a, b);
      }
    }
  }
  // A point exactly at the radius belongs (inclusive, like KdTree's radius queries).
  const std::vector<float> two = {0, 0, 0, 3, 4, 0};
  const PlanarGrid g(two.data(), 2, 1.0f);
  const float q[3] = {3, 0, 9};
  float sq;
  CHECK_EQ(g.nearestInPlan(q, 3.0f, &sq), 0u);  // both at 3 m: the lower index
  CHECK_EQ(sq, 9.0f);
  CHECK_EQ(g.nearestInPlan(q, 2.99f), kNoNeighbour);
}

TEST_CASE("any point within a 3-D radius equals brute force") {
  Rng rng(42);
  const std::vector<float> pts = tile(rng, 8000);
  const PlanarGrid grid(pts.data(), pts.size() / 3);
  std::vector<float> queries;
  for (int t = 0; t < 800; ++t)
    queries.insert(queries.end(), {float(1190 + 100 * uniform01(rng)), float(-810 + 70 * uniform01(rng)), float(-1 + 14 * uniform01(rng))});
  const std::vector<std::uint8_t> batch = grid.anyWithinBatch(queries.data(), queries.size() / 3, 1.0);
  int hits = 0;
  for (std::size_t t = 0; t < queries.size() / 3; ++t) {
    const bool want = bruteAny(pts, &queries[3 * t], 1.0);
    CHECK_EQ(bool(batch[t]), want);
    CHECK_EQ(grid.anyWithin(&queries[3 * t], 0.4), bruteAny(pts, &queries[3 * t], 0.4));
    hits += want;
  }
  CHECK(hits > 100);  // both answers occur
  CHECK(hits < 700);
  const float exact[3] = {pts[0], pts[1], pts[2] + 1.0f};
  CHECK(grid.anyWithin(exact, double(exact[2] - pts[2])));
}

TEST_CASE("nearest at any distance: the grid near the cloud, the k-d tree far from it") {
  Rng rng(43);
  const std::vector<float> pts = tile(rng, 6000);
  const PlanarGrid grid(pts.data(), pts.size() / 3);
  const KdTree tree(pts.data(), pts.size() / 3, 2);
  std::vector<float> queries;
  for (int t = 0; t < 500; ++t)  // inside, and up to 300 m beyond the cloud (epoch 2 past epoch 1)
    queries.insert(queries.end(), {float(900 + 700 * uniform01(rng)), float(-1100 + 600 * uniform01(rng)), 0});
  std::vector<float> sq;
  const std::vector<std::uint32_t> got = grid.nearestInPlanAnywhere(queries.data(), queries.size() / 3, &sq);
  int far = 0;
  for (std::size_t t = 0; t < got.size(); ++t) {
    float want;
    tree.nearest(&queries[3 * t], &want);
    REQUIRE(got[t] < pts.size() / 3);
    CHECK_EQ(sq[t], want);
    const float dx = pts[3 * got[t]] - queries[3 * t], dy = pts[3 * got[t] + 1] - queries[3 * t + 1];
    CHECK_EQ(dx * dx + dy * dy, want);
    far += want > 100.0f;
  }
  CHECK(far > 100);
}

TEST_CASE("an empty grid finds nothing") {
  const PlanarGrid grid(nullptr, 0);
  const float q[3] = {0, 0, 0};
  CHECK_EQ(grid.nearestInPlan(q, 10.0f), kNoNeighbour);
  CHECK(!grid.anyWithin(q, 10.0));
  CHECK_EQ(grid.nearestInPlanAnywhere(q, 1)[0], kNoNeighbour);
}

TEST_CASE("a cloud the grid cannot split is searched through k-d trees, with the same answers") {
  Rng rng(44);
  std::vector<float> tileOnly = tile(rng, 6000);
  CHECK(!PlanarGrid(tileOnly.data(), tileOnly.size() / 3).usesTrees());
  // One stray point 400 km away: the box is so wide that the cells hold the whole tile each.
  std::vector<float> stray = tileOnly;
  stray.insert(stray.end(), {4.0e5f, 3.0e5f, 0});
  // Every point on one vertical line (a degenerate scan): one cell holds them all.
  std::vector<float> line;
  for (int k = 0; k < 3000; ++k) line.insert(line.end(), {5.0f, 7.0f, float(k) * 0.01f});
  for (const std::vector<float>* pts : {&stray, &line}) {
    const PlanarGrid grid(pts->data(), pts->size() / 3);
    CHECK(grid.usesTrees());
    const KdTree planar(pts->data(), pts->size() / 3, 2);
    for (int t = 0; t < 300; ++t) {
      const float q[3] = {float(1190 + 100 * uniform01(rng)), float(-810 + 70 * uniform01(rng)), float(12 * uniform01(rng))};
      float got, want;
      const std::uint32_t i = grid.nearestInPlan(q, 5.0f, &got);
      if (bruteNearest(*pts, q, 5.0f, &want) == kNoNeighbour) {
        CHECK_EQ(i, kNoNeighbour);
      } else {
        REQUIRE(i != kNoNeighbour);
        CHECK_EQ(got, want);
      }
      CHECK_EQ(grid.anyWithin(q, 1.0), bruteAny(*pts, q, 1.0));
      float anywhere;
      planar.nearest(q, &anywhere);
      std::vector<float> sq;
      grid.nearestInPlanAnywhere(q, 1, &sq);
      CHECK_EQ(sq[0], anywhere);
    }
  }
}

TEST_CASE("vertical cylinders: the points within a planar radius and their highest z equal brute force, grid or trees") {
  Rng rng(45);
  std::vector<float> pts = tile(rng, 9000);
  std::vector<float> stray = pts;
  stray.insert(stray.end(), {4.0e5f, 3.0e5f, 0});  // a grid that falls back to trees
  for (const std::vector<float>* cloud : {&pts, &stray}) {
    for (float cell : {0.0f, 0.4f, 3.0f}) {
      const PlanarGrid grid(cloud->data(), cloud->size() / 3, cloud == &stray ? 0.0f : cell);
      const std::size_t n = cloud->size() / 3;
      int found = 0, interior = 0;
      for (int t = 0; t < 300; ++t) {
        float q[3] = {float(1190 + 100 * uniform01(rng)), float(-810 + 70 * uniform01(rng)), float(12 * uniform01(rng))};
        if (t == 0) q[0] = 1210.5f, q[1] = -790.25f;  // on the wall
        if (t == 1) q[0] = (*cloud)[3], q[1] = (*cloud)[4] + 3.0f;  // a point exactly at 3 m
        for (float r : {0.75f, 3.0f}) {
          std::vector<std::uint32_t> got;
          std::vector<float> gotSq;
          grid.radius(q, r, got, &gotSq);
          std::vector<std::pair<std::uint32_t, float>> mine, want;
          for (std::size_t k = 0; k < got.size(); ++k) mine.push_back({got[k], gotSq[k]});
          float top = q[2];
          for (std::size_t i = 0; i < n; ++i) {
            const float dx = (*cloud)[3 * i] - q[0], dy = (*cloud)[3 * i + 1] - q[1];
            const float d = dx * dx + dy * dy;
            if (d <= r * r) want.push_back({std::uint32_t(i), d}), top = std::max(top, (*cloud)[3 * i + 2]);
          }
          std::sort(mine.begin(), mine.end());
          CHECK((mine == want));
          CHECK_EQ(grid.topWithin(q, r, q[2]), top);
          found += !want.empty();
          interior += r > 4 * grid.cellSize();
        }
      }
      CHECK(found > 300);
      if (cloud == &pts && cell == 0.4f) CHECK(interior > 0);  // radii spanning cells wholly inside the circle
    }
  }
}
