// The digital terrain model of one cloud, for the normalised-height feature f8 = z − DTM(x, y)
// (reference-method.md §5.2): ground points from SMRF, a raster of the MINIMUM ground z per cell
// over the whole cloud's bounding box, empty cells interpolated inside the convex hull of the
// filled cells and set to the minimum cell value outside it, and the reference's lookup.
//
// Grid, as the reference: Xsize = ceil((Xmax − Xmin)/cell), Ysize likewise (at least 1 here, the
// reference would fail on a zero extent); a ground point goes to column floor((x − Xmin)/cell)
// and row-from-bottom floor((y − Ymin)/cell), points beyond the last column/row are dropped;
// rows are stored from the TOP (row j = Ysize − 1 − cy). Lookup: col = min(round((x − Xmin)/cell),
// Xsize − 1), row = min(round((Ymax − y)/cell), Ysize − 1), rounding half to even (Python round).
// That lookup is offset by up to one cell from the rasterisation — replicated on purpose.
//
// Deviation: the reference interpolates empty cells linearly on a Delaunay triangulation of the
// filled cells; here an empty cell inside the hull gets the inverse-distance-squared mean of its
// 8 nearest filled cells (cell-index distances). Both agree on filled cells and on the
// outside-the-hull rule; inside large gaps (under buildings) IDW is smoother but does not
// reproduce a tilted plane exactly. A cloud without any ground point gets a flat DTM at its
// minimum z (the reference would fail).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/progress.h"
#include "geometry/smrf.h"

namespace dc3dcd {

// The float bounds of a cloud's points, where its raster lies.
struct DtmExtent {
  double lo[3] = {0, 0, 0};  // min x, y, z
  double hi[2] = {0, 0};     // max x, y
};

class DtmRaster {
 public:
  // `ground[i]` != 0 marks the ground points of `xyz` (interleaved float, one cloud).
  DtmRaster(const float* xyz, std::size_t count, const std::uint8_t* ground, double cell = 1.0);
  // The same raster from a cloud streamed rather than held: its extent, then each ground point
  // through addGround, then finish() once.
  DtmRaster(const DtmExtent& extent, double cell = 1.0);
  void addGround(float x, float y, float z);
  void finish();

  int cols() const { return cols_; }
  int rows() const { return rows_; }
  double cell() const { return cell_; }
  // Cell value, row counted from the top.
  double at(int row, int col) const { return values_[std::size_t(row) * cols_ + col]; }
  // True when the cell had ground points (before interpolation).
  bool measured(int row, int col) const { return measured_[std::size_t(row) * cols_ + col] != 0; }
  // The reference's lookup (rounded index, clamped to the raster).
  double heightAt(double x, double y) const;

 private:
  int cols_ = 1, rows_ = 1;
  double cell_ = 1, xMin_ = 0, yMin_ = 0, yMax_ = 0, lowest_ = 0;
  std::vector<double> values_;
  std::vector<std::uint8_t> measured_;
};

struct DtmOptions {
  double cell = 1.0;  // raster step, m
  SmrfOptions smrf;   // the reference's ground filter parameters by default
};

// SMRF ground + raster of one cloud; `groundOut` (if given) receives the SMRF ground flags.
DtmRaster buildDtm(const float* xyz, std::size_t count, const DtmOptions& options = {},
                   Progress& progress = noProgress(), std::vector<std::uint8_t>* groundOut = nullptr);

// z − DTM(x, y) for every point of `xyz` (the points the raster was built from, or others).
std::vector<float> heightsAboveDtm(const DtmRaster& dtm, const float* xyz, std::size_t count);

}  // namespace dc3dcd
