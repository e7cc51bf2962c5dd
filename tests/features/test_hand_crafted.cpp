// The 10 hand-crafted features against brute force, analytic shapes and hand-made
// neighbourhoods.
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "common/rng.h"
#include "features/hand_crafted.h"
#include "geometry/column_counter.h"
#include "geometry/kd_tree.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
std::vector<float> randomCloud(Rng& rng, std::size_t n, float extent, float height) {
  std::vector<float> p;
  for (std::size_t i = 0; i < n; ++i)
    p.insert(p.end(), {float(extent * uniform01(rng)), float(extent * uniform01(rng)), float(height * uniform01(rng))});
  return p;
}

// Brute-force kNN: indices sorted by (float) squared distance.
std::vector<std::uint32_t> bruteKnn(const std::vector<float>& p, std::size_t i, std::size_t k) {
  std::vector<std::pair<float, std::uint32_t>> d;
  for (std::size_t j = 0; j < p.size() / 3; ++j) {
    float s = 0;
    for (int a = 0; a < 3; ++a) s += (p[3 * j + a] - p[3 * i + a]) * (p[3 * j + a] - p[3 * i + a]);
    d.push_back({s, std::uint32_t(j)});
  }
  std::sort(d.begin(), d.end());
  std::vector<std::uint32_t> out;
  for (std::size_t j = 0; j < std::min(k, d.size()); ++j) out.push_back(d[j].second);
  return out;
}

// Sample-covariance eigenvalues (descending) and smallest-variance direction from an SVD of
// the centred points: independent of the implementation's eigen solver.
void pca(const std::vector<float>& p, const std::vector<std::uint32_t>& idx, Eigen::Vector3d& lambda, Eigen::Vector3d& normal) {
  Eigen::MatrixXd m(idx.size(), 3);
  for (std::size_t r = 0; r < idx.size(); ++r)
    for (int a = 0; a < 3; ++a) m(r, a) = p[3 * idx[r] + a];
  m.rowwise() -= m.colwise().mean();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullV);
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (int a = 0; a < std::min<int>(3, int(svd.singularValues().size())); ++a) s[a] = svd.singularValues()[a];
  lambda = s.cwiseProduct(s) / double(idx.size() - 1);
  normal = svd.matrixV().col(2);
}

FeatureOptions fastOptions() {
  FeatureOptions o;
  return o;
}
}  // namespace

TEST_CASE("features equal a brute-force implementation on a random cloud") {
  Rng rng(51);
  const std::vector<float> a = randomCloud(rng, 1500, 30, 6), b = randomCloud(rng, 1200, 30, 6);
  const FeatureSet fs = computeHandCraftedFeatures(a.data(), a.size() / 3, b.data(), b.size() / 3, fastOptions());
  REQUIRE(fs.count == 1500);
  REQUIRE(fs.values.size() == 15000);
  // f8 against the DTM module directly.
  const DtmRaster dtm = buildDtm(a.data(), a.size() / 3);
  for (std::size_t i = 0; i < 1500; i += 3) {
    const std::vector<std::uint32_t> n10 = bruteKnn(a, i, 10);
    Eigen::Vector3d l10, n, l9, unused;
    pca(a, n10, l10, n);
    pca(a, std::vector<std::uint32_t>(n10.begin() + 1, n10.end()), l9, unused);
    if (n.z() < 0) n = -n;
    CHECK_NEAR(fs.at(i, 0), n.x(), 1e-4);
    CHECK_NEAR(fs.at(i, 1), n.y(), 1e-4);
    CHECK_NEAR(fs.at(i, 2), n.z(), 1e-4);
    CHECK_NEAR(fs.at(i, 3), 1 - l9[1] / l9[0], 1e-4);
    CHECK_NEAR(fs.at(i, 4), (l9[1] - l9[2]) / l9[0], 1e-4);
    CHECK_NEAR(fs.at(i, 5), std::cbrt(l9[0] * l9[1] * l9[2]), 1e-4);
    int lower = 0;
    float zmin = 1e9f, zmax = -1e9f;
    for (std::uint32_t j : n10) {
      lower += a[3 * j + 2] < a[3 * i + 2];
      zmin = std::min(zmin, a[3 * j + 2]);
      zmax = std::max(zmax, a[3 * j + 2]);
    }
    CHECK_EQ(fs.at(i, 6), float(1 + lower));
    CHECK_NEAR(fs.at(i, 7), zmax - zmin, 1e-6);
    CHECK_NEAR(fs.at(i, 8), a[3 * i + 2] - dtm.heightAt(a[3 * i], a[3 * i + 1]), 1e-5);
    std::size_t ball = 0, cyl = 0;
    for (std::size_t j = 0; j < b.size() / 3; ++j) {
      const float dx = b[3 * j] - a[3 * i], dy = b[3 * j + 1] - a[3 * i + 1], dz = b[3 * j + 2] - a[3 * i + 2];
      cyl += dx * dx + dy * dy <= 25.0f;
      ball += dx * dx + dy * dy + dz * dz <= 25.0f;
    }
    CHECK_NEAR(fs.at(i, 9), 100.0 * double(ball) / std::max(double(cyl), 0.1), 1e-4);
  }
  for (float v : fs.values) REQUIRE(std::isfinite(v));
}

