// Ball and vertical-cylinder counts against brute force (same float arithmetic).
#include <cmath>

#include "common/rng.h"
#include "geometry/column_counter.h"
#include "geometry/kd_tree.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
ColumnCounter::Counts brute(const std::vector<float>& p, const float* q, float r) {
  ColumnCounter::Counts n;
  const float r2 = r * r;
  for (std::size_t i = 0; i < p.size(); i += 3) {
    const float dx = p[i] - q[0], dy = p[i + 1] - q[1], dz = p[i + 2] - q[2];
    const float p2 = dx * dx + dy * dy;
    n.cylinder += p2 <= r2;
    n.ball += p2 + dz * dz <= r2;
  }
  return n;
}
}  // namespace

TEST_CASE("ball and cylinder counts equal brute force") {
  Rng rng(31);
  std::vector<float> pts;
  // A terrain-like layer plus tall columns (walls, trees) and far-off offsets like a real tile.
  for (int i = 0; i < 20000; ++i) {
    const float x = float(1200 + 60 * uniform01(rng)), y = float(-800 + 60 * uniform01(rng));
    const float z = uniform01(rng) < 0.7 ? float(0.3 * uniform01(rng)) : float(15 * uniform01(rng));
    pts.insert(pts.end(), {x, y, z});
  }
  // Exact-boundary configurations: points at planar distance exactly 5 and 3-D distance 5.
  pts.insert(pts.end(), {1230, -770, 0, 1233, -766, 0, 1230, -770, 5, 1233, -766, 1});
  for (float radius : {5.0f, 2.0f}) {
    ColumnCounter counter(pts.data(), pts.size() / 3, radius);
    CHECK_EQ(counter.size(), pts.size() / 3);
    for (int t = 0; t < 400; ++t) {
      float q[3] = {float(1195 + 70 * uniform01(rng)), float(-805 + 70 * uniform01(rng)), float(-2 + 18 * uniform01(rng))};
      if (t == 0) q[0] = 1230, q[1] = -770, q[2] = 0;
      for (float r : {radius, radius * 0.6f, radius * 1.7f}) {
        const auto a = counter.count(q, r), b = brute(pts, q, r);
        CHECK_EQ(a.ball, b.ball);
        CHECK_EQ(a.cylinder, b.cylinder);
      }
    }
  }
}

TEST_CASE("counts agree with the k-d tree's inclusive radius queries") {
  Rng rng(32);
  std::vector<float> pts;
  for (int i = 0; i < 5000; ++i) pts.insert(pts.end(), {float(30 * uniform01(rng)), float(30 * uniform01(rng)), float(10 * uniform01(rng))});
  ColumnCounter counter(pts.data(), pts.size() / 3, 5);
  KdTree t3(pts.data(), pts.size() / 3, 3), t2(pts.data(), pts.size() / 3, 2);
  for (int t = 0; t < 200; ++t) {
    const float q[3] = {float(30 * uniform01(rng)), float(30 * uniform01(rng)), float(10 * uniform01(rng))};
    const auto n = counter.count(q, 5);
    CHECK_EQ(n.ball, t3.countWithin(q, 5));
    CHECK_EQ(n.cylinder, t2.countWithin(q, 5));
  }
}

TEST_CASE("empty and degenerate clouds") {
  ColumnCounter empty(nullptr, 0, 5);
  const float q[3] = {0, 0, 0};
  CHECK_EQ(empty.count(q, 5).cylinder, std::size_t(0));
  const std::vector<float> one = {1, 1, 1, 1, 1, 1};  // two coincident points
  ColumnCounter c(one.data(), 2, 5);
  CHECK_EQ(c.count(q, 5).ball, std::size_t(2));
  CHECK_EQ(c.count(q, 1).ball, std::size_t(0));
  // A huge sparse extent must not allocate a huge grid.
  const std::vector<float> far = {0, 0, 0, 1e6f, 1e6f, 0};
  ColumnCounter f(far.data(), 2, 5);
  CHECK_EQ(f.count(q, 5).cylinder, std::size_t(1));
}
