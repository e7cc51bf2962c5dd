#include <cmath>

#include <algorithm>

#include "baselines/c2c.h"
#include "common/error.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// Absolute UTM-like coordinates: the pair rebases both epochs on one origin.
const Eigen::Vector3d kFar(634000.0, 4831000.0, 50.0);

PointCloud randomBox(Rng& rng, std::size_t n, double size) {
  PointCloud c;
  c.setOrigin(kFar);
  for (std::size_t i = 0; i < n; ++i)
    c.appendPoint(kFar + Eigen::Vector3d(uniform01(rng), uniform01(rng), uniform01(rng) * 0.3) * size);
  return c;
}

class CancelAtOnce : public Progress {
 public:
  void report(double, const std::string&) override {}
  bool cancelRequested() const override { return true; }
};

}  // namespace

TEST_CASE("C2C equals brute-force nearest distances; dz and dxy split the vector") {
  Rng rng(deriveSeed(kDefaultSeed, 1));
  EpochPair pair(randomBox(rng, 3000, 10.0), randomBox(rng, 1000, 10.0));
  C2COptions options;
  options.splitComponents = true;
  const C2CResult r = computeC2C(pair, options);
  REQUIRE(r.distance.size() == 1000);
  REQUIRE(r.dz.size() == 1000 && r.dxy.size() == 1000);
  const PointCloud& e1 = pair.epoch1();
  const PointCloud& e2 = pair.epoch2();
  int wrong = 0;
  for (std::size_t i = 0; i < e2.size(); ++i) {
    double best = 1e30;
    std::size_t bestJ = 0;
    for (std::size_t j = 0; j < e1.size(); ++j) {
      const double d = (e2.offsetAt(i) - e1.offsetAt(j)).cast<double>().norm();
      if (d < best) best = d, bestJ = j;
    }
    if (std::fabs(r.distance[i] - best) > 1e-6 || r.nearest[i] != bestJ) ++wrong;
    const Eigen::Vector3f v = e2.offsetAt(i) - e1.offsetAt(r.nearest[i]);
    CHECK_NEAR(r.dz[i], v.z(), 1e-6);
    CHECK_NEAR(std::hypot(r.dxy[i], r.dz[i]), r.distance[i], 1e-5);
  }
  CHECK_EQ(wrong, 0);
  CHECK_EQ(r.localModelCount, std::size_t(0));
}

TEST_CASE("C2C local least-squares plane gives the plane distance on a tilted plane") {
  // Epoch 1: a 0.25 m grid on z = 0.3 x + 0.2 y. Epoch 2: points at a known distance above it,
  // placed between grid nodes, so the nearest-point distance overestimates.
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.3, -0.2, 1.0).normalized();
  auto onPlane = [](double x, double y) { return Eigen::Vector3d(x, y, 0.3 * x + 0.2 * y); };
  PointCloud e1, e2;
  e1.setOrigin(kFar);
  e2.setOrigin(kFar);
  for (int i = 0; i <= 80; ++i)
    for (int j = 0; j <= 80; ++j) e1.appendPoint(kFar + onPlane(0.25 * i, 0.25 * j));
  Rng rng(deriveSeed(kDefaultSeed, 2));
  const double offset = 0.07;
  for (int k = 0; k < 500; ++k) {
    const double x = 3 + 14 * uniform01(rng), y = 3 + 14 * uniform01(rng);
    e2.appendPoint(kFar + onPlane(x, y) + offset * normal);
  }
  EpochPair pair(std::move(e1), std::move(e2));

  C2COptions options;
  options.model = C2CModel::LeastSquaresPlane;
  options.localModelNeighbours = 8;
  options.splitComponents = true;
  const C2CResult r = computeC2C(pair, options);
  const C2CResult nn = computeC2C(pair);
  double worst = 0;
  for (std::size_t i = 0; i < r.distance.size(); ++i) {
    worst = std::max(worst, std::fabs(r.distance[i] - offset));
    CHECK(nn.distance[i] >= r.distance[i] - 1e-6f);
    // dz is the vertical component of the offset vector from the plane's nearest point.
    CHECK_NEAR(r.dz[i], offset * normal.z(), 1e-4);
  }
  CHECK(worst < 2e-4);  // float offsets of ~20 m: ~1e-6 relative
  CHECK_EQ(r.localModelCount, r.distance.size());
  double nnMean = 0;
  for (float d : nn.distance) nnMean += d / nn.distance.size();
  CHECK(nnMean > offset + 0.01);  // the plain distance is visibly biased here
}

TEST_CASE("C2C channels, option checks and cancellation") {
  Rng rng(deriveSeed(kDefaultSeed, 3));
  EpochPair pair(randomBox(rng, 500, 5.0), randomBox(rng, 200, 5.0));
  C2COptions options;
  options.splitComponents = true;
  const C2CResult r = computeC2C(pair, options);
  PointCloud copy = pair.epoch2();
  addC2CChannels(copy, r);
  REQUIRE(copy.has(attr::C2C) && copy.has(attr::C2CDz) && copy.has(attr::C2CDxy));
  CHECK(copy.attribute(attr::C2C).type() == ScalarType::Float32);
  CHECK_EQ(copy.attribute(attr::C2C).data<float>()[17], r.distance[17]);
  PointCloud wrongSize = pair.epoch1();
  CHECK_THROWS_WITH(addC2CChannels(wrongSize, r), "200 distances");

  options.model = C2CModel::LeastSquaresPlane;
  options.localModelNeighbours = 2;
  CHECK_THROWS_WITH(computeC2C(pair, options), "at least 3 neighbours");

  CancelAtOnce cancel;
  CHECK_THROWS_WITH(computeC2C(pair, C2COptions{}, cancel), "cancelled");
}
