// The random forest's change context (features/change_context.h): on a pair with a demolished
// and a new building, each column says what it should (epoch 1 above a demolition, below a new
// roof, the cloud-to-cloud distance, epoch 1's height, the local stability), and every column
// equals a brute-force pass over all points, chunk edges included.
#include <algorithm>
#include <cmath>
#include <limits>

#include "cloud/epoch_pair.h"
#include "common/rng.h"
#include "features/change_context.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// f0..f9 all 0 but f8 = `height` and f9 = `stability` per point.
void addFeatures(PointCloud& cloud, const std::vector<float>& height, const std::vector<float>& stability) {
  FeatureSet f;
  f.count = cloud.size();
  f.values.assign(cloud.size() * kHandCraftedFeatures, 0.0f);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    f.values[i * kHandCraftedFeatures + 8] = height[i];
    f.values[i * kHandCraftedFeatures + 9] = stability[i];
  }
  addFeatureChannels(cloud, f);
}

bool inSquare(double x, double y, double x0, double x1) { return x >= x0 && x < x1 && y >= x0 && y < x1; }

// Epoch 1: ground at z 0 on a 0.5 m grid over [0, 20)², a 10 m roof over [5, 10)². Epoch 2: the
// roof gone (ground there), a 6 m roof over [12, 16)², f9 100 west of x = 10 and 0 east of it.
EpochPair demolishedAndBuilt() {
  PointCloud e1, e2;
  std::vector<float> h1, s1, h2, s2;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = 0.25 + 0.5 * i, y = 0.25 + 0.5 * j;
      const double z1 = inSquare(x, y, 5, 10) ? 10 : 0, z2 = inSquare(x, y, 12, 16) ? 6 : 0;
      e1.appendPoint({x, y, z1}), h1.push_back(float(z1)), s1.push_back(0.0f);
      e2.appendPoint({x, y, z2}), h2.push_back(float(z2)), s2.push_back(x < 10 ? 100.0f : 0.0f);
    }
  addFeatures(e1, h1, s1);
  addFeatures(e2, h2, s2);
  return EpochPair(std::move(e1), std::move(e2));
}

// The index of the epoch-2 point at the grid node nearest (x, y).
std::size_t at(double x, double y) { return std::size_t(std::floor(x / 0.5)) * 40 + std::size_t(std::floor(y / 0.5)); }

}  // namespace

TEST_CASE("change context: epoch 1 above a demolition, below a new roof, level on unchanged ground") {
  const EpochPair pair = demolishedAndBuilt();
  const std::vector<float> c = changeContextFeatures(pair, 1.5f);
  REQUIRE(c.size() == pair.epoch2().size() * kChangeContextFeatures);
  const auto col = [&](std::size_t p, int k) { return c[p * kChangeContextFeatures + std::size_t(k)]; };

  const std::size_t demolished = at(7.5, 7.5), built = at(14.1, 14.1), ground = at(2.1, 2.1);
  CHECK_NEAR(col(demolished, 0), 10.0, 1e-4);   // epoch 1's roof 10 m above
  CHECK_NEAR(col(demolished, 1), -10.0, 1e-4);  // and nothing of epoch 1 below
  CHECK_NEAR(col(demolished, 2), 2.5, 1e-4);    // C2C: epoch 1 ground past the roof edge at x 10.25
  CHECK_NEAR(col(demolished, 3), 10.0, 1e-4);   // epoch 1 stood 10 m above its ground here
  CHECK_NEAR(col(built, 0), -6.0, 1e-4);        // epoch 1 is the ground, 6 m below the new roof
  CHECK_NEAR(col(built, 1), 6.0, 1e-4);
  CHECK_NEAR(col(built, 2), 6.0, 1e-4);
  CHECK_NEAR(col(built, 3), 0.0, 1e-4);
  for (int k = 0; k < 4; ++k) CHECK_NEAR(col(ground, k), 0.0, 1e-4);
  // A roof edge sees epoch 1's ground and the old roof in its cylinder: both above and below.
  const std::size_t edge = at(5.1, 7.6);
  CHECK_NEAR(col(edge, 0), 10.0, 1e-4);
  CHECK_NEAR(col(edge, 1), 0.0, 1e-4);
  // Local stability: the mean over the ball, 100 well west of x = 10, 0 well east, between on it.
  CHECK_NEAR(col(at(3.1, 3.1), 4), 100.0, 1e-3);
  CHECK_NEAR(col(at(17.1, 3.1), 4), 0.0, 1e-3);
  CHECK(col(at(10.1, 3.1), 4) > 10.0f);
  CHECK(col(at(10.1, 3.1), 4) < 90.0f);
}

