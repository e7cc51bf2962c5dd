#include <cmath>
#include <limits>

#include "baselines/otsu.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("Otsu on a hand-computed histogram: the exact bin, first maximum on ties") {
  // hist [2, 1, 0, 3]: w0·w1·(μ0 − μ1)² = 50 (k = 0), 64 (k = 1), 64 (k = 2) → k = 1.
  CHECK_EQ(otsuBin({2, 1, 0, 3}), std::size_t(1));
  CHECK_EQ(otsuBin({5, 0, 0, 0, 5}), std::size_t(0));
  CHECK_EQ(otsuBin({0, 4, 0}), std::size_t(2));  // one non-empty bin: nothing above
  CHECK_THROWS_WITH(otsuBin({0, 0}), "empty");
  // The same histogram from values over [0, 4] in 4 bins (scikit-image gives 1.5 too).
  const std::vector<float> v{0.0f, 0.2f, 1.5f, 3.2f, 3.6f, 4.0f};
  const double t = otsuThreshold(v, 4);
  CHECK_NEAR(t, 1.5, 1e-12);
  const std::vector<std::uint8_t> changed = changedAbove(v, t);
  CHECK((changed == std::vector<std::uint8_t>{0, 0, 0, 1, 1, 1}));
}

TEST_CASE("Otsu separates a bimodal mixture of distances and ignores NaN") {
  Rng rng(deriveSeed(kDefaultSeed, 21));
  std::vector<float> d;
  for (int i = 0; i < 8000; ++i) d.push_back(float(std::fabs(0.05 + 0.02 * standardNormal(rng))));
  for (int i = 0; i < 2000; ++i) d.push_back(float(2.0 + 0.3 * standardNormal(rng)));
  for (int i = 0; i < 50; ++i) d.push_back(std::numeric_limits<float>::quiet_NaN());
  d.push_back(std::numeric_limits<float>::infinity());
  for (std::size_t bins : {256, 1024}) {
    const double t = otsuThreshold(d, bins);
    CHECK(t > 0.2 && t < 1.4);
    const std::vector<std::uint8_t> changed = changedAbove(d, t);
    std::size_t n = 0;
    for (std::size_t i = 0; i < 10000; ++i) n += changed[i];
    CHECK(n >= 1990 && n <= 2010);
    CHECK_EQ(changed[8000 + 2000], std::uint8_t(0));  // NaN → unchanged
  }
}

TEST_CASE("Otsu edge cases and the channel") {
  CHECK_EQ(otsuThreshold({0.3f, 0.3f, 0.3f}), 0.3f);
  CHECK((changedAbove({0.3f, 0.3f}, otsuThreshold({0.3f, 0.3f})) == std::vector<std::uint8_t>{0, 0}));
  CHECK_THROWS_WITH(otsuThreshold({std::numeric_limits<float>::quiet_NaN()}), "no finite value");
  CHECK_THROWS_WITH(otsuThreshold({1.0f, 2.0f}, 1), "at least 2");
  PointCloud c;
  c.resize(3);
  addOtsuChangedChannel(c, {0, 1, 1});
  CHECK_EQ(c.attribute(attr::C2COtsuChanged).data<std::uint8_t>()[1], std::uint8_t(1));
  CHECK_THROWS_WITH(addOtsuChangedChannel(c, {1}), "1 flags");
}
