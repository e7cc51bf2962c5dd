// The Z-order permutation and the k-d tree over a Z-ordered copy (geometry/spatial_order.h), which
// the baselines and the hand-crafted features visit their queries in.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/rng.h"
#include "geometry/spatial_order.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("Z-order is a permutation, groups near points, and puts non-finite points last") {
  Rng rng(deriveSeed(kDefaultSeed, 4));
  std::vector<float> xyz;
  for (int i = 0; i < 5000; ++i)
    for (int k = 0; k < 3; ++k) xyz.push_back(float(100 * uniform01(rng)));
  xyz[3 * 17 + 1] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<std::uint32_t> order = spatialOrder(xyz.data(), 5000);
  std::vector<int> seen(5000, 0);
  for (std::uint32_t i : order) seen[i]++;
  CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  CHECK_EQ(order.back(), std::uint32_t(17));
  // Consecutive points in Z-order are much closer than consecutive input points.
  double zStep = 0, inputStep = 0;
  for (std::size_t k = 1; k + 1 < order.size(); ++k) {
    auto p = [&](std::uint32_t i) { return Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]); };
    zStep += (p(order[k]) - p(order[k - 1])).norm();
    if (k != 17 && k != 18) inputStep += (p(std::uint32_t(k)) - p(std::uint32_t(k - 1))).norm();
  }
  CHECK(zStep < 0.25 * inputStep);
  const SortedKdTree sorted(xyz.data(), 5000);
  const float q[3] = {50, 50, 50};
  const std::uint32_t n = sorted.original()[sorted.tree().nearest(q)];
  const KdTree plain(xyz.data(), 5000);
  CHECK_EQ(n, plain.nearest(q));
}

// A flat cloud (200 m x 200 m x 0.2 m, as ALS ground): cells are cubes in metres, so 64
// consecutive points cover about the square that holds 64 points (11.3 m at 0.5 points/m²), not a
// thin slab across the tile (cells scaled per axis: 55 m).
TEST_CASE("Z-order of a flat cloud keeps consecutive points together in the plane") {
  Rng rng(deriveSeed(kDefaultSeed, 5));
  std::vector<float> xyz;
  for (int i = 0; i < 20000; ++i)
    xyz.insert(xyz.end(), {float(200 * uniform01(rng)), float(200 * uniform01(rng)), float(0.2 * uniform01(rng))});
  const std::vector<std::uint32_t> order = spatialOrder(xyz.data(), 20000);
  double spans = 0;
  int blocks = 0;
  for (std::size_t b = 0; b + 64 <= order.size(); b += 64, ++blocks) {
    float lo[2] = {1e9f, 1e9f}, hi[2] = {-1e9f, -1e9f};
    for (std::size_t k = b; k < b + 64; ++k)
      for (int d = 0; d < 2; ++d)
        lo[d] = std::min(lo[d], xyz[3 * order[k] + d]), hi[d] = std::max(hi[d], xyz[3 * order[k] + d]);
    spans += std::max(hi[0] - lo[0], hi[1] - lo[1]);
  }
  CHECK(spans / blocks < 3 * std::sqrt(64 / 0.5));
}