TEST_CASE("plane: normal perpendicular, λ3 = 0, isotropic ring gives planarity 1") {
  // A tilted plane through the origin with normal nTrue; p at the centre of 9 points equally
  // spaced on a unit circle: N10 = p + ring, the 9-point set is the ring (λ1 = λ2, λ3 = 0).
  const Eigen::Vector3d nTrue = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  const Eigen::Vector3d u = nTrue.unitOrthogonal(), v = nTrue.cross(u);
  std::vector<float> pts = {0, 0, 0};
  for (int k = 0; k < 9; ++k) {
    const double t = 2 * M_PI * k / 9;
    const Eigen::Vector3d q = std::cos(t) * u + std::sin(t) * v;
    pts.insert(pts.end(), {float(q.x()), float(q.y()), float(q.z())});
  }
  const std::vector<std::uint32_t> knn = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const auto f = neighbourhoodFeatures(pts.data(), 0, knn.data(), 10);
  CHECK_NEAR(std::fabs(Eigen::Vector3d(f[0], f[1], f[2]).dot(nTrue)), 1.0, 1e-5);
  CHECK(f[2] >= 0);
  CHECK_NEAR(f[4], 1.0, 1e-4);  // planarity
  CHECK_NEAR(f[3], 0.0, 1e-4);  // linearity
  CHECK_NEAR(f[5], 0.0, 1e-3);  // omnivariance (λ3 ≈ 0, float coordinates)

  // A whole random plane: every normal ⟂ plane, linearity + planarity = 1 (λ3 = 0).
  Rng rng(52);
  std::vector<float> plane;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d q = 40 * uniform01(rng) * u + 40 * uniform01(rng) * v;
    plane.insert(plane.end(), {float(q.x()), float(q.y()), float(q.z())});
  }
  const FeatureSet fs = computeHandCraftedFeatures(plane.data(), 3000, plane.data(), 3000);
  for (std::size_t i = 0; i < 3000; i += 7) {
    CHECK_NEAR(Eigen::Vector3d(fs.at(i, 0), fs.at(i, 1), fs.at(i, 2)).dot(nTrue), 1.0, 1e-4);
    CHECK_NEAR(fs.at(i, 3) + fs.at(i, 4), 1.0, 1e-3);
    CHECK(fs.at(i, 5) < 1e-3);
  }
}

TEST_CASE("line: linearity 1, planarity 0, normal perpendicular to the line") {
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, 0.5).normalized();
  std::vector<float> line;
  for (int i = 0; i < 50; ++i) line.insert(line.end(), {float(d.x() * i), float(d.y() * i), float(d.z() * i)});
  const FeatureSet fs = computeHandCraftedFeatures(line.data(), 50, line.data(), 50);
  for (std::size_t i = 5; i < 45; ++i) {
    CHECK_NEAR(fs.at(i, 3), 1.0, 1e-5);
    CHECK_NEAR(fs.at(i, 4), 0.0, 1e-5);
    CHECK_NEAR(fs.at(i, 5), 0.0, 1e-3);
    const Eigen::Vector3d n(fs.at(i, 0), fs.at(i, 1), fs.at(i, 2));
    CHECK_NEAR(n.norm(), 1.0, 1e-5);
    CHECK_NEAR(n.dot(d), 0.0, 1e-3);
  }
}

