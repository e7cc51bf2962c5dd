// The synthetic city: determinism, Urb3DCD label semantics and proportions, airborne sampling
// (densities, facades, canopy penetration), LAS-like attributes, option checks.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/error.h"
#include "sim/city_simulator.h"
#include "sim_checks.h"
#include "testing.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

CitySimOptions defaultOptions(std::uint64_t seed) {
  CitySimOptions o;
  o.seed = seed;
  o.surfaceAttribute = true;
  return o;
}

// The default tile of seed 1, simulated once for the cases that only read it.
const SimulatedPair& defaultPair() {
  static const SimulatedPair pair = simulateCityPair(defaultOptions(1));
  return pair;
}

}  // namespace

TEST_CASE("same seed gives bit-identical clouds, another seed another city") {
  const SimulatedPair& a = defaultPair();
  const SimulatedPair b = simulateCityPair(defaultOptions(1));
  CHECK(identical(a.epoch1, b.epoch1));
  CHECK(identical(a.epoch2, b.epoch2));
  CHECK_EQ(a.description, b.description);
  const SimulatedPair c = simulateCityPair(defaultOptions(2));
  CHECK(!identical(a.epoch1, c.epoch1));
  CHECK(!identical(a.epoch2, c.epoch2));
}

TEST_CASE("the result does not depend on the number of threads") {
  CitySimOptions o = defaultOptions(9);
  o.size = 100;
  CHECK(sameOnAnyThreads(o));
}

TEST_CASE("label_ch: epoch 1 all unchanged, epoch 2 has every change class in sane proportions") {
  const SimulatedPair& p = defaultPair();
  REQUIRE(p.epoch1.has(attr::ChangeLabel));
  REQUIRE(p.epoch2.has(attr::ChangeLabel));
  CHECK(p.epoch1.attribute(attr::ChangeLabel).type() == ScalarType::Int32);
  const auto c1 = labelCounts(p.epoch1);
  CHECK_EQ(c1[0], p.epoch1.size());
  const auto c2 = labelCounts(p.epoch2);
  std::size_t total = 0;
  for (std::size_t n : c2) total += n;
  CHECK_EQ(total, p.epoch2.size());  // no label outside 0..6
  const double n = double(p.epoch2.size());
  CHECK(c2[0] / n > 0.80);
  CHECK(c2[0] / n < 0.97);
  for (int k = 1; k <= 6; ++k) {
    CHECK(c2[k] >= 100);
    CHECK(p.summary.changeInstances[k] >= 2);
  }
  CHECK(c2[6] / n < 0.03);
}

TEST_CASE("no change asked, no change labelled") {
  CitySimOptions o = defaultOptions(5);
  o.size = 120;
  o.buildingChangeRate = o.vegetationChangeRate = o.mobileObjectRate = 0;
  o.minChangeInstances = 0;
  const SimulatedPair p = simulateCityPair(o);
  CHECK(p.epoch2.size() > 10000);
  const std::size_t unchanged = labelCounts(p.epoch2)[0];
  CHECK_EQ(unchanged, p.epoch2.size());
}

TEST_CASE("coordinates are finite, absolute and inside the tile") {
  const SimulatedPair& p = defaultPair();
  const CitySimOptions o;
  for (const PointCloud* c : {&p.epoch1, &p.epoch2}) {
    c->checkFinite("simulated");
    const Box3d b = c->bounds();
    CHECK(b.min.x() >= o.origin.x() && b.max.x() <= o.origin.x() + o.size);
    CHECK(b.min.y() >= o.origin.y() && b.max.y() <= o.origin.y() + o.size);
    CHECK(b.max.x() - b.min.x() > 0.98 * o.size);  // the whole tile is covered
    CHECK(b.min.z() > o.groundElevation - 15 && b.max.z() < o.groundElevation + 60);
    CHECK(b.max.z() - b.min.z() > 15);  // buildings and trees stand up
  }
}