TEST_CASE("change context: every column equals a brute-force pass over both epochs") {
  PointCloud e1, e2;
  Rng rng(11);
  std::vector<float> h1, s1, h2, s2;
  for (int i = 0; i < 6000; ++i) {
    e1.appendPoint({30 * uniform01(rng), 30 * uniform01(rng), 5 * uniform01(rng)});
    h1.push_back(float(10 * uniform01(rng))), s1.push_back(0.0f);
  }
  for (int i = 0; i < 9000; ++i) {  // wider than epoch 1: points without epoch 1 in their cylinder
    e2.appendPoint({-3 + 36 * uniform01(rng), -3 + 36 * uniform01(rng), 5 * uniform01(rng)});
    h2.push_back(0.0f), s2.push_back(float(100 * uniform01(rng)));
  }
  addFeatures(e1, h1, s1);
  addFeatures(e2, h2, s2);
  const EpochPair pair(std::move(e1), std::move(e2));
  const float radius = 0.8f;
  const std::vector<float> c = changeContextFeatures(pair, radius);
  const PointCloud &a = pair.epoch1(), &b = pair.epoch2();
  const float *pa = a.positions(), *pb = b.positions();
  const std::vector<float> fa = featuresFromChannels(a).values, fb = featuresFromChannels(b).values;
  int empty = 0;
  // Points of the first chunk, on the edge of the second (8192) and the last.
  for (std::size_t p : {std::size_t(0), std::size_t(5), std::size_t(8191), std::size_t(8192), std::size_t(8999)}) {
    const float *q = pb + 3 * p;
    float top = -std::numeric_limits<float>::infinity(), bottom = std::numeric_limits<float>::infinity();
    float best3 = std::numeric_limits<float>::infinity(), best2 = best3;
    std::size_t inColumn = 0, nearest2 = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const float dx = pa[3 * i] - q[0], dy = pa[3 * i + 1] - q[1], dz = pa[3 * i + 2] - q[2];
      const float d2 = dx * dx + dy * dy;
      if (d2 <= radius * radius) ++inColumn, top = std::max(top, pa[3 * i + 2]), bottom = std::min(bottom, pa[3 * i + 2]);
      best3 = std::min(best3, d2 + dz * dz);
      if (d2 < best2) best2 = d2, nearest2 = i;
    }
    REQUIRE(inColumn < 64);  // the 64-nearest cap does not bite here
    empty += inColumn == 0;
    double stability = 0;
    std::size_t inBall = 0;
    for (std::size_t i = 0; i < b.size(); ++i) {
      const float dx = pb[3 * i] - q[0], dy = pb[3 * i + 1] - q[1], dz = pb[3 * i + 2] - q[2];
      if (dx * dx + dy * dy + dz * dz <= radius * radius)
        stability += fb[i * kHandCraftedFeatures + 9], ++inBall;
    }
    const float* row = c.data() + p * kChangeContextFeatures;
    CHECK_NEAR(row[0], inColumn ? top - q[2] : 0.0f, 1e-4);
    CHECK_NEAR(row[1], inColumn ? q[2] - bottom : 0.0f, 1e-4);
    CHECK_NEAR(row[2], std::sqrt(best3), 1e-4);
    CHECK_NEAR(row[3], fa[nearest2 * kHandCraftedFeatures + 8], 1e-5);
    CHECK_NEAR(row[4], stability / double(inBall), 1e-3);
  }
  CHECK(empty < 5);  // most of these have epoch 1 around
}

