// SMRF's surface built in strips of rows (smrfSurfaceInStrips, for streamed campaigns) against the
// whole raster's (smrfSurface): equal cell for cell on a minimum raster with a slope, buildings,
// scattered empty cells, empty rows and columns and a lake wider than the strips' halo.
#include <cmath>
#include <cstring>
#include <limits>

#include "common/rng.h"
#include "geometry/smrf.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

constexpr float kEmpty = std::numeric_limits<float>::quiet_NaN();

// A `cols` × `rows` minimum raster (1 m cells, NaN where no point fell).
std::vector<float> minimumRaster(int cols, int rows, Rng& rng) {
  struct Building {
    int c0, r0, c1, r1;
    float h;
  };
  // A 60 × 45 m block (its centre's 8 nearest ground cells lie ~20 rows away), small houses, one
  // building across a strip edge of most strip heights.
  const Building buildings[] = {{20, 40, 80, 85, 18}, {5, 150, 15, 160, 6}, {90, 10, 110, 30, 9},
                                {60, 128, 75, 140, 12}, {30, 250, 50, 262, 7}};
  std::vector<float> z(std::size_t(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float v = float(0.05 * c + 0.12 * r + std::sin(c / 9.0) * std::cos(r / 13.0) + 0.05 * uniform01(rng));
      for (const Building& b : buildings)
        if (c >= b.c0 && c < b.c1 && r >= b.r0 && r < b.r1) v += b.h;
      if (uniform01(rng) < 0.02) v += 3 + 5 * float(uniform01(rng));  // vegetation
      if (uniform01(rng) < 0.005) v -= 4;                              // low outliers
      const bool lake = r >= 170 && r < 235 && c >= 10;               // 65 rows without a point
      const bool emptyRow = r == 100 || r == 101, emptyCol = c == 33;
      if (lake || emptyRow || emptyCol || uniform01(rng) < 0.25) v = kEmpty;
      z[std::size_t(r) * cols + c] = v;
    }
  return z;
}

// Cells that differ between two rasters (NaN equal to NaN, bits otherwise).
std::size_t cellsDiffering(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return std::max(a.size(), b.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    n += !(std::isnan(a[i]) && std::isnan(b[i])) && std::memcmp(&a[i], &b[i], sizeof(double)) != 0;
  return n;
}

// The band accepts the float z that the surface's isGround accepts: at both ends, a float
// beyond each, and elsewhere.
void checkBandIsGround(const SmrfSurface& s) {
  const SmrfGroundBand band = smrfGroundBand(s);
  const float inf = std::numeric_limits<float>::infinity();
  std::size_t tested = 0, differ = 0, empty = 0;
  for (int r = 0; r < s.grid.rows; ++r)
    for (int c = 0; c < s.grid.cols; ++c) {
      const std::size_t i = std::size_t(r) * s.grid.cols + c;
      const float x = float(s.grid.minX + (c + 0.5) * s.grid.cell), y = float(s.grid.minY + (r + 0.5) * s.grid.cell);
      REQUIRE(s.grid.cellOf(x, y) == i);
      empty += band.lo[i] > band.hi[i];
      const float p = float(s.provisionalDem[i]), t = float(s.threshold[i]);
      for (const float z : {band.lo[i], band.hi[i], std::nextafter(band.lo[i], -inf), std::nextafter(band.hi[i], inf), p,
                            p - t, p + t, p + 0.5f * t, p - 3 * t}) {
        if (!std::isfinite(z)) continue;
        ++tested;
        differ += band.isGround(x, y, z) != s.isGround(x, y, z);
      }
    }
  CHECK(tested > 5 * s.grid.size());
  CHECK_EQ(differ, std::size_t(0));
  CHECK(empty < s.grid.size());
}

void checkStripsEqualWhole(const std::vector<float>& zMin, const SmrfGrid& grid, SmrfOptions o,
                           const std::vector<int>& stripRows) {
  const SmrfSurface whole = smrfSurface(grid, std::vector<double>(zMin.begin(), zMin.end()), o);
  for (const int rows : stripRows) {
    o.stripRows = rows;
    const SmrfSurface strips = smrfSurfaceInStrips(grid, zMin, o);
    CHECK_EQ(strips.grid.cols, grid.cols);
    CHECK_EQ(strips.grid.rows, grid.rows);
    CHECK_EQ(cellsDiffering(strips.provisionalDem, whole.provisionalDem), std::size_t(0));
    CHECK_EQ(cellsDiffering(strips.threshold, whole.threshold), std::size_t(0));
    const SmrfGroundBand band = smrfGroundBandInStrips(grid, zMin, o), wholeBand = smrfGroundBand(whole);
    CHECK(band.lo == wholeBand.lo && band.hi == wholeBand.hi);
  }
  checkBandIsGround(whole);
}

}  // namespace

TEST_CASE("SMRF in strips: the reference's 33 m window, strips from one row to more than the raster") {
  Rng rng(7);
  const int cols = 120, rows = 300;
  const std::vector<float> zMin = minimumRaster(cols, rows, rng);
  const SmrfGrid grid = smrfGrid(0, 0, cols - 0.5, rows - 0.5);
  REQUIRE(grid.cols == cols && grid.rows == rows);
  const SmrfOptions o;
  CHECK_EQ(smrfStripHalo(o), 132);
  // Strips smaller than the halo, about one halo, and one strip for all.
  checkStripsEqualWhole(zMin, grid, o, {1, 37, 131, 150, 400});
}

TEST_CASE("SMRF in strips: a 4 m window (a 16-row halo) leaves the lake and the block beyond the halo") {
  Rng rng(8);
  const int cols = 120, rows = 300;
  const std::vector<float> zMin = minimumRaster(cols, rows, rng);
  const SmrfGrid grid = smrfGrid(0, 0, cols - 0.5, rows - 0.5);
  SmrfOptions o;
  o.window = 4;
  CHECK_EQ(smrfStripHalo(o), 16);
  checkStripsEqualWhole(zMin, grid, o, {1, 3, 10, 16, 45, 299});
}

TEST_CASE("SMRF in strips: edge cases: one row, one column, no point but one, every cell an object") {
  const SmrfOptions o;
  // One row, one column.
  Rng rng(9);
  std::vector<float> line(500);
  for (std::size_t i = 0; i < line.size(); ++i) line[i] = i % 7 == 3 ? kEmpty : float(0.1 * i + uniform01(rng));
  for (const bool vertical : {false, true}) {
    const SmrfGrid g = vertical ? smrfGrid(0, 0, 0.5, 499.5) : smrfGrid(0, 0, 499.5, 0.5);
    REQUIRE(g.size() == line.size());
    checkStripsEqualWhole(line, g, o, {1, 64, 1000});
  }
  // A single filled cell in a large empty raster: every empty cell's neighbours are fewer than 8.
  const SmrfGrid g = smrfGrid(0, 0, 49.5, 399.5);
  std::vector<float> one(g.size(), kEmpty);
  one[std::size_t(200) * 50 + 25] = 4.0f;
  checkStripsEqualWhole(one, g, o, {1, 50});
  CHECK_THROWS_WITH(smrfSurfaceInStrips(g, std::vector<float>(10), o), "does not match");
}