TEST_CASE("sphere: normals radial up to sign") {
  Rng rng(53);
  std::vector<float> s;
  for (int i = 0; i < 6000; ++i) {
    Eigen::Vector3d q(standardNormal(rng), standardNormal(rng), standardNormal(rng));
    q = 10 * q.normalized();
    s.insert(s.end(), {float(q.x()), float(q.y()), float(q.z())});
  }
  const FeatureSet fs = computeHandCraftedFeatures(s.data(), 6000, s.data(), 6000);
  int good = 0;
  for (std::size_t i = 0; i < 6000; ++i) {
    const Eigen::Vector3d radial = Eigen::Vector3d(s[3 * i], s[3 * i + 1], s[3 * i + 2]).normalized();
    const double c = std::fabs(Eigen::Vector3d(fs.at(i, 0), fs.at(i, 1), fs.at(i, 2)).dot(radial));
    good += c > 0.99;
    CHECK(fs.at(i, 2) >= 0);
  }
  CHECK(good > 5900);
}

TEST_CASE("vertical rank and elevation range on a hand-made neighbourhood") {
  // 10 points: every point's N10 is the whole cloud.
  const float z[10] = {3.0f, 1.0f, 7.5f, 2.0f, 2.0f, 9.0f, 0.5f, 4.0f, 6.0f, 5.0f};
  std::vector<float> pts;
  for (int i = 0; i < 10; ++i) pts.insert(pts.end(), {0.1f * i, 0.05f * (i % 3), z[i]});
  const FeatureSet fs = computeHandCraftedFeatures(pts.data(), 10, pts.data(), 10);
  CHECK_EQ(fs.at(6, 6), 1.0f);   // lowest
  CHECK_EQ(fs.at(5, 6), 10.0f);  // highest
  CHECK_EQ(fs.at(0, 6), 5.0f);   // 3.0 is above 0.5, 1, 2, 2
  CHECK_EQ(fs.at(3, 6), 3.0f);   // tie at 2.0: both rank first among equals
  CHECK_EQ(fs.at(4, 6), 3.0f);
  for (int i = 0; i < 10; ++i) CHECK_NEAR(fs.at(i, 7), 8.5, 1e-6);
}

TEST_CASE("stability on a constructed configuration") {
  // Other epoch: a column of 20 points above (0,0) at z = 0..19, 4 points at planar distance 3
  // (z = 0), 1 at planar distance 6. From p = (0,0,0), r = 5: cylinder 24, ball 6 + 4 = 10.
  std::vector<float> other;
  for (int k = 0; k < 20; ++k) other.insert(other.end(), {0, 0, float(k)});
  other.insert(other.end(), {3, 0, 0, -3, 0, 0, 0, 3, 0, 0, -3, 0, 6, 0, 0});
  const std::vector<float> self = {0, 0, 0, 100, 100, 0, 0, 0, 5};
  const FeatureSet fs = computeHandCraftedFeatures(self.data(), 3, other.data(), other.size() / 3);
  CHECK_NEAR(fs.at(0, 9), 100.0 * 10 / 24, 1e-4);
  CHECK_EQ(fs.at(1, 9), 0.0f);  // no other-epoch point in the cylinder: 0, not NaN
  // (0,0,5): column z = 0..10 is in the ball (11), ring at distance sqrt(9 + 25) > 5: out.
  CHECK_NEAR(fs.at(2, 9), 100.0 * 11 / 24, 1e-4);
  CHECK_EQ(stability(0, 0), 0.0f);
  CHECK_NEAR(stability(3, 0), 3000.0, 1e-3);  // the reference's max(n2D, 0.1), unreachable in practice
}

