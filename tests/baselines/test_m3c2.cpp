#include <Eigen/Geometry>
#include <cmath>

#include "baselines/m3c2.h"
#include "common/error.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

const Eigen::Vector3d kFar(634000.0, 4831000.0, 50.0);

struct Plane {
  Eigen::Vector3d normal;  // unit, n.z > 0
  Eigen::Vector3d u, v;    // in-plane axes
};

Plane makePlane(double tiltDegrees) {
  const double a = tiltDegrees * M_PI / 180.0;
  Plane p;
  p.normal = Eigen::Vector3d(std::sin(a) * 0.6, std::sin(a) * 0.8, std::cos(a));
  p.u = p.normal.unitOrthogonal();
  p.v = p.normal.cross(p.u);
  return p;
}

// `count` points uniform on a side × side patch of the plane through kFar + shift·n, with
// Gaussian noise of `sigma` along the normal.
PointCloud noisyPlane(const Plane& plane, double side, std::size_t count, double shift, double sigma,
                      Rng& rng) {
  PointCloud c;
  c.setOrigin(kFar);
  c.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double a = (uniform01(rng) - 0.5) * side, b = (uniform01(rng) - 0.5) * side;
    c.appendPoint(kFar + a * plane.u + b * plane.v + (shift + sigma * standardNormal(rng)) * plane.normal);
  }
  return c;
}

// A regular `step` grid on the plane shifted by shift·n: noise-free and centrally symmetric about
// grid nodes, so a vertical cylinder through a slope sees no sampling imbalance.
PointCloud gridPlane(const Plane& plane, double side, double step, double shift) {
  PointCloud c;
  c.setOrigin(kFar);
  const int half = int(std::lround(side / (2 * step)));
  for (int i = -half; i <= half; ++i)
    for (int j = -half; j <= half; ++j) c.appendPoint(kFar + step * (i * plane.u + j * plane.v) + shift * plane.normal);
  return c;
}

// Core points on a small grid around the patch centre (absolute coordinates, own origin).
PointCloud coreGrid(const Plane& plane, double step) {
  PointCloud c;
  c.setOrigin(kFar + Eigen::Vector3d(1, 2, 3));
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) c.appendPoint(kFar + i * step * plane.u + j * step * plane.v);
  return c;
}

M3C2Options planeOptions() {
  M3C2Options o;
  o.normalRadius = 1.0;
  o.cylinderRadius = 2.0;
  o.cylinderHalfLength = 1.0;
  return o;
}

class CancelAtOnce : public Progress {
 public:
  void report(double, const std::string&) override {}
  bool cancelRequested() const override { return true; }
};

}  // namespace

TEST_CASE("M3C2 recovers a known displacement of noisy flat and tilted planes, with its LoD") {
  const double sigma = 0.02, shift = 0.10;
  for (double tilt : {0.0, 35.0}) {
    Rng rng(deriveSeed(kDefaultSeed, std::uint64_t(tilt)));
    const Plane plane = makePlane(tilt);
    // 14 m patches at 1000 points/m²: ~12 500 points per 2 m cylinder, standard error 0.25 mm.
    EpochPair pair(noisyPlane(plane, 14, 196000, 0, sigma, rng), noisyPlane(plane, 14, 196000, shift, sigma, rng));
    const M3C2Result r = computeM3C2(pair, coreGrid(plane, 2.0), planeOptions());
    REQUIRE(r.size() == 9);
    CHECK_EQ(r.emptyCylinderCount + r.noNormalCount + r.noLoDCount, std::size_t(0));
    for (std::size_t i = 0; i < r.size(); ++i) {
      CHECK_NEAR(r.distance[i], shift, 1e-3);
      const Eigen::Vector3d n(r.normal[3 * i], r.normal[3 * i + 1], r.normal[3 * i + 2]);
      CHECK(n.dot(plane.normal) > std::cos(0.5 * M_PI / 180));  // within 0.5°, oriented +z
      CHECK_NEAR(r.std1[i], sigma, 0.1 * sigma);
      CHECK_NEAR(r.std2[i], sigma, 0.1 * sigma);
      const double expected = 1.96 * sigma * std::sqrt(1.0 / r.n1[i] + 1.0 / r.n2[i]);
      CHECK_NEAR(r.lod[i], expected, 0.2 * expected);
      CHECK(r.n1[i] > 11000 && r.n2[i] > 11000);
      CHECK_EQ(r.significant[i], std::uint8_t(1));  // 10 cm >> LoD ≈ 0.5 mm
    }
    CHECK_EQ(r.significantCount, std::size_t(9));
  }
}

