// SMRF ground filter and DTM raster on a synthetic terrain with boxes (buildings) and trees.
#include <cmath>

#include "common/rng.h"
#include "geometry/dtm.h"
#include "geometry/smrf.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
double terrain(double x, double y) { return 0.04 * x + 0.02 * y + 0.8 * std::sin(x / 25.0) * std::cos(y / 30.0); }

struct Box {
  double x0, y0, x1, y1, h;
  bool contains(double x, double y, double margin = 0) const {
    return x >= x0 - margin && x <= x1 + margin && y >= y0 - margin && y <= y1 + margin;
  }
};

struct Scene {
  std::vector<float> xyz;
  std::vector<int> kind;  // 0 ground, 1 roof, 2 tree
  std::vector<Box> boxes{{20, 20, 45, 40, 9}, {70, 15, 85, 45, 12}, {30, 70, 40, 78, 6}};
};

Scene makeScene(Rng& rng) {
  Scene s;
  for (int i = 0; i < 50000; ++i) {  // ~4.3 points / m² over 108 × 108 m
    const double x = 108 * uniform01(rng) - 4, y = 108 * uniform01(rng) - 4;
    double z = terrain(x, y) + 0.03 * standardNormal(rng);
    int kind = 0;
    for (const Box& b : s.boxes)
      if (b.contains(x, y)) z = terrain((b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2) + b.h, kind = 1;
    // A few trees: points at random heights inside small crowns.
    if (kind == 0 && std::hypot(x - 60, y - 80) < 4 && uniform01(rng) < 0.7) z += 3 + 6 * uniform01(rng), kind = 2;
    s.xyz.insert(s.xyz.end(), {float(x), float(y), float(z)});
    s.kind.push_back(kind);
  }
  return s;
}
}  // namespace

TEST_CASE("SMRF: ground away from boxes is ground, roofs and crowns are not") {
  Rng rng(41);
  const Scene s = makeScene(rng);
  const SmrfResult r = smrfGround(s.xyz.data(), s.kind.size());
  std::size_t groundFar = 0, groundFarTotal = 0, roofGround = 0, roofs = 0, treeGround = 0, trees = 0;
  for (std::size_t i = 0; i < s.kind.size(); ++i) {
    const double x = s.xyz[3 * i], y = s.xyz[3 * i + 1];
    bool nearBox = false;
    for (const Box& b : s.boxes) nearBox |= b.contains(x, y, 2.0);
    if (s.kind[i] == 0 && !nearBox && std::hypot(x - 60, y - 80) > 6) {
      ++groundFarTotal;
      groundFar += r.ground[i];
    }
    if (s.kind[i] == 1) roofs += 1, roofGround += r.ground[i];
    if (s.kind[i] == 2) trees += 1, treeGround += r.ground[i];
  }
  CHECK(double(groundFar) / double(groundFarTotal) > 0.97);
  CHECK_EQ(roofGround, std::size_t(0));
  CHECK(double(treeGround) / double(trees) < 0.02);
  CHECK_EQ(r.groundCount, std::size_t(std::count(r.ground.begin(), r.ground.end(), 1)));
  CHECK_THROWS_WITH(smrfGround(s.xyz.data(), 10, SmrfOptions{0.0}), "cell");
}

TEST_CASE("DTM recovers the terrain away from boxes and interpolates under them") {
  Rng rng(42);
  const Scene s = makeScene(rng);
  std::vector<std::uint8_t> ground;
  const DtmRaster dtm = buildDtm(s.xyz.data(), s.kind.size(), {}, noProgress(), &ground);
  CHECK_EQ(ground.size(), s.kind.size());
  double worstFar = 0, worstUnder = 0;
  for (int t = 0; t < 3000; ++t) {
    const double x = 2 + 96 * uniform01(rng), y = 2 + 96 * uniform01(rng);
    bool near = false, under = false;
    for (const Box& b : s.boxes) near |= b.contains(x, y, 2.0), under |= b.contains(x, y);
    // The reference's lookup is offset by up to one cell: compare with the terrain anywhere in
    // the neighbouring cells (slope ≤ ~0.08 here, so that is a few cm).
    const double err = std::fabs(dtm.heightAt(x, y) - terrain(x, y));
    if (!near && std::hypot(x - 60, y - 80) > 6) worstFar = std::max(worstFar, err);
    if (under) worstUnder = std::max(worstUnder, err);
  }
  CHECK(worstFar < 0.3);
  CHECK(worstUnder < 1.0);  // IDW across a 25-30 m footprint on a curved terrain (~0.5 m seen)
  const std::vector<float> h = heightsAboveDtm(dtm, s.xyz.data(), s.kind.size());
  for (std::size_t i = 0; i < s.kind.size(); i += 97)
    if (s.kind[i] == 1) CHECK(h[i] > 4.0);
}

TEST_CASE("DTM raster: grid size, minimum per cell, rows from the top, rounded lookup, hull fill") {
  // Points on a 4 × 3 m box: Xsize = ceil(4) = 4, Ysize = ceil(3) = 3.
  const std::vector<float> xyz = {
      0.2f, 0.2f, 5.0f,  // cell (0, cy 0) -> row 2
      0.7f, 0.4f, 4.0f,  // same cell: minimum 4
      3.5f, 2.5f, 9.0f,  // cell (3, cy 2) -> row 0
      4.0f, 3.0f, 1.0f,  // on the max edge: dropped (cx = 4 >= Xsize)
      0.0f, 2.9f, 7.0f,  // cell (0, cy 2) -> row 0
      2.5f, 0.1f, 6.0f,  // not ground
  };
  const std::uint8_t ground[] = {1, 1, 1, 1, 1, 0};
  const DtmRaster d(xyz.data(), 6, ground, 1.0);
  REQUIRE(d.cols() == 4 && d.rows() == 3);
  CHECK(d.measured(2, 0));
  CHECK_EQ(d.at(2, 0), 4.0);
  CHECK(d.measured(0, 3));
  CHECK_EQ(d.at(0, 3), 9.0);
  CHECK_EQ(d.at(0, 0), 7.0);
  CHECK(!d.measured(2, 3));
  // Hull of (0,2), (3,0), (0,0) [col,row]: cell (col 3,row 2) is outside -> minimum value 4.
  CHECK_EQ(d.at(2, 3), 4.0);
  // (col 1, row 1) is inside: interpolated between the filled cells.
  CHECK(d.at(1, 1) > 4.0 && d.at(1, 1) < 9.0);
  // Lookup: col = round(x − Xmin), row = round(Ymax − y), half to even, clamped.
  CHECK_EQ(d.heightAt(0.4, 3.0), d.at(0, 0));
  CHECK_EQ(d.heightAt(0.5, 3.0), d.at(0, 0));  // round(0.5) = 0
  CHECK_EQ(d.heightAt(1.5, 3.0), d.at(0, 2));  // round(1.5) = 2
  CHECK_EQ(d.heightAt(100, -100), d.at(2, 3));
  // No ground at all: flat at the minimum z.
  const std::uint8_t none[] = {0, 0, 0, 0, 0, 0};
  const DtmRaster flat(xyz.data(), 6, none, 1.0);
  CHECK_EQ(flat.heightAt(1, 1), 1.0);
}
