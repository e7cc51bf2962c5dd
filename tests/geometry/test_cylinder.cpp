// Cylinder extraction, joint-minimum normalisation and centre generation against brute force.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "cloud/epoch_pair.h"
#include "common/rng.h"
#include "geometry/cylinder.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
PointCloud randomCloud(Rng& rng, std::size_t n, const Eigen::Vector3d& origin, double extent, double height) {
  PointCloud c;
  c.setOrigin({0, 0, 0});
  for (std::size_t i = 0; i < n; ++i)
    c.appendPoint(origin + Eigen::Vector3d(extent * uniform01(rng), extent * uniform01(rng), height * uniform01(rng)));
  return c;
}

std::vector<std::uint32_t> bruteCylinder(const PointCloud& c, float cx, float cy, float r) {
  std::vector<std::uint32_t> out;
  const float* p = c.positions();
  for (std::size_t i = 0; i < c.size(); ++i) {
    // Same float arithmetic as the tree's L2 metric.
    const float dx = p[3 * i] - cx, dy = p[3 * i + 1] - cy;
    if (dx * dx + dy * dy <= r * r) out.push_back(std::uint32_t(i));
  }
  return out;
}
}  // namespace

TEST_CASE("cylinder extraction equals brute force in both epochs") {
  Rng rng(1);
  const Eigen::Vector3d o(634000.0, 4831000.0, 10.0);
  EpochPair pair(randomCloud(rng, 3000, o, 200, 30), randomCloud(rng, 2500, o, 200, 40));
  CylinderSampler sampler(pair);
  for (int t = 0; t < 30; ++t) {
    const float cx = float(-120 + 240 * uniform01(rng)), cy = float(-120 + 240 * uniform01(rng));
    const float r = float(5 + 40 * uniform01(rng));
    const CylinderIndices c = sampler.extract(cx, cy, r);
    CHECK(c.epoch1 == bruteCylinder(pair.epoch1(), cx, cy, r));
    CHECK(c.epoch2 == bruteCylinder(pair.epoch2(), cx, cy, r));
    CHECK_EQ(sampler.hasBothEpochs(cx, cy, r), !c.empty());
  }
}

TEST_CASE("cylinder is unbounded in z and inclusive at the radius") {
  PointCloud a, b;
  a.appendPoint({0, 0, -1000});
  a.appendPoint({3, 4, 5000});   // planar distance exactly 5
  a.appendPoint({3, 4.01, 0});   // just outside
  b.appendPoint({0, 0, 0});
  CylinderSampler sampler(a, b);
  const CylinderIndices c = sampler.extract(0, 0, 5);
  CHECK(c.epoch1 == (std::vector<std::uint32_t>{0, 1}));
  CHECK(c.epoch2 == (std::vector<std::uint32_t>{0}));
}

TEST_CASE("empty cylinders are reported and skipped") {
  PointCloud a, b;
  a.appendPoint({0, 0, 0});
  b.appendPoint({0, 0, 0});
  b.appendPoint({100, 0, 0});
  CylinderSampler sampler(a, b);
  CHECK(!sampler.extract(0, 0, 1).empty());
  const CylinderIndices far = sampler.extract(100, 0, 1);
  CHECK(far.empty());
  CHECK(far.epoch1.empty());
  CHECK_EQ(far.epoch2.size(), std::size_t(1));
  std::size_t skipped = 0;
  const auto kept = nonEmptyCentres(sampler, {{0, 0, -1}, {100, 0, -1}, {0.5f, 0, -1}}, 1, &skipped);
  CHECK_EQ(kept.size(), std::size_t(2));
  CHECK_EQ(skipped, std::size_t(1));
  CHECK_EQ(kept[1].x, 0.5f);
  CHECK_THROWS_WITH(normaliseCylinder(sampler, far), "no point in epoch 1");
  PointCloud c;
  c.setOrigin({1, 0, 0});
  c.appendPoint({0, 0, 0});
  CHECK_THROWS_WITH(CylinderSampler(a, c), "origin");
}

TEST_CASE("normalisation subtracts the per-axis minimum of the union") {
  PointCloud a, b;
  a.appendPoint({1, 5, 10});
  a.appendPoint({2, 3, 12});
  b.appendPoint({4, 4, 8});
  b.appendPoint({0.5, 6, 9});
  CylinderSampler sampler(a, b);
  const CylinderIndices c = sampler.extract(2, 4, 10);
  const NormalisedCylinder n = normaliseCylinder(sampler, c);
  CHECK_NEAR(n.shift.x(), 0.5, 1e-6);
  CHECK_NEAR(n.shift.y(), 3, 1e-6);
  CHECK_NEAR(n.shift.z(), 8, 1e-6);
  REQUIRE(n.xyz1.size() == 6 && n.xyz2.size() == 6);
  CHECK_NEAR(n.xyz1[0], 0.5, 1e-6);
  CHECK_NEAR(n.xyz1[4], 0, 1e-6);
  CHECK_NEAR(n.xyz2[2], 0, 1e-6);
  CHECK_NEAR(n.xyz2[3], 0, 1e-6);
  CHECK_NEAR(n.xyz2[5], 1, 1e-6);
}

