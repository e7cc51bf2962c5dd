#include "raster/dsm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "geometry/raster_fill.h"

namespace dc3dcd {

namespace {

// Cell edges on multiples of the resolution; a small tolerance keeps a coordinate that is a
// multiple already (in decimal) from gaining a whole column to rounding.
double floorTo(double v, double step) { return std::floor(v / step + 1e-9) * step; }
double ceilTo(double v, double step) { return std::ceil(v / step - 1e-9) * step; }

std::array<double, 4> planBox(const PointCloud& cloud) {
  const double inf = std::numeric_limits<double>::infinity();
  std::array<double, 4> b{inf, inf, -inf, -inf};
  const Eigen::Vector3d& o = cloud.origin();
  const float* p = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double x = o.x() + double(p[3 * i]), y = o.y() + double(p[3 * i + 1]);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(p[3 * i + 2])) continue;
    b = {std::min(b[0], x), std::min(b[1], y), std::max(b[2], x), std::max(b[3], y)};
  }
  return b;
}

}  // namespace

std::int64_t RasterGrid::cellOf(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return -1;
  const double c = std::floor((x - left) / resolution), r = std::floor((top - y) / resolution);
  const long col = long(std::clamp(c, 0.0, double(cols - 1))), row = long(std::clamp(r, 0.0, double(rows - 1)));
  return std::int64_t(row) * cols + col;
}

RasterGrid rasterGridCovering(const std::vector<std::array<double, 4>>& boxes, double resolution) {
  if (!(resolution > 0) || !std::isfinite(resolution))
    throw Error("DSM: the resolution must be a positive number of metres (got " + std::to_string(resolution) + ")");
  const double inf = std::numeric_limits<double>::infinity();
  double x0 = inf, y0 = inf, x1 = -inf, y1 = -inf;
  for (const auto& b : boxes) {
    x0 = std::min(x0, b[0]);
    y0 = std::min(y0, b[1]);
    x1 = std::max(x1, b[2]);
    y1 = std::max(y1, b[3]);
  }
  if (!(x0 <= x1 && y0 <= y1) || !std::isfinite(x0 + y0 + x1 + y1)) throw Error("DSM: no finite point to rasterise");
  RasterGrid g;
  g.resolution = resolution;
  g.left = floorTo(x0, resolution);
  g.top = ceilTo(y1, resolution);
  const double cols = std::max(1.0, std::ceil((ceilTo(x1, resolution) - g.left) / resolution - 1e-9));
  const double rows = std::max(1.0, std::ceil((g.top - floorTo(y0, resolution)) / resolution - 1e-9));
  // A point on the far edge has its own cell only when the box is a whole number of cells wide:
  // cellOf clamps it into the last one.
  if (cols * rows > 4e8)
    throw Error("DSM: a " + std::to_string(long(cols)) + " x " + std::to_string(long(rows)) + " raster at " +
                std::to_string(resolution) + " m is too large: give a coarser --resolution");
  g.cols = int(cols);
  g.rows = int(rows);
  return g;
}

Dsm rasteriseHighest(const PointCloud& cloud, const RasterGrid& grid, const std::string& name) {
  Dsm d;
  d.height.assign(grid.cells(), std::numeric_limits<double>::quiet_NaN());
  d.measured.assign(grid.cells(), 0);
  const Eigen::Vector3d& o = cloud.origin();
  const float* p = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double z = o.z() + double(p[3 * i + 2]);
    const std::int64_t k = std::isfinite(z) ? grid.cellOf(o.x() + double(p[3 * i]), o.y() + double(p[3 * i + 1])) : -1;
    if (k < 0) {
      ++d.skippedPoints;
      continue;
    }
    if (!d.measured[std::size_t(k)] || z > d.height[std::size_t(k)]) d.height[std::size_t(k)] = z;
    d.measured[std::size_t(k)] = 1;
  }
  d.measuredCells = fillEmptyCells(d.height, d.measured, grid.cols, grid.rows);
  if (d.measuredCells == 0) throw Error(name + ": no point with finite coordinates to build a DSM from");
  return d;
}

DsmPair buildDsmPair(const EpochPair& pair, double resolution) {
  DsmPair d;
  d.grid = rasterGridCovering({planBox(pair.epoch1()), planBox(pair.epoch2())}, resolution);
  d.epoch1 = rasteriseHighest(pair.epoch1(), d.grid, pair.name1());
  d.epoch2 = rasteriseHighest(pair.epoch2(), d.grid, pair.name2());
  return d;
}

std::vector<std::int64_t> cellsOfPoints(const PointCloud& cloud, const RasterGrid& grid) {
  std::vector<std::int64_t> cell(cloud.size());
  const Eigen::Vector3d& o = cloud.origin();
  const float* p = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i)
    cell[i] = grid.cellOf(o.x() + double(p[3 * i]), o.y() + double(p[3 * i + 1]));
  return cell;
}

}  // namespace dc3dcd