TEST_CASE("degenerate neighbourhoods give defined values, never NaN") {
  const std::vector<float> one = {1, 2, 3};
  const FeatureSet a = computeHandCraftedFeatures(one.data(), 1, one.data(), 1);
  CHECK_EQ(a.at(0, 2), 1.0f);  // normal (0,0,1)
  CHECK_EQ(a.at(0, 3), 0.0f);
  CHECK_EQ(a.at(0, 6), 1.0f);
  CHECK_EQ(a.at(0, 9), 100.0f);
  std::vector<float> same;
  for (int i = 0; i < 12; ++i) same.insert(same.end(), {5, 5, 5});
  const FeatureSet b = computeHandCraftedFeatures(same.data(), 12, same.data(), 12);
  const std::vector<float> two = {0, 0, 0, 1, 0, 0};
  const FeatureSet c = computeHandCraftedFeatures(two.data(), 2, two.data(), 2);
  for (const FeatureSet* fs : {&a, &b, &c})
    for (float v : fs->values) CHECK(std::isfinite(v));
  CHECK_EQ(b.at(3, 0), 0.0f);
  CHECK_EQ(b.at(3, 2), 1.0f);
  CHECK_EQ(b.at(3, 4), 0.0f);
  CHECK_EQ(b.at(3, 5), 0.0f);
  CHECK_EQ(b.at(3, 7), 0.0f);
  const FeatureSet empty = computeHandCraftedFeatures(one.data(), 0, one.data(), 1);
  CHECK_EQ(empty.count, std::size_t(0));
  FeatureOptions bad;
  bad.knn = 0;
  CHECK_THROWS_WITH(computeHandCraftedFeatures(one.data(), 1, one.data(), 1, bad), "knn");
}

TEST_CASE("epoch pair: each epoch against the other; channels f0..f9 round trip") {
  Rng rng(54);
  PointCloud e1, e2;
  for (int i = 0; i < 400; ++i) e1.appendPoint({634000 + 20 * uniform01(rng), 4831000 + 20 * uniform01(rng), 10 + uniform01(rng)});
  for (int i = 0; i < 300; ++i) e2.appendPoint({634000 + 20 * uniform01(rng), 4831000 + 20 * uniform01(rng), 10 + 8 * uniform01(rng)});
  EpochPair pair(e1, e2);
  const FeatureSet f1 = computeHandCraftedFeatures(pair, WhichEpoch::Epoch1);
  const FeatureSet f2 = computeHandCraftedFeatures(pair, WhichEpoch::Epoch2);
  const FeatureSet f2b = computeHandCraftedFeatures(pair.epoch2().positions(), 300, pair.epoch1().positions(), 400);
  CHECK_EQ(f1.count, std::size_t(400));
  CHECK(f2.values == f2b.values);
  PointCloud c = pair.epoch2();
  CHECK(!hasFeatureChannels(c));
  CHECK_THROWS_WITH(featuresFromChannels(c, "pointCloud1.ply"), "pointCloud1.ply: no field 'f0'");
  addFeatureChannels(c, f2);
  CHECK(hasFeatureChannels(c));
  CHECK_EQ(c.attribute("f3").info().description, std::string("linearity"));
  CHECK(c.attribute("f9").type() == ScalarType::Float32);
  CHECK(featuresFromChannels(c).values == f2.values);
  CHECK_THROWS_WITH(addFeatureChannels(c, f1), "feature rows");
  // Stored as float64 (some PLY files): read as physical values.
  c.addAttribute({"f5", ScalarType::Float64}).data<double>()[7] = 2.5;
  CHECK_EQ(featuresFromChannels(c).at(7, 5), 2.5f);
  CHECK_EQ(std::string(featureName(9)), std::string("f9"));
  CHECK_EQ(std::string(featureDescription(8)), std::string("normalised height"));
}

TEST_CASE("large clouds (parallel path) assemble the same per-point values") {
  Rng rng(55);
  const std::vector<float> a = randomCloud(rng, 30000, 60, 8), b = randomCloud(rng, 20000, 60, 8);
  const FeatureSet fs = computeHandCraftedFeatures(a.data(), 30000, b.data(), 20000);
  const KdTree tree(a.data(), 30000);
  const DtmRaster dtm = buildDtm(a.data(), 30000);
  const ColumnCounter counter(b.data(), 20000, 5);
  std::uint32_t idx[10];
  float dist[10];
  for (std::size_t i = 0; i < 30000; i += 101) {
    const std::size_t k = tree.knn(&a[3 * i], 10, idx, dist);
    const auto f = neighbourhoodFeatures(a.data(), std::uint32_t(i), idx, k);
    for (int j = 0; j < 8; ++j) CHECK_EQ(fs.at(i, j), f[j]);
    CHECK_EQ(fs.at(i, 8), float(double(a[3 * i + 2]) - dtm.heightAt(a[3 * i], a[3 * i + 1])));
    const auto n = counter.count(&a[3 * i], 5);
    CHECK_EQ(fs.at(i, 9), stability(n.ball, n.cylinder));
  }
  CHECK(fs.timings.total > 0);
}