TEST_CASE("grid centres: 3-D r/2 voxel barycentres with per-column duplicates, or one per column") {
  // Two columns: (0..1, 0..1) with points at two heights far apart (two vertical voxels at
  // r/2 = 5), and one more column at x = 20.
  PointCloud c;
  c.appendPoint({0, 0, 0});
  c.appendPoint({1, 1, 0});
  c.appendPoint({0, 1, 20});
  c.appendPoint({20, 0, 1});
  const auto voxels = gridCentres(c, 10, GridCentreMode::PerVoxel3D);
  REQUIRE(voxels.size() == 3);
  CHECK_NEAR(voxels[0].x, 0.5, 1e-6);  // ordered by key (x, y, z): the z=0 voxel first
  CHECK_NEAR(voxels[0].y, 0.5, 1e-6);
  CHECK_NEAR(voxels[1].x, 0, 1e-6);    // the z=20 voxel of the same column
  CHECK_NEAR(voxels[1].y, 1, 1e-6);
  CHECK_NEAR(voxels[2].x, 20, 1e-6);
  const auto columns = gridCentres(c, 10, GridCentreMode::PerColumn2D);
  REQUIRE(columns.size() == 2);
  CHECK_NEAR(columns[0].x, 1.0 / 3.0, 1e-6);
  CHECK_NEAR(columns[0].y, 2.0 / 3.0, 1e-6);
  CHECK_NEAR(columns[1].x, 20, 1e-6);
  CHECK_EQ(columns[0].label, -1);
}

TEST_CASE("grid centres are aligned on absolute coordinates") {
  // Keys round((origin + offset) / (r/2)): the same absolute points give the same centres
  // whatever the origin.
  Rng rng(3);
  PointCloud c = randomCloud(rng, 500, {1000.3, 2000.7, 0}, 60, 20);
  auto a = gridCentres(c, 10);
  c.rebase({1017.0, 1999.0, 3.0});
  auto b = gridCentres(c, 10);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK_NEAR(a[i].x, b[i].x + 1017.0, 1e-3);
    CHECK_NEAR(a[i].y, b[i].y + 1999.0, 1e-3);
  }
}

TEST_CASE("training candidates: r/10 voxel barycentres with the majority label, ties to smallest") {
  PointCloud c;
  c.appendPoint({0.1, 0, 0});
  c.appendPoint({0.2, 0, 0});
  c.appendPoint({0.3, 0, 0});
  c.appendPoint({0.4, 0, 0});
  c.appendPoint({10, 0, 0});
  c.appendPoint({10.2, 0, 0});
  const std::int32_t labels[] = {7, 3, 7, 3, 5, 2};
  const auto cand = trainingCandidates(c.positions(), c.size(), c.origin(), labels, 10);  // voxel 1 m
  REQUIRE(cand.size() == 2);
  CHECK_NEAR(cand[0].x, 0.25, 1e-6);
  CHECK_EQ(cand[0].label, 3);  // 2 × 3 vs 2 × 7: tie → smallest
  CHECK_NEAR(cand[1].x, 10.1, 1e-5);
  CHECK_EQ(cand[1].label, 2);
}

TEST_CASE("balanced draw: p_k ∝ sqrt(mean(m)/m_k) and the draw frequencies converge to it") {
  std::vector<CylinderCentre> cand;
  const int counts[] = {100, 25, 4, 1};  // labels 0, 5, 9, 12
  const int ids[] = {0, 5, 9, 12};
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < counts[k]; ++i) cand.push_back({float(i), float(k), ids[k]});
  std::swap(cand[3], cand[120]);  // input order must not matter
  BalancedCentreDraw draw(cand);
  REQUIRE(draw.labels() == (std::vector<std::int32_t>{0, 5, 9, 12}));
  const double mean = 130.0 / 4.0;
  double sum = 0;
  for (int k = 0; k < 4; ++k) sum += std::sqrt(mean / counts[k]);
  for (int k = 0; k < 4; ++k) CHECK_NEAR(draw.probabilities()[k], std::sqrt(mean / counts[k]) / sum, 1e-12);

  Rng rng(42);
  std::map<int, int> freq;
  std::set<float> label0Indices;
  const int draws = 200000;
  for (int t = 0; t < draws; ++t) {
    const CylinderCentre& c = draw.draw(rng);
    ++freq[c.label];
    if (c.label == 0) label0Indices.insert(c.x);
  }
  for (int k = 0; k < 4; ++k) CHECK_NEAR(double(freq[ids[k]]) / draws, draw.probabilities()[k], 0.005);
  CHECK_EQ(label0Indices.size(), std::size_t(100));  // uniform over all candidates of a label

  // Reference indexing floor(u (n_k − 1)) never draws the last candidate of a label (n_k > 1).
  BalancedCentreDraw ref(cand, true);
  Rng rng2(42);
  std::set<float> seen;
  for (int t = 0; t < 20000; ++t) {
    const CylinderCentre& c = ref.draw(rng2);
    if (c.label == 5) seen.insert(c.x);
  }
  CHECK_EQ(seen.size(), std::size_t(24));
  CHECK(!seen.count(24.0f));

  // Same seed, same sequence.
  Rng r1(7), r2(7);
  for (int t = 0; t < 100; ++t) CHECK_EQ(draw.draw(r1).x, draw.draw(r2).x);
  CHECK_THROWS_WITH(BalancedCentreDraw({}), "no candidate");
}