TEST_CASE("M3C2 significance: none for zero displacement with a registration error, all for a large one") {
  const double sigma = 0.02;
  const Plane plane = makePlane(20);
  Rng rng(deriveSeed(kDefaultSeed, 7));
  EpochPair still(noisyPlane(plane, 10, 40000, 0, sigma, rng), noisyPlane(plane, 10, 40000, 0, sigma, rng));
  M3C2Options o = planeOptions();
  o.cylinderRadius = 1.0;
  M3C2Result r = computeM3C2(still, coreGrid(plane, 2.0), o);
  // Without a registration error the LoD is a 95 % interval: a few false detections are expected.
  CHECK(r.significantCount <= 2);
  o.registrationError = 0.01;
  r = computeM3C2(still, coreGrid(plane, 2.0), o);
  CHECK_EQ(r.significantCount, std::size_t(0));
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double expected = 1.96 * (std::sqrt(double(r.std1[i]) * r.std1[i] / r.n1[i] +
                                              double(r.std2[i]) * r.std2[i] / r.n2[i]) + 0.01);
    CHECK_NEAR(r.lod[i], expected, 1e-6);
    CHECK(std::fabs(r.distance[i]) < 0.004);
  }

  EpochPair moved(noisyPlane(plane, 10, 40000, 0, sigma, rng), noisyPlane(plane, 10, 40000, -0.5, sigma, rng));
  r = computeM3C2(moved, coreGrid(plane, 2.0), o);
  CHECK_EQ(r.significantCount, std::size_t(9));
  for (float d : r.distance) CHECK_NEAR(d, -0.5, 0.004);  // 5 standard errors; signed: epoch 2 below epoch 1
}

TEST_CASE("M3C2 median mode: median distance and interquartile spread") {
  const double sigma = 0.02;
  const Plane plane = makePlane(0);
  Rng rng(deriveSeed(kDefaultSeed, 8));
  EpochPair pair(noisyPlane(plane, 10, 100000, 0, sigma, rng), noisyPlane(plane, 10, 100000, 0.2, sigma, rng));
  M3C2Options o = planeOptions();
  o.statistic = M3C2Statistic::Median;
  const M3C2Result r = computeM3C2(pair, coreGrid(plane, 2.0), o);
  for (std::size_t i = 0; i < r.size(); ++i) {
    CHECK_NEAR(r.distance[i], 0.2, 1.5e-3);
    CHECK_NEAR(r.std1[i], 1.349 * sigma, 0.1 * 1.349 * sigma);  // IQR of a normal = 1.349 σ
  }
}

TEST_CASE("M3C2 vertical orientation measures along z; radii and half-length are exact bounds") {
  // Tilted plane shifted along its normal: the vertical M3C2 distance is shift / cos(tilt). (With
  // random sampling the slope inside the disc, not the method, would dominate the error.)
  const Plane plane = makePlane(30);
  EpochPair pair(gridPlane(plane, 12, 0.05, 0), gridPlane(plane, 12, 0.05, 0.3));
  M3C2Options o = planeOptions();
  o.orientation = M3C2Orientation::Vertical;
  o.normalRadius = 0;          // unused when vertical
  o.cylinderHalfLength = 2.0;  // the tilted surface spans ±1.2 m of z inside a 2 m radius
  const M3C2Result r = computeM3C2(pair, coreGrid(plane, 2.0), o);
  for (std::size_t i = 0; i < r.size(); ++i) {
    CHECK_NEAR(r.distance[i], 0.3 / plane.normal.z(), 2e-3);
    CHECK_EQ(r.normal[3 * i + 2], 1.0f);
  }

  // A column of points on the axis of a vertical cylinder (r = 0.5, h = 3: six slices), some
  // exactly on slice boundaries, plus points just inside / outside the radius and the ends.
  PointCloud column;
  column.setOrigin(Eigen::Vector3d::Zero());
  std::size_t inside = 0;
  for (int k = -30; k <= 30; ++k) {
    const double z = 0.1 * k;
    column.appendPoint({0, 0, z});
    column.appendPoint({0.49, 0, z});
    column.appendPoint({0, -0.51, z});
    inside += 2;
  }
  for (double z : {-2.0, -1.0, 1.0, 2.0}) column.appendPoint({0.2, 0.2, z}), ++inside;
  column.appendPoint({0, 0, 3.05});
  column.appendPoint({0, 0, -3.05});
  EpochPair cyl(column, column);
  M3C2Options c;
  c.orientation = M3C2Orientation::Vertical;
  c.cylinderRadius = 0.5;
  c.cylinderHalfLength = 3.0;
  PointCloud core;
  core.appendPoint(Eigen::Vector3d::Zero());
  const M3C2Result rc = computeM3C2(cyl, core, c);
  CHECK_EQ(rc.n1[0], std::uint32_t(inside));
  CHECK_EQ(rc.n2[0], std::uint32_t(inside));
  CHECK_NEAR(rc.distance[0], 0.0, 1e-9);
  CHECK_EQ(rc.significant[0], std::uint8_t(0));
}