TEST_CASE("change context: every row is the trees' own queries to the bit, ties and empty cylinders included") {
  // Coordinates on a 0.25 m lattice with several points per (x, y): planar ties everywhere, so
  // the nearest planar point must be the one of smallest index, as knnByIndex's. Epoch 2 reaches
  // 3 m past epoch 1, where the cylinder is empty and the nearest 3-D point lies outside it.
  PointCloud e1, e2;
  Rng rng(23);
  std::vector<float> h1, s1, h2, s2;
  const auto lattice = [&](double lo, double span) { return lo + 0.25 * std::floor(span / 0.25 * uniform01(rng)); };
  for (int i = 0; i < 12000; ++i) {
    e1.appendPoint({lattice(0, 20), lattice(0, 20), lattice(0, 4)});
    h1.push_back(float(10 * uniform01(rng))), s1.push_back(float(100 * uniform01(rng)));
  }
  for (int i = 0; i < 10000; ++i) {
    e2.appendPoint({lattice(-3, 26), lattice(-3, 26), lattice(0, 4)});
    h2.push_back(float(10 * uniform01(rng))), s2.push_back(float(100 * uniform01(rng)));
  }
  addFeatures(e1, h1, s1);
  addFeatures(e2, h2, s2);
  EpochPair pair(std::move(e1), std::move(e2));
  const float radius = 1.0f;
  // The reference: one query of the trees per column, as the context was first computed.
  struct Trees {
    KdTree planar, spatial, own;
    std::vector<float> fo, fs;
  };
  const auto reference = [&](const PointCloud& self, const PointCloud& other, const Trees& t, std::size_t p) {
    const KdTree &planar = t.planar, &spatial = t.spatial, &own = t.own;
    const std::vector<float> &fo = t.fo, &fs = t.fs;
    const float* q = self.positions() + 3 * p;
    std::vector<float> row(kChangeContextFeatures, 0.0f);
    std::vector<std::uint32_t> near;
    planar.radius(q, radius, near);
    if (!near.empty()) {
      float top = -std::numeric_limits<float>::infinity(), bottom = std::numeric_limits<float>::infinity();
      for (std::uint32_t k : near) top = std::max(top, other.positions()[3 * k + 2]), bottom = std::min(bottom, other.positions()[3 * k + 2]);
      row[0] = top - q[2], row[1] = q[2] - bottom;
    }
    float d2 = 0;
    spatial.nearest(q, &d2);
    row[2] = std::sqrt(d2);
    std::uint32_t nearest = 0;
    planar.knnByIndex(q, 1, &nearest, &d2);
    row[3] = fo[nearest * kHandCraftedFeatures + 8];
    own.radius(q, radius, near);
    std::sort(near.begin(), near.end());
    double sum = 0;
    for (std::uint32_t k : near) sum += fs[k * kHandCraftedFeatures + 9];
    row[4] = float(sum / double(near.size()));
    return row;
  };
  const std::vector<float> c2 = changeContextFeatures(pair, radius);
  REQUIRE(ensureChangeContextChannels(pair, radius));  // both epochs, the trees built once
  int emptyCylinders = 0, outsideNearest = 0;
  for (int e = 0; e < 2; ++e) {
    const PointCloud &self = e ? pair.epoch2() : pair.epoch1(), &other = e ? pair.epoch1() : pair.epoch2();
    const Trees trees{KdTree(other, 2), KdTree(other, 3), KdTree(self, 3), featuresFromChannels(other).values,
                      featuresFromChannels(self).values};
    for (std::size_t p = 0; p < self.size(); p += 7) {
      const std::vector<float> want = reference(self, other, trees, p);
      for (int c = 0; c < kChangeContextFeatures; ++c) {
        const float got = float(self.find(changeContextName(c))->value(p));
        CHECK_EQ(got, want[std::size_t(c)]);
        if (e == 1) CHECK_EQ(c2[p * kChangeContextFeatures + std::size_t(c)], want[std::size_t(c)]);
      }
      emptyCylinders += want[0] == 0.0f && want[1] == 0.0f;
      outsideNearest += want[2] > radius;
    }
  }
  CHECK(emptyCylinders > 10);  // the fallbacks ran
  CHECK(outsideNearest > 10);
}

TEST_CASE("change context channels (the network's): each epoch against the other, computed once") {
  EpochPair pair = demolishedAndBuilt();
  CHECK(ensureChangeContextChannels(pair, 1.5f));
  CHECK(hasChangeContextChannels(pair.epoch1()));
  CHECK(hasChangeContextChannels(pair.epoch2()));
  // Epoch 2's channels are the forest's columns.
  const std::vector<float> c2 = changeContextFeatures(pair, 1.5f);
  for (int c = 0; c < kChangeContextFeatures; ++c) {
    const AttributeChannel* ch = pair.epoch2().find(changeContextName(c));
    REQUIRE(ch != nullptr);
    for (std::size_t i = 0; i < pair.epoch2().size(); i += 97)
      CHECK_EQ(float(ch->value(i)), c2[i * kChangeContextFeatures + std::size_t(c)]);
  }
  // Epoch 1 against epoch 2: the old roof has epoch 2's ground 10 m below it, and epoch 2's own
  // height there (f8 0) where it stood 10 m high.
  const std::size_t roof = at(7.5, 7.5), ground = at(14.1, 14.1);
  const auto value = [&](const char* name, std::size_t i) { return pair.epoch1().find(name)->value(i); };
  CHECK_NEAR(value("ctx_above", roof), -10.0, 1e-4);
  CHECK_NEAR(value("ctx_below", roof), 10.0, 1e-4);
  CHECK_NEAR(value("ctx_height", roof), 0.0, 1e-4);
  CHECK_NEAR(value("ctx_above", ground), 6.0, 1e-4);  // the new roof above epoch 1's ground
  CHECK_NEAR(value("ctx_stability", roof), 0.0, 1e-4);  // epoch 1's own f9, all 0
  // Present: nothing recomputed.
  CHECK(!ensureChangeContextChannels(pair, 1.5f));
}

