// The cylinder dataset: joint-minimum normalisation, augmentation (rigid rotation of both epochs
// together, clipped jitter), input features and labels, the label-balanced draw over several
// tiles, grid cylinders (skipped when one epoch is empty) and cover counts, determinism.
#include <algorithm>
#include <cmath>
#include <map>

#include "data/cylinder_dataset.h"
#include "synthetic_scene.h"
#include "testing.h"

using namespace dc3dcd;
using dc3dcd::test::SceneOptions;

namespace {

PyramidSpec cheapSpec() {
  PyramidSpec spec;
  spec.firstGridSize = 1.0f;
  spec.levels = 3;
  spec.maxNeighbours = {25, 30, 38};
  return spec;
}

DatasetOptions options(float radius, bool features = false) {
  DatasetOptions o;
  o.firstGridSize = 1.0f;
  o.cylinderRadius = radius;
  o.handCraftedFeatures = features;
  return o;
}

SceneOptions scene(double size, std::uint64_t seed, bool features = false) {
  SceneOptions s;
  s.size = size;
  s.density = 4;
  s.buildings = int(size * size / 800) + 1;
  s.seed = seed;
  s.handCrafted = features;
  return s;
}

float minimumOf(const std::vector<float>& a, const std::vector<float>& b, int axis) {
  float m = INFINITY;
  for (const auto* v : {&a, &b})
    for (std::size_t i = std::size_t(axis); i < v->size(); i += 3) m = std::min(m, (*v)[i]);
  return m;
}

float dist(const std::vector<float>& a, std::size_t i, const std::vector<float>& b, std::size_t j) {
  const float dx = a[3 * i] - b[3 * j], dy = a[3 * i + 1] - b[3 * j + 1], dz = a[3 * i + 2] - b[3 * j + 2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace

TEST_CASE("cylinder pairs are translated by their joint minimum") {
  CylinderDataset data(options(12), cheapSpec());
  data.addTile(test::syntheticCity(scene(60, 1)), "tile");
  const DatasetTile& tile = data.tile(0);
  REQUIRE(!data.gridCylinders().empty());
  for (std::size_t g = 0; g < data.gridCylinders().size(); g += 7) {
    const CylinderPair pair = data.cylinderPair(data.gridCylinders()[g], nullptr);
    REQUIRE(!pair.xyz1.empty());
    REQUIRE(!pair.xyz2.empty());
    for (int axis = 0; axis < 3; ++axis) CHECK_EQ(minimumOf(pair.xyz1, pair.xyz2, axis), 0.0f);
    // One shared shift: point k of epoch 2 = its dl0 point minus the same vector as epoch 1.
    const CylinderIndices cyl = tile.sampler->extract(pair.centre, 12);
    CHECK(cyl.epoch2 == pair.sourceIndex2);
    const float* p1 = tile.dl0First.positions() + 3 * std::size_t(cyl.epoch1[0]);
    const float* p2 = tile.dl0Second.positions() + 3 * std::size_t(cyl.epoch2[0]);
    for (int d = 0; d < 3; ++d) CHECK_NEAR(p1[d] - pair.xyz1[std::size_t(d)], p2[d] - pair.xyz2[std::size_t(d)], 1e-4);
  }
}

TEST_CASE("rotation is rigid, shared by both epochs, and varies") {
  DatasetOptions o = options(12);
  o.augmentation.jitterSigma = 0;  // rotation alone
  CylinderDataset data(o, cheapSpec());
  data.addTile(test::syntheticCity(scene(60, 2)), "tile");
  const CylinderRef ref = data.gridCylinders()[data.gridCylinders().size() / 2];
  const CylinderPair plain = data.cylinderPair(ref, nullptr);
  double maxTurn = 0;
  for (std::uint64_t s = 0; s < 8; ++s) {
    Rng rng(s);
    const CylinderPair turned = data.cylinderPair(ref, &rng);
    REQUIRE(turned.xyz1.size() == plain.xyz1.size());
    REQUIRE(turned.xyz2.size() == plain.xyz2.size());
    for (int axis = 0; axis < 3; ++axis) CHECK_EQ(minimumOf(turned.xyz1, turned.xyz2, axis), 0.0f);
    const std::size_t n1 = plain.xyz1.size() / 3, n2 = plain.xyz2.size() / 3;
    for (std::size_t k = 0; k < 200; ++k) {
      const std::size_t i = (k * 7919) % n1, j = (k * 104729) % n2, i2 = (k * 31) % n1;
      CHECK_NEAR(dist(turned.xyz1, i, turned.xyz2, j), dist(plain.xyz1, i, plain.xyz2, j), 2e-3);  // across epochs
      CHECK_NEAR(dist(turned.xyz1, i, turned.xyz1, i2), dist(plain.xyz1, i, plain.xyz1, i2), 2e-3);
      CHECK_NEAR(turned.xyz2[3 * j + 2] - turned.xyz1[3 * i + 2], plain.xyz2[3 * j + 2] - plain.xyz1[3 * i + 2], 1e-3);
    }
    // Direction of one long planar segment before and after: the rotation angle.
    const std::size_t a = 0, b = n2 - 1;
    const double before = std::atan2(plain.xyz2[3 * b + 1] - plain.xyz2[3 * a + 1], plain.xyz2[3 * b] - plain.xyz2[3 * a]);
    const double after = std::atan2(turned.xyz2[3 * b + 1] - turned.xyz2[3 * a + 1], turned.xyz2[3 * b] - turned.xyz2[3 * a]);
    maxTurn = std::max(maxTurn, std::fabs(std::remainder(after - before, 2 * M_PI)));
    CHECK(turned.features1 == plain.features1);  // features are not rotated
  }
  CHECK(maxTurn > 1.0);  // 8 draws uniform in [−π, π): some turn by more than a radian
}

TEST_CASE("rotation angles are uniform in [-pi, pi)") {
  // The rotation about the centre maps (cx + 1, cy) to (cx + cos θ, cy + sin θ).
  Rng rng(11);
  std::vector<int> bins(8, 0);
  for (int i = 0; i < 4000; ++i) {
    std::vector<float> p = {11.0f, 5.0f, 0.0f};
    rotateAboutVertical(p, 10.0f, 5.0f, (uniform01(rng) - 0.5) * 2.0 * M_PI);
    CHECK_NEAR(std::hypot(p[0] - 10.0f, p[1] - 5.0f), 1.0, 1e-5);
    const double theta = std::atan2(p[1] - 5.0, p[0] - 10.0);
    ++bins[std::min(7, int((theta + M_PI) / (2 * M_PI) * 8))];
  }
  for (const int b : bins) CHECK(b > 400 && b < 600);
}

TEST_CASE("jitter is clipped and has the configured sigma") {
  Rng rng(12);
  std::vector<float> zeros(30000, 0.0f);
  std::vector<float> wide = zeros;
  jitter(wide, 1.0f, 0.05f, rng);  // σ ≫ clip: nearly every draw clipped
  std::size_t atClip = 0;
  for (const float v : wide) {
    CHECK(std::fabs(v) <= 0.05f);
    atClip += std::fabs(v) == 0.05f;
  }
  CHECK(atClip > wide.size() * 9 / 10);
  std::vector<float> narrow = zeros;
  jitter(narrow, 0.01f, 0.05f, rng);
  double s2 = 0;
  for (const float v : narrow) {
    CHECK(std::fabs(v) <= 0.05f);
    s2 += double(v) * v;
  }
  CHECK_NEAR(std::sqrt(s2 / narrow.size()), 0.01, 0.0005);
}

TEST_CASE("input features are [1, f0..f9] averaged in the dl0 voxels, labels follow the points") {
  CylinderDataset data(options(10, true), cheapSpec());
  const EpochPair pair = test::syntheticCity(scene(50, 3, true));
  data.addTile(pair, "tile");
  CHECK_EQ(data.featureChannels(), 11);
  const DatasetTile& tile = data.tile(0);
  // f_c = (x − corner) + c per raw point: the voxel mean is the dl0 x offset + a constant.
  const double shift = SceneOptions{}.origin.x() - pair.origin().x();
  const CylinderPair cp = data.cylinderPair(data.gridCylinders()[3], nullptr);
  REQUIRE(cp.featureChannels == 11);
  for (std::size_t k = 0; k < cp.sourceIndex2.size(); ++k) {
    const float* f = &cp.features2[11 * k];
    CHECK_EQ(f[0], 1.0f);
    const double x = tile.dl0Second.positions()[3 * std::size_t(cp.sourceIndex2[k])];
    for (int c = 0; c < 10; ++c) CHECK_NEAR(f[1 + c], x - shift + c, 2e-3);
    CHECK_EQ(cp.labels2[k], data.labels2(0)[cp.sourceIndex2[k]]);
  }
  // The batch carries the same.
  const NetworkBatch batch = data.gridBatch({3}, 0, 1);
  CHECK(batch.epoch2.features == cp.features2);
  CHECK(batch.sourceIndex2 == cp.sourceIndex2);
  CHECK(batch.labels2 == cp.labels2);
  CHECK_EQ(batch.epoch1.featureChannels, 11);
  // Without f0..f9 in the clouds, asking for features names the missing channel.
  CylinderDataset needsFeatures(options(10, true), cheapSpec());
  CHECK_THROWS_WITH(needsFeatures.addTile(test::syntheticCity(scene(30, 4)), "bare"), "'f0'");
  // Feature-less: a single constant channel.
  CylinderDataset plain(options(10), cheapSpec());
  plain.addTile(pair, "tile");
  const CylinderPair p0 = plain.cylinderPair(plain.gridCylinders()[3], nullptr);
  CHECK_EQ(p0.featureChannels, 1);
  CHECK(std::all_of(p0.features1.begin(), p0.features1.end(), [](float v) { return v == 1.0f; }));
  CHECK_EQ(p0.features1.size(), p0.xyz1.size() / 3);
}

TEST_CASE("dl0 labels are the voxel majority of the raw labels") {
  CylinderDataset data(options(10), cheapSpec());
  const EpochPair pair = test::syntheticCity(scene(50, 5));
  data.addTile(pair, "tile");
  const DatasetTile& tile = data.tile(0);
  REQUIRE(data.labels2(0).size() == tile.dl0Second.size());
  std::vector<std::map<std::int32_t, int>> votes(tile.dl0Second.size());
  const std::int32_t* raw = pair.epoch2().attribute("label_ch").data<std::int32_t>();
  for (std::size_t i = 0; i < pair.epoch2().size(); ++i) ++votes[tile.voxelOfRaw2[i]][raw[i]];
  std::size_t changed = 0;
  for (std::size_t v = 0; v < votes.size(); ++v) {
    int best = -1;
    std::int32_t label = 0;
    for (const auto& [l, n] : votes[v])
      if (n > best) best = n, label = l;
    CHECK_EQ(data.labels2(0)[v], label);
    changed += label != 0;
  }
  CHECK(changed > 0);
}

TEST_CASE("training draws are label-balanced across tiles") {
  // Tile 0 (big) all label 0, tile 1 (small) all label 1: the draw picks the tile with
  // p_k ∝ sqrt(mean(m) / m_k) from the r/10 candidate counts, so the small tile is favoured.
  DatasetOptions o = options(4);
  CylinderDataset data(o, cheapSpec());
  data.addTile(test::syntheticCity(scene(60, 6)), "big");
  data.addTile(test::syntheticCity(scene(20, 7)), "small");
  std::vector<std::vector<std::int32_t>> labels(2);
  labels[0].assign(data.tile(0).dl0Second.size(), 0);
  labels[1].assign(data.tile(1).dl0Second.size(), 1);
  data.setPseudoLabels(labels);
  const BalancedCentreDraw& draw = data.trainingDraw();
  REQUIRE(draw.labels() == (std::vector<std::int32_t>{0, 1}));
  const double m0 = double(draw.candidatesOf(0)), m1 = double(draw.candidatesOf(1));
  const double w0 = std::sqrt((m0 + m1) / 2 / m0), w1 = std::sqrt((m0 + m1) / 2 / m1);
  CHECK_NEAR(draw.probabilities()[1], w1 / (w0 + w1), 1e-9);
  std::size_t small = 0, total = 0;
  for (std::uint64_t b = 0; b < 40; ++b) {
    const NetworkBatch batch = data.trainingBatch(99, b, 40);
    REQUIRE(batch.cylinders == 40);
    for (int c = 0; c < batch.cylinders; ++c) {
      const std::uint32_t t = batch.tileOfCylinder[std::size_t(c)];
      const float half = t == 0 ? 30.5f : 10.5f;  // centres lie on their own tile
      CHECK(std::fabs(batch.centres[2 * std::size_t(c)]) <= half && std::fabs(batch.centres[2 * std::size_t(c) + 1]) <= half);
      small += t == 1;
      ++total;
    }
    for (std::size_t k = 0, start = 0; k < std::size_t(batch.cylinders); ++k) {  // labels = tile's label
      const std::size_t end = std::size_t(batch.epoch2.levels[0].batchOffsets[k + 1]);
      for (std::size_t i = start; i < end; ++i) CHECK_EQ(batch.labels2[i], std::int32_t(batch.tileOfCylinder[k]));
      start = end;
    }
  }
  const double p1 = w1 / (w0 + w1), sd = std::sqrt(p1 * (1 - p1) / double(total));
  CHECK_NEAR(double(small) / double(total), p1, 4 * sd);
  CHECK(p1 > 0.5);
}

TEST_CASE("training batches are a function of (seed, index)") {
  CylinderDataset data(options(8), cheapSpec());
  data.addTile(test::syntheticCity(scene(50, 8)), "tile");
  const NetworkBatch a = data.trainingBatch(5, 3, 4), b = data.trainingBatch(5, 3, 4), c = data.trainingBatch(5, 4, 4);
  CHECK(a.epoch2.levels[0].points == b.epoch2.levels[0].points);
  CHECK(a.epoch1.levels[2].neighbours.index == b.epoch1.levels[2].neighbours.index);
  CHECK(a.centres == b.centres);
  CHECK(a.epoch2.levels[0].points != c.epoch2.levels[0].points);
}

TEST_CASE("grid cylinders skip pairs with an empty epoch; cover counts equal brute force") {
  SceneOptions s = scene(80, 9);
  s.holeMin = 20;  // epoch 1 has no point in [20, 60)²: the centres there lack epoch 1
  s.holeMax = 60;
  const float r = 6;
  CylinderDataset data(options(r), cheapSpec());
  const EpochPair pair = test::syntheticCity(s);
  data.addTile(pair, "holed");
  const DatasetTile& tile = data.tile(0);
  const std::vector<CylinderCentre> all = gridCentres(tile.dl0Second, r);
  CHECK(data.skippedGridCylinders() > 0);
  CHECK_EQ(data.gridCylinders().size() + data.skippedGridCylinders(), all.size());
  for (const CylinderRef& ref : data.gridCylinders()) CHECK(!tile.sampler->extract(ref.centre, r).empty());
  // Cover counts: how many kept grid cylinders contain each epoch-2 dl0 point (planar ≤ r).
  const std::vector<std::uint16_t> cover = data.gridCoverCounts(0);
  const float* p = tile.dl0Second.positions();
  std::size_t zero = 0;
  for (std::size_t i = 0; i < tile.dl0Second.size(); i += 5) {
    std::uint16_t n = 0;
    for (const CylinderRef& ref : data.gridCylinders()) {
      const float dx = p[3 * i] - ref.centre.x, dy = p[3 * i + 1] - ref.centre.y;
      n += dx * dx + dy * dy <= r * r;
    }
    CHECK_EQ(cover[i], n);
    zero += n == 0;
  }
  CHECK(zero > 0);  // the middle of the hole is covered by no kept cylinder
  // Batches over a permutation: the last one is shorter.
  std::vector<std::size_t> order(data.gridCylinders().size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = order.size() - 1 - i;
  const std::size_t batches = CylinderDataset::batchCount(order.size(), 4);
  const NetworkBatch last = data.gridBatch(order, batches - 1, 4);
  CHECK_EQ(std::size_t(last.cylinders), order.size() - 4 * (batches - 1));
  CHECK_THROWS_WITH(data.gridBatch(order, batches, 4), "out of range");
}

TEST_CASE("bad labels and options are errors") {
  CylinderDataset data(options(8), cheapSpec());
  data.addTile(test::syntheticCity(scene(30, 10)), "tile");
  CHECK_THROWS_WITH(data.setPseudoLabels({{1, 2, 3}}), "3 labels for");
  CHECK_THROWS_WITH(data.setPseudoLabels({}), "0 label sets for 1 tiles");
  DatasetOptions o = options(8);
  o.firstGridSize = 0.5f;
  CHECK_THROWS_WITH(CylinderDataset(o, cheapSpec()), "differs from dl0");
}

TEST_CASE("density augmentation thins each epoch of a training cylinder on its own, deterministically") {
  // minKeep 0.3: each epoch keeps a share drawn in [0.3, 1] of its points, a subset of the cut in
  // its order; the two epochs are thinned by different ratios; the same stream gives the same
  // subset; minKeep 1 draws nothing (the stream after it is untouched).
  CylinderDataset plain(options(12), cheapSpec());
  DatasetOptions o = options(12);
  o.augmentation.minKeep = 0.3f;
  CylinderDataset thinned(o, cheapSpec());
  const EpochPair city = test::syntheticCity(scene(60, 2));
  plain.addTile(city, "tile");
  thinned.addTile(city, "tile");
  const DatasetTile& tile = thinned.tile(0);
  double share1 = 0, share2 = 0, ratioGap = 0;
  const std::size_t n = std::min<std::size_t>(thinned.gridCylinders().size(), 20);
  REQUIRE(n > 5);
  for (std::size_t g = 0; g < n; ++g) {
    const CylinderRef& ref = thinned.gridCylinders()[g];
    const CylinderIndices all = tile.sampler->extract(ref.centre, 12);
    Rng a(g), b(g), c(g);
    const CylinderPair one = thinned.cylinderPair(ref, &a), again = thinned.cylinderPair(ref, &b);
    CHECK(one.sourceIndex2 == again.sourceIndex2);
    CHECK(one.xyz1 == again.xyz1);
    REQUIRE(!one.sourceIndex2.empty());
    // A subsequence of the cut: every kept point found, in the cut's order.
    std::size_t at = 0, found = 0;
    for (std::uint32_t i : one.sourceIndex2) {
      while (at < all.epoch2.size() && all.epoch2[at] != i) ++at;
      found += at < all.epoch2.size();
      ++at;
    }
    CHECK_EQ(found, one.sourceIndex2.size());
    const double s1 = double(one.xyz1.size() / 3) / double(all.epoch1.size());
    const double s2 = double(one.sourceIndex2.size()) / double(all.epoch2.size());
    CHECK(s1 <= 1.0);
    CHECK(s2 <= 1.0);
    share1 += s1 / double(n);
    share2 += s2 / double(n);
    ratioGap += std::fabs(s1 - s2) / double(n);
    // No thinning: every point of the cut is there.
    const CylinderPair full = plain.cylinderPair(ref, &c);
    CHECK(full.sourceIndex2 == all.epoch2);
  }
  // Expected keep share 0.65 per epoch; the epochs drawn apart (|s1 - s2| ~ 0.23 on average).
  CHECK(share1 > 0.5);
  CHECK(share1 < 0.8);
  CHECK(share2 > 0.5);
  CHECK(share2 < 0.8);
  CHECK(ratioGap > 0.08);
}

TEST_CASE("streamed tiles: loaded on demand, at most the capacity resident, the grid and batches of tiles added whole") {
  const std::vector<EpochPair> pairs = {test::syntheticCity(scene(40, 21)), test::syntheticCity(scene(40, 22)),
                                        test::syntheticCity(scene(40, 23))};
  CylinderDataset whole(options(8), cheapSpec()), streamed(options(8), cheapSpec()), roomy(options(8), cheapSpec());
  streamed.setResidencyLimits({1, 0});
  roomy.setResidencyLimits({3, 0});
  int reads = 0;
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const std::string name = "t" + std::to_string(t);
    whole.addTile(pairs[t], name);
    streamed.addStreamedTile(name, [&, t](Progress&) { ++reads; return pairs[t]; });
    roomy.addStreamedTile(name, [&, t](Progress&) { ++reads; return pairs[t]; });
  }
  CHECK_EQ(reads, 6);  // each read once to be indexed
  CHECK(streamed.streamed());
  CHECK_EQ(streamed.residentCapacity(), std::size_t(1));
  CHECK(!roomy.streamed());
  CHECK_THROWS_WITH(streamed.tile(0), "not resident");  // released when t1 came
  CHECK_EQ(streamed.tile(2).dl0Second.size(), whole.tile(2).dl0Second.size());
  REQUIRE(streamed.gridCylinders().size() == whole.gridCylinders().size());
  for (std::size_t i = 0; i < whole.gridCylinders().size(); ++i) {
    CHECK_EQ(streamed.gridCylinders()[i].tile, whole.gridCylinders()[i].tile);
    CHECK_EQ(streamed.gridCylinders()[i].centre.x, whole.gridCylinders()[i].centre.x);
  }
  // Grid batches in tile order: t0 and t1 read again (t2 was resident), the same points.
  std::vector<std::size_t> order(whole.gridCylinders().size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  for (std::uint64_t b = 0; b < CylinderDataset::batchCount(order.size(), 3); ++b)
    CHECK(streamed.gridBatch(order, b, 3).epoch2.levels[0].points == whole.gridBatch(order, b, 3).epoch2.levels[0].points);
  CHECK_EQ(streamed.tileLoads(), std::size_t(3));  // t0, t1, t2 again: one resident at a time
  CHECK_EQ(reads, 9);

  // The same labels: every tile held, the draw and batches of the dataset added whole; the
  // draw tiles of a streamed one limit its draw to them.
  std::vector<std::vector<std::int32_t>> labels;
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    labels.emplace_back(whole.dl0Points2(t));
    for (std::size_t i = 0; i < labels.back().size(); ++i) labels.back()[i] = std::int32_t((i / 50 + t) % 4);
  }
  whole.setPseudoLabels(labels);
  roomy.setPseudoLabels(labels);
  streamed.setPseudoLabels(labels, {1});
  for (std::uint64_t b = 0; b < 3; ++b) {
    const NetworkBatch a = whole.trainingBatch(7, b, 4), r = roomy.trainingBatch(7, b, 4);
    CHECK(a.centres == r.centres);
    CHECK(a.labels2 == r.labels2);
    const NetworkBatch s = streamed.trainingBatch(7, b, 4);
    for (std::uint32_t t : s.tileOfCylinder) CHECK_EQ(t, 1u);
  }
  CHECK_EQ(roomy.tileLoads(), std::size_t(0));

  // A byte budget: as many tiles as fit, then that count for good.
  CylinderDataset budget(options(8), cheapSpec());
  budget.setResidencyLimits({0, whole.tile(0).residentBytes() * 3 / 2});
  for (std::size_t t = 0; t < pairs.size(); ++t)
    budget.addStreamedTile("t" + std::to_string(t), [&, t](Progress&) { return pairs[t]; });
  CHECK_EQ(budget.residentCapacity(), std::size_t(1));
}