TEST_CASE("LAS-like attributes: returns, classes, flight lines, GPS time along the lines") {
  const SimulatedPair& p = defaultPair();
  for (int e = 0; e < 2; ++e) {
    const PointCloud& c = e == 0 ? p.epoch1 : p.epoch2;
    const auto* rn = channel<std::uint8_t>(c, attr::ReturnNumber);
    const auto* nr = channel<std::uint8_t>(c, attr::NumberOfReturns);
    const auto* cls = channel<std::uint8_t>(c, attr::Classification);
    const auto* line = channel<std::uint16_t>(c, attr::PointSourceId);
    const auto* gps = channel<double>(c, attr::GpsTime);
    const auto* intensity = channel<std::uint16_t>(c, attr::Intensity);
    CHECK(c.has(attr::ScanAngle));
    bool returnsOk = true, timeOk = true, lineOk = true;
    std::size_t veg = 0, vegMulti = 0, roof = 0, roofMulti = 0, bright = 0;
    int classSeen[7] = {0, 0, 0, 0, 0, 0, 0};
    for (std::size_t i = 0; i < c.size(); ++i) {
      returnsOk = returnsOk && rn[i] >= 1 && rn[i] <= nr[i] && nr[i] <= 5;
      if (i > 0) timeOk = timeOk && gps[i] >= gps[i - 1];
      lineOk = lineOk && line[i] / 100 == e + 1;
      if (cls[i] < 7) classSeen[cls[i]] = 1;
      if (cls[i] == 5) { ++veg; vegMulti += nr[i] > 1; }
      if (cls[i] == 6) { ++roof; roofMulti += nr[i] > 1; }
      bright += intensity[i] > 1000;
    }
    CHECK(returnsOk);
    CHECK(timeOk);
    CHECK(lineOk);
    CHECK(classSeen[1] && classSeen[2] && classSeen[4] && classSeen[5] && classSeen[6]);
    CHECK(vegMulti > 0.3 * veg);     // canopies give several returns per pulse
    CHECK(roofMulti < 0.1 * roof);   // roofs mostly one
    CHECK(bright > 0.9 * c.size());
  }
  // The two campaigns are years apart.
  CHECK(channel<double>(p.epoch2, attr::GpsTime)[0] > channel<double>(p.epoch1, attr::GpsTime)[p.epoch1.size() - 1]);
}

TEST_CASE("open ground density is the requested pulse density; epoch 2 denser as asked") {
  const SimulatedPair& p = defaultPair();
  const CitySimOptions o;
  for (int e = 0; e < 2; ++e) {
    const OpenGround open = openGround(e == 0 ? p.epoch1 : p.epoch2, o.size);
    REQUIRE(open.area > 400);
    const double density = open.density;
    const double wanted = e == 0 ? o.density1 : o.density2;
    std::printf("  epoch %d: open ground %.0f m2, %.3f points/m2 (asked %.1f)\n", e + 1, open.area, density, wanted);
    CHECK(std::fabs(density / wanted - 1) < 0.08);
  }
  CHECK(p.epoch2.size() > p.epoch1.size());
}

TEST_CASE("facades are sampled much more sparsely than roofs") {
  const SimulatedPair& p = defaultPair();
  const auto* surface = channel<std::uint8_t>(p.epoch1, "sim_surface");
  std::size_t roof = 0, facade = 0;
  for (std::size_t i = 0; i < p.epoch1.size(); ++i) {
    roof += surface[i] == 1;
    facade += surface[i] == 2;
  }
  const double roofDensity = roof / p.summary.roofArea1, facadeDensity = facade / p.summary.facadeArea1;
  std::printf("  roofs %.2f points/m2 (plan), facades %.3f points/m2\n", roofDensity, facadeDensity);
  CHECK(facade > 100);
  CHECK(facadeDensity < 0.3 * roofDensity);
  CHECK(std::fabs(roofDensity / CitySimOptions().density1 - 1) < 0.2);
}

TEST_CASE("pulses reach the ground under crowns, but less often than in the open") {
  const SimulatedPair& p = defaultPair();
  const PointCloud& c = p.epoch1;
  const Grid g(2.0, CitySimOptions().size);
  std::vector<int> ground(g.n * g.n, 0), crown(g.n * g.n, 0), other(g.n * g.n, 0);
  const float* xyz = c.positions();
  const auto* surface = channel<std::uint8_t>(c, "sim_surface");
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int k = g.index(xyz[3 * i], xyz[3 * i + 1]);
    (surface[i] == 0 ? ground : surface[i] == 3 ? crown : other)[k]++;
  }
  // Cells well inside a crown (first returns of many pulses on it) against cells with ground only.
  double under = 0, underCells = 0, open = 0, openCells = 0;
  for (int k = 0; k < g.n * g.n; ++k) {
    if (other[k] > 0) continue;
    if (crown[k] >= 20) { under += ground[k]; underCells += 1; }
    if (crown[k] == 0) { open += ground[k]; openCells += 1; }
  }
  REQUIRE(underCells > 50);
  const double ratio = (under / underCells) / (open / openCells);
  std::printf("  ground under crowns: %.0f%% of the open-ground density\n", 100 * ratio);
  CHECK(under > 0);
  CHECK(ratio > 0.03);
  CHECK(ratio < 0.7);
}