TEST_CASE("change context options: a narrower cylinder, and the own epoch's top above in place of the stability") {
  EpochPair pair = demolishedAndBuilt();
  const ChangeContextOptions narrow(0.4f, 3.0f);
  const std::vector<float> wide = changeContextFeatures(pair, 1.5f), c = changeContextFeatures(pair, narrow);
  const auto col = [&](const std::vector<float>& v, std::size_t p, int k) { return v[p * kChangeContextFeatures + std::size_t(k)]; };
  // Ground 1 m east of the old roof's edge: epoch 1's roof is in the 1.5 m cylinder, not in 0.4 m.
  const std::size_t besideOldRoof = at(10.6, 7.6);
  CHECK_NEAR(col(wide, besideOldRoof, 0), 10.0, 1e-4);
  CHECK_NEAR(col(c, besideOldRoof, 0), 0.0, 1e-4);
  // c4': epoch 2's new roof (6 m) within 3 m of ground 1.15 m from it, not of ground 4.15 m away;
  // nothing above the flat roof itself.
  CHECK_NEAR(col(c, at(11.1, 14.1), 4), 6.0, 1e-4);
  CHECK_NEAR(col(c, at(8.1, 14.1), 4), 0.0, 1e-4);
  CHECK_NEAR(col(c, at(14.1, 14.1), 4), 0.0, 1e-4);
  // Against a brute-force pass over epoch 2 itself, every 37th point.
  const float* p2 = pair.epoch2().positions();
  for (std::size_t p = 0; p < pair.epoch2().size(); p += 37) {
    float top = p2[3 * p + 2];
    for (std::size_t i = 0; i < pair.epoch2().size(); ++i) {
      const float dx = p2[3 * i] - p2[3 * p], dy = p2[3 * i + 1] - p2[3 * p + 1];
      if (dx * dx + dy * dy <= 9.0f) top = std::max(top, p2[3 * i + 2]);
    }
    CHECK_NEAR(col(c, p, 4), top - p2[3 * p + 2], 1e-4);
  }
  // As channels: ctx_own_top instead of ctx_stability, the radii in their descriptions; other
  // options are another context, computed afresh in place of the old one.
  CHECK(ensureChangeContextChannels(pair, narrow));
  CHECK(hasChangeContextChannels(pair.epoch2(), narrow));
  CHECK(!hasChangeContextChannels(pair.epoch2()));
  CHECK(pair.epoch2().find("ctx_stability") == nullptr);
  REQUIRE(pair.epoch2().find("ctx_own_top") != nullptr);
  CHECK_EQ(float(pair.epoch2().find("ctx_own_top")->value(at(11.1, 14.1))), col(c, at(11.1, 14.1), 4));
  CHECK(!ensureChangeContextChannels(pair, narrow));
  CHECK(ensureChangeContextChannels(pair, 1.5f));
  CHECK(pair.epoch2().find("ctx_own_top") == nullptr);
  CHECK_NEAR(pair.epoch2().find("ctx_above")->value(besideOldRoof), 10.0, 1e-4);
  removeChangeContextChannels(pair.epoch2());
  for (int k = 0; k < kChangeContextFeatures; ++k) CHECK(pair.epoch2().find(changeContextName(k, narrow)) == nullptr);
}

TEST_CASE("change context: an epoch without f0..f9 is one clear error naming it") {
  PointCloud e1, e2;
  e1.appendPoint({0, 0, 0}), e2.appendPoint({0, 0, 1});
  addFeatures(e2, {0.0f}, {0.0f});
  const EpochPair bare(e1, e2, "old.las", "new.las");
  CHECK_THROWS_WITH(changeContextFeatures(bare, 1.0f), "old.las");
}
