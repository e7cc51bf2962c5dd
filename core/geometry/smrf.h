// Ground filter: the Simple Morphological Filter (SMRF, Pingel, Clarke & McBride 2013, ISPRS J.
// 77: 21–30) as PDAL's `filters.smrf` runs it — the tool the reference uses for its DTM
// (reference-method.md §5.2, window 33, slope 0.15, threshold 0.5, cell 1.0, scalar 1.25).
//
// Steps (one cell grid from the points' planar bounding box, cell index = floor((p − min)/cell)):
//  1. ZImin: minimum z per cell; empty cells inpainted with the mean of the 8 nearest filled
//     cells (PDAL's "knnfill", one of the two inpaintings Pingel et al. found best; among cells
//     at the same distance the first in row-major order, where PDAL takes its tree's first).
//  2. Low outliers: the progressive filter on −ZImin with slope 5 and a one-cell window.
//  3. Objects: the progressive filter on ZImin — for radius 1 … ceil(window/cell) cells, open
//     the surface (erosion then dilation; the erosion is cumulative), flag cells where the last
//     surface minus the new opening exceeds slope × cell × radius.
//  4. ZIpro: ZImin with object and low cells removed, inpainted again (provisional DEM).
//  5. A point is ground when |z − ZIpro(cell)| ≤ threshold + scalar × slope of ZIpro at the cell
//     (slope = gradient magnitude of ZIpro/cell, central differences inside, one-sided at edges).
// Like PDAL, the structuring element is a diamond (iterated 4-neighbour erosion/dilation) rather
// than the paper's disk, and step 5 uses the cell's value rather than a spline interpolation.
// No return-number filtering: the reference passes X, Y, Z only, so all points are candidates.
// Net cutting (PDAL `cut`, default 0 = off) is not implemented.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/progress.h"

namespace dc3dcd {

struct SmrfOptions {
  double cell = 1.0;       // m
  double slope = 0.15;     // rise over run
  double window = 33.0;    // maximum window radius, m (PDAL's "window")
  double threshold = 0.5;  // m
  double scalar = 1.25;    // threshold increase per unit of slope
  // smrfSurfaceInStrips only: rows per strip (0: as many as make a window of about 4M cells).
  // The surface does not depend on it, its peak memory and time do.
  int stripRows = 0;
};

struct SmrfResult {
  std::vector<std::uint8_t> ground;  // 1 per ground point, 0 otherwise
  std::size_t groundCount = 0;
  // The provisional DEM ZIpro (row-major from the bottom row: index = row * cols + col, cell
  // (col, row) covers [minX + col·cell, +cell) × [minY + row·cell, +cell)).
  std::vector<double> provisionalDem;
  int cols = 0, rows = 0;
  double minX = 0, minY = 0;
};

// SMRF's raster of one cloud, from its planar float bounds: cell (col, row) covers
// [minX + col·cell, +cell) × [minY + row·cell, +cell), rows from the bottom, index row·cols + col.
struct SmrfGrid {
  int cols = 0, rows = 0;
  double minX = 0, minY = 0, cell = 1;
  std::size_t size() const { return std::size_t(cols) * std::size_t(rows); }
  std::size_t cellOf(float x, float y) const {
    const int c = std::min(cols - 1, int(std::floor((double(x) - minX) / cell)));
    const int r = std::min(rows - 1, int(std::floor((double(y) - minY) / cell)));
    return std::size_t(r) * std::size_t(cols) + std::size_t(c);
  }
};
// The grid of a cloud whose float x, y span [minX, maxX] × [minY, maxY]. Throws Error for bad
// options or a raster of more than 4e8 cells.
SmrfGrid smrfGrid(double minX, double minY, double maxX, double maxY, const SmrfOptions& options = {});

// Steps 1–5 but the points': the provisional DEM and each cell's ground threshold, from the
// minimum z per cell (NaN where the cell has no point). A cloud streamed rather than held (a
// campaign) gets its surface from the minimum raster alone, then tests its points one by one.
struct SmrfSurface {
  SmrfGrid grid;
  std::vector<double> provisionalDem, threshold;
  bool isGround(float x, float y, float z) const {
    const std::size_t c = grid.cellOf(x, y);
    return std::fabs(double(z) - provisionalDem[c]) <= threshold[c];  // NaN compares false: not ground
  }
};
SmrfSurface smrfSurface(const SmrfGrid& grid, std::vector<double> zMin, const SmrfOptions& options = {},
                        Progress& progress = noProgress());

// The same surface, cell for cell, built a band of rows at a time, for a campaign's raster (too
// large to filter whole: ~52 bytes per cell, bench_smrf_strips). Each strip of stripRows rows is
// filtered as a raster of its own with a halo of smrfStripHalo rows on either side, and keeps its
// own rows. The morphology looks flagReach = 2 × ceil(window / cell) rows away (66 at the
// reference's 33 m), the gradient one row, the two inpaintings as far as the 8 nearest filled
// cells of an empty cell lie (across a building, a lake: no bound). When a strip's inpainting
// could have looked past its halo (a row of the raster left out within that distance), the halo
// is doubled and the strip filtered again, until it could not (at worst the whole raster): the
// result is always smrfSurface's. Peak memory: the whole raster's minimum (4 bytes per cell, NaN
// where empty: the points' float z) and result (16), and one strip's window at ~55 bytes per
// cell (~230 MB by default).
SmrfSurface smrfSurfaceInStrips(const SmrfGrid& grid, const std::vector<float>& zMin, const SmrfOptions& options = {},
                                Progress& progress = noProgress());
// The ground test of a surface in 8 bytes a cell instead of 16: per cell the interval of float z
// that SmrfSurface::isGround accepts (empty, lo > hi, where it accepts none), the same answer for
// every float z. InStrips: straight from the strips, the double surface never held whole (a
// campaign's second pass tests its points against it: 8 bytes per m²).
struct SmrfGroundBand {
  SmrfGrid grid;
  std::vector<float> lo, hi;
  bool isGround(float x, float y, float z) const {
    const std::size_t c = grid.cellOf(x, y);
    return lo[c] <= z && z <= hi[c];
  }
};
SmrfGroundBand smrfGroundBand(const SmrfSurface& surface);
SmrfGroundBand smrfGroundBandInStrips(const SmrfGrid& grid, const std::vector<float>& zMin,
                                      const SmrfOptions& options = {}, Progress& progress = noProgress());
// The halo a strip starts with (2 × flagReach), and the rows per strip (options.stripRows, or
// those making a window of ~4M cells with that halo, at least one halo).
int smrfStripHalo(const SmrfOptions& options);
int smrfStripRows(const SmrfGrid& grid, const SmrfOptions& options);

// `xyz`: interleaved float coordinates of one cloud. Throws Error for bad options; an empty
// cloud gives an empty result. Multi-threaded; checks `progress` for cancellation.
SmrfResult smrfGround(const float* xyz, std::size_t count, const SmrfOptions& options = {},
                      Progress& progress = noProgress());

}  // namespace dc3dcd
