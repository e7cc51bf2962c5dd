// The per-point data a review draws of a pair (review/pair_change_view.h), on a scene whose
// answers are known: ground at 100 m in both epochs, a new 10 m roof in epoch 2, and epoch 2
// reaching 6 m past epoch 1's edge (nothing to compare there).
#include <cmath>

#include "review/pair_change_view.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
const Eigen::Vector3d kCorner(500000.0, 5400000.0, 0.0);

// Epoch 1: x in [0, 20), epoch 2: x in [0, 26); both y in [0, 20), 0.5 m spacing; epoch 2 has a
// roof at 110 m over [5, 9)^2.
EpochPair makePair() {
  PointCloud e1, e2;
  e1.setOrigin(kCorner);
  e2.setOrigin(kCorner);
  for (int ix = 0; ix < 52; ++ix)
    for (int iy = 0; iy < 40; ++iy) {
      const double x = 0.25 + 0.5 * ix, y = 0.25 + 0.5 * iy;
      const bool roof = x > 5 && x < 9 && y > 5 && y < 9;
      if (x < 20) e1.appendPoint(kCorner + Eigen::Vector3d(x, y, 100));
      e2.appendPoint(kCorner + Eigen::Vector3d(x + 0.05, y + 0.05, roof ? 110 : 100));
    }
  return EpochPair(std::move(e1), std::move(e2));
}
}  // namespace

TEST_CASE("height change of epoch 2: the roof's 10 m, ground's 0, NaN beyond epoch 1's reach") {
  const EpochPair pair = makePair();
  const PairChangeView v = pairChangeView(pair);
  REQUIRE(v.heightChange2.size() == pair.epoch2().size());
  int roof = 0, ground = 0, none = 0;
  for (std::size_t i = 0; i < pair.epoch2().size(); ++i) {
    const Eigen::Vector3d p = pair.epoch2().position(i).cast<double>() - kCorner;  // absolute: back to the scene
    const float dz = v.heightChange2[i];
    if (p.x() > 22.1) {  // more than 2 m (in plan) from the last epoch-1 column at x = 19.75
      CHECK(std::isnan(dz));
      ++none;
    } else if (p.z() > 105) {
      CHECK(std::fabs(dz - 10.0f) < 1e-3f);
      ++roof;
    } else if (p.x() < 19) {
      CHECK(std::fabs(dz) < 1e-3f);
      ++ground;
    }
  }
  CHECK(roof == 64);
  CHECK(none > 0);
  CHECK(ground > 0);
  CHECK(v.change2.heightChange.size() == pair.epoch2().size());
}

TEST_CASE("epoch 1: the epoch-2 point above it, and its height change") {
  const EpochPair pair = makePair();
  const PairChangeView v = pairChangeView(pair);
  REQUIRE(v.epoch2Under1.size() == pair.epoch1().size());
  for (std::size_t i = 0; i < pair.epoch1().size(); ++i) {
    const std::int32_t j = v.epoch2Under1[i];
    REQUIRE(j >= 0);  // every epoch-1 point has epoch 2 within 0.08 m
    const auto a = pair.epoch1().position(i), b = pair.epoch2().position(std::size_t(j));
    CHECK(std::hypot(a.x() - b.x(), a.y() - b.y()) < 0.1);
    CHECK(std::fabs(v.heightChange1[i] - (b.z() - a.z())) < 1e-4f);
  }
}

TEST_CASE("the radii decide what counts as the same spot") {
  const EpochPair pair = makePair();
  PairChangeViewOptions tight;
  tight.heightChangeRadius = 0.05f;  // below the 0.07 m offset between the epochs: nothing matches
  tight.underRadius = 0.05f;
  const PairChangeView v = pairChangeView(pair, tight);
  for (float dz : v.heightChange2) CHECK(std::isnan(dz));
  for (std::int32_t j : v.epoch2Under1) CHECK(j == -1);
}
