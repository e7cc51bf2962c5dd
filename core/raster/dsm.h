// Digital surface models of a pair of epochs, for the seed paper's 2-D baselines (DSM-Siamese and
// DSM-FC-EF, after Daudt et al. 2018 and Zhang et al. 2019) and for the user's GIS.
//
// The paper gives the resolution (0.5 m) and nothing else; the reference repository has no DSM
// code (reference-method.md §7). Our choices, the usual ones for a DSM:
// - one grid for both epochs: the union of their plan boxes, its edges on multiples of the
//   resolution (tiles of one survey rasterised separately then line up in a GIS), rows from the
//   top (north up, as a GeoTIFF stores them);
// - a cell holds the highest z of the points that fall in it (column floor((x − left)/res), row
//   floor((top − y)/res); a point on the right or bottom edge goes to the last column / row);
// - empty cells are filled as the f8 DTM fills its own (geometry/raster_fill.h): inverse-distance
//   mean of the 8 nearest filled cells inside their convex hull, the lowest filled cell outside.
//   Each epoch is filled from its own cells only, so a gap of one epoch never borrows heights of
//   the other; `measured` keeps which cells had points.
// Points with a non-finite coordinate have no cell: they are counted and left out.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "cloud/point_cloud.h"

namespace dc3dcd {

// A north-up grid in the clouds' absolute coordinates.
struct RasterGrid {
  double left = 0, top = 0, resolution = 0.5;
  int cols = 0, rows = 0;

  std::size_t cells() const { return std::size_t(cols) * std::size_t(rows); }
  // GDAL's geotransform: x = gt[0] + col·gt[1] + row·gt[2], y = gt[3] + col·gt[4] + row·gt[5]
  // at a cell's upper-left corner.
  std::array<double, 6> geoTransform() const { return {left, resolution, 0, top, 0, -resolution}; }
  // The cell of an absolute position, clamped into the grid; -1 for a non-finite one.
  std::int64_t cellOf(double x, double y) const;
};

// Covers `boxes` (min x, min y, max x, max y each) at `resolution`. Throws Error for a
// non-positive or non-finite resolution, an empty or non-finite box, or more than 4e8 cells.
RasterGrid rasterGridCovering(const std::vector<std::array<double, 4>>& boxes, double resolution);

struct Dsm {
  std::vector<double> height;          // cells row by row from the top
  std::vector<std::uint8_t> measured;  // 1 where the cell had points (before filling)
  std::size_t measuredCells = 0, skippedPoints = 0;
};

// The highest point per cell of `cloud` on `grid`, gaps filled. Throws Error for a cloud without
// any finite point (the message names `name`).
Dsm rasteriseHighest(const PointCloud& cloud, const RasterGrid& grid, const std::string& name);

struct DsmPair {
  RasterGrid grid;
  Dsm epoch1, epoch2;
};

DsmPair buildDsmPair(const EpochPair& pair, double resolution = 0.5);

// The cell of every point of `cloud` (clamped into the grid; -1 for a non-finite point): how a
// raster's prediction goes back to the points.
std::vector<std::int64_t> cellsOfPoints(const PointCloud& cloud, const RasterGrid& grid);

}  // namespace dc3dcd