TEST_CASE("M3C2 no data: an empty cylinder or a missing normal gives NaN, counted") {
  const Plane plane = makePlane(0);
  Rng rng(deriveSeed(kDefaultSeed, 10));
  PointCloud e1 = noisyPlane(plane, 10, 20000, 0, 0.01, rng);
  PointCloud e2 = noisyPlane(plane, 10, 20000, 0, 0.01, rng);
  // Epoch 2 also covers a patch 30 m away that epoch 1 does not.
  for (int i = 0; i < 2000; ++i)
    e2.appendPoint(kFar + Eigen::Vector3d(30 + uniform01(rng) * 4, uniform01(rng) * 4, 0.01 * standardNormal(rng)));
  EpochPair pair(std::move(e1), std::move(e2));
  PointCloud core;
  core.setOrigin(kFar);
  core.appendPoint(kFar);                                // covered by both
  core.appendPoint(kFar + Eigen::Vector3d(32, 2, 0));    // epoch 2 only
  M3C2Options o = planeOptions();
  o.cylinderRadius = 1.0;
  M3C2Result r = computeM3C2(pair, core, o);  // normals from epoch 1: none over there
  CHECK(std::isfinite(r.distance[0]));
  CHECK(std::isnan(r.distance[1]) && std::isnan(r.lod[1]) && std::isnan(r.normal[3]));
  CHECK_EQ(r.noNormalCount, std::size_t(1));
  CHECK_EQ(r.emptyCylinderCount, std::size_t(0));
  CHECK_EQ(r.significant[1], std::uint8_t(0));

  o.normalSource = M3C2NormalSource::Epoch2;
  r = computeM3C2(pair, core, o);
  CHECK(std::isnan(r.distance[1]) && std::isnan(r.std1[1]) && std::isfinite(r.std2[1]));
  CHECK_EQ(r.n1[1], std::uint32_t(0));
  CHECK(r.n2[1] > 100);
  CHECK_EQ(r.emptyCylinderCount, std::size_t(1));
  CHECK_EQ(r.noNormalCount, std::size_t(0));
  CHECK_NEAR(r.normal[5], 1.0, 1e-3);

  o.normalSource = M3C2NormalSource::Both;
  r = computeM3C2(pair, core, o);
  CHECK_EQ(r.emptyCylinderCount, std::size_t(1));
  CHECK(std::isfinite(r.distance[0]));

  // Too few points for the statistics: a distance, but no LoD.
  PointCloud sparse1, sparse2;
  sparse1.appendPoint({0, 0, 0});
  sparse1.appendPoint({0.1, 0, 0});
  sparse2.appendPoint({0, 0, 0.5});
  sparse2.appendPoint({0.2, 0.1, 0.5});
  sparse2.appendPoint({0.1, 0.2, 0.5});
  EpochPair few(sparse1, sparse2);
  M3C2Options v;
  v.orientation = M3C2Orientation::Vertical;
  v.cylinderRadius = 1;
  v.cylinderHalfLength = 1;
  const M3C2Result rf = computeM3C2(few, std::vector<std::uint32_t>{0}, v);
  CHECK_NEAR(rf.distance[0], 0.5, 1e-6);
  CHECK(std::isnan(rf.lod[0]));
  CHECK_EQ(rf.noLoDCount, std::size_t(1));
}