TEST_CASE("change labels sit where they should: new buildings stand, demolitions lie on the ground") {
  const SimulatedPair& p = defaultPair();
  const CitySimOptions o;
  const Grid g(4.0, o.size);
  const std::vector<double> dtm = groundModel(p.epoch1, g);  // epoch-1 ground, holes filled
  const PointCloud& c = p.epoch2;
  const float* xyz = c.positions();
  const auto* label = channel<std::int32_t>(c, attr::ChangeLabel);
  const auto* cls = channel<std::uint8_t>(c, attr::Classification);
  std::vector<std::vector<double>> height(7);
  std::vector<std::size_t> wrongClass(7, 0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int l = label[i];
    height[l].push_back(xyz[3 * i + 2] - dtm[g.index(xyz[3 * i], xyz[3 * i + 1])]);
    const bool ok = l == 0 || (l == 1 && cls[i] == 6) || ((l == 2 || l == 5) && cls[i] == 2) ||
                    (l == 3 && (cls[i] == 4 || cls[i] == 5)) || (l == 4 && cls[i] == 5) || (l == 6 && cls[i] == 1);
    wrongClass[l] += !ok;
  }
  for (int l = 1; l <= 6; ++l) {
    CHECK_EQ(wrongClass[l], std::size_t(0));
    REQUIRE(!height[l].empty());
  }
  auto share = [](const std::vector<double>& v, double lo, double hi) {
    return double(std::count_if(v.begin(), v.end(), [&](double h) { return h >= lo && h <= hi; })) / v.size();
  };
  std::printf("  median height above ground: new building %.1f m, new vegetation %.1f m, growth %.1f m, "
              "mobile %.1f m\n", median(height[1]), median(height[3]), median(height[4]), median(height[6]));
  CHECK(median(height[1]) > 3);
  CHECK(share(height[1], 0.5, 100) > 0.9);
  CHECK(share(height[2], -1.0, 1.0) > 0.95);  // demolition: on the ground of the old footprint
  CHECK(share(height[5], -1.0, 1.0) > 0.95);  // missing vegetation: on the ground too
  CHECK(median(height[3]) > 1.0);
  CHECK(share(height[4], 2.0, 100) > 0.95);   // growth: the grown crown, high up
  CHECK(share(height[6], -0.5, 2.6) > 0.95);  // cars
  CHECK(median(height[6]) > 0.8);
}

TEST_CASE("scaling: the point count follows the tile area") {
  CitySimOptions o;
  o.size = 400;
  o.density1 = o.density2 = 1.0;
  const SimulatedPair p = simulateCityPair(o);
  const double perPulse = double(p.epoch1.size()) / (o.size * o.size * o.density1);
  CHECK(perPulse > 1.0);
  CHECK(perPulse < 1.4);
  CHECK(labelCounts(p.epoch2)[6] > 0);
}

TEST_CASE("options out of range are refused with the option's name; cancel stops") {
  CitySimOptions o;
  o.size = -5;
  CHECK_THROWS_WITH(simulateCityPair(o), "size");
  o = CitySimOptions();
  o.density2 = 0;
  CHECK_THROWS_WITH(simulateCityPair(o), "density2");
  o = CitySimOptions();
  o.noise1 = std::nan("");
  CHECK_THROWS_WITH(simulateCityPair(o), "noise1");
  o = CitySimOptions();
  o.size = 4000;
  o.density1 = 100;
  CHECK_THROWS_WITH(simulateCityPair(o), "M points");

  struct CancelLate : Progress {  // reports come from worker threads
    std::atomic<double> last{0};
    void report(double f, const std::string&) override { last = f; }
    bool cancelRequested() const override { return last > 0.3; }
  } cancel;
  CHECK_THROWS_WITH(simulateCityPair(CitySimOptions(), cancel), "cancelled");
}