TEST_CASE("M3C2 orientation options, core point forms, channels, option checks, cancel") {
  const Plane plane = makePlane(10);
  Rng rng(deriveSeed(kDefaultSeed, 11));
  EpochPair pair(noisyPlane(plane, 8, 20000, 0, 0.01, rng), noisyPlane(plane, 8, 20000, 0.05, 0.01, rng));
  M3C2Options o = planeOptions();
  const M3C2Result up = computeM3C2(pair, coreGrid(plane, 1.0), o);
  o.orientation = M3C2Orientation::TowardsDirection;
  o.orientationTarget = Eigen::Vector3d(0, 0, -1);
  const M3C2Result down = computeM3C2(pair, coreGrid(plane, 1.0), o);
  o.orientation = M3C2Orientation::TowardsPoint;
  o.orientationTarget = kFar - 100 * plane.normal;  // a "sensor" below the surface
  const M3C2Result towards = computeM3C2(pair, coreGrid(plane, 1.0), o);
  for (std::size_t i = 0; i < up.size(); ++i) {
    CHECK_NEAR(up.distance[i], 0.05, 2e-3);
    CHECK_NEAR(down.distance[i], -up.distance[i], 1e-6);
    CHECK_NEAR(towards.distance[i], -up.distance[i], 1e-6);
    CHECK_NEAR(down.normal[3 * i + 2], -up.normal[3 * i + 2], 1e-6);
  }

  // The same core points as indices into epoch 2, as a cloud on the pair's origin, as a cloud
  // on another origin: identical results.
  const std::vector<std::uint32_t> idx{5, 500, 5000};
  M3C2Options p = planeOptions();
  const M3C2Result byIndex = computeM3C2(pair, idx, p);
  const PointCloud sub = pair.epoch2().subset(idx);
  const M3C2Result byCloud = computeM3C2(pair, sub, p);
  for (std::size_t i = 0; i < idx.size(); ++i) CHECK_EQ(byIndex.distance[i], byCloud.distance[i]);
  CHECK_THROWS_WITH(computeM3C2(pair, std::vector<std::uint32_t>{40000}, p), "past the end");

  PointCloud out = sub;
  addM3C2Channels(out, byCloud);
  for (const char* name : {attr::M3C2Distance, attr::M3C2Lod, attr::M3C2Std1, attr::M3C2Std2, attr::M3C2Nx,
                           attr::M3C2Ny, attr::M3C2Nz})
    CHECK(out.has(name) && out.attribute(name).type() == ScalarType::Float32);
  CHECK(out.attribute(attr::M3C2Significant).type() == ScalarType::UInt8);
  CHECK(out.attribute(attr::M3C2N1).type() == ScalarType::UInt32);
  CHECK_EQ(out.attribute(attr::M3C2N2).data<std::uint32_t>()[1], byCloud.n2[1]);
  PointCloud wrong = pair.epoch1();
  CHECK_THROWS_WITH(addM3C2Channels(wrong, byCloud), "3 core points");

  const PointCloud cores = m3c2CorePointsBySubsampling(pair, 2.0);
  CHECK(cores.size() > 10 && cores.size() < 40);  // ~ (8 / 2)² voxels, a few more at the edges
  CHECK(cores.origin() == pair.origin());

  M3C2Options bad = planeOptions();
  bad.cylinderRadius = 0;
  CHECK_THROWS_WITH(computeM3C2(pair, idx, bad), "cylinder radius must be a positive radius");
  bad = planeOptions();
  bad.normalRadius = -1;
  CHECK_THROWS_WITH(computeM3C2(pair, idx, bad), "diameters");
  bad = planeOptions();
  bad.registrationError = -0.1;
  CHECK_THROWS_WITH(computeM3C2(pair, idx, bad), "registration error");

  CancelAtOnce cancel;
  CHECK_THROWS_WITH(computeM3C2(pair, idx, p, cancel), "cancelled");
}
