#include "geometry/dtm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/log.h"
#include "geometry/raster_fill.h"

namespace dc3dcd {

DtmRaster::DtmRaster(const DtmExtent& e, double cell) : cell_(cell) {
  const double* lo = e.lo;
  const double* hi = e.hi;
  if (!(cell > 0) || !std::isfinite(cell)) throw Error("DTM: cell size must be > 0");
  xMin_ = lo[0];
  yMin_ = lo[1];
  yMax_ = hi[1];
  lowest_ = lo[2];
  const double cols = std::max(1.0, std::ceil((hi[0] - lo[0]) / cell)), rows = std::max(1.0, std::ceil((hi[1] - lo[1]) / cell));
  if (cols * rows > 4e8) throw Error("DTM: the raster would have " + std::to_string(cols * rows) + " cells");
  cols_ = int(cols);
  rows_ = int(rows);
  values_.assign(std::size_t(cols_) * rows_, std::numeric_limits<double>::quiet_NaN());
  measured_.assign(values_.size(), 0);
}

void DtmRaster::addGround(float x, float y, float z) {
  const long cx = long(std::floor((double(x) - xMin_) / cell_));
  const long cy = long(std::floor((double(y) - yMin_) / cell_));
  if (cx >= cols_ || cy >= rows_) return;  // on the max edge: dropped, as the reference
  const std::size_t k = std::size_t(rows_ - 1 - cy) * cols_ + std::size_t(cx);
  if (!measured_[k] || double(z) < values_[k]) values_[k] = z;
  measured_[k] = 1;
}

void DtmRaster::finish() {
  if (fillEmptyCells(values_, measured_, cols_, rows_) == 0) {
    logWarning("DTM: no ground point found; using a flat terrain at the lowest point");
    std::fill(values_.begin(), values_.end(), lowest_);
  }
}

namespace {
DtmExtent extentOf(const float* xyz, std::size_t count) {
  DtmExtent e;
  if (count == 0) return e;
  e.lo[0] = e.hi[0] = xyz[0];
  e.lo[1] = e.hi[1] = xyz[1];
  e.lo[2] = xyz[2];
  for (std::size_t i = 0; i < count; ++i) {
    for (int d = 0; d < 2; ++d) {
      e.lo[d] = std::min(e.lo[d], double(xyz[3 * i + d]));
      e.hi[d] = std::max(e.hi[d], double(xyz[3 * i + d]));
    }
    e.lo[2] = std::min(e.lo[2], double(xyz[3 * i + 2]));
  }
  return e;
}
}  // namespace

DtmRaster::DtmRaster(const float* xyz, std::size_t count, const std::uint8_t* ground, double cell)
    : DtmRaster(extentOf(xyz, count), cell) {
  if (count == 0) {
    values_.assign(1, 0.0);
    measured_.assign(1, 0);
    return;
  }
  for (std::size_t i = 0; i < count; ++i)
    if (ground[i]) addGround(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  finish();
}

double DtmRaster::heightAt(double x, double y) const {
  // std::nearbyint rounds half to even in the default rounding mode, as Python's round().
  const double c = std::nearbyint((x - xMin_) / cell_), r = std::nearbyint((yMax_ - y) / cell_);
  const int col = int(std::clamp(c, 0.0, double(cols_ - 1)));
  const int row = int(std::clamp(r, 0.0, double(rows_ - 1)));
  return at(row, col);
}

DtmRaster buildDtm(const float* xyz, std::size_t count, const DtmOptions& options, Progress& progress,
                   std::vector<std::uint8_t>* groundOut) {
  SubProgress smrfProgress(progress, 0.0, 0.9);
  SmrfResult smrf = smrfGround(xyz, count, options.smrf, smrfProgress);
  DtmRaster dtm(xyz, count, smrf.ground.data(), options.cell);
  if (groundOut) *groundOut = std::move(smrf.ground);
  progress.report(1.0, "DTM: done");
  return dtm;
}

std::vector<float> heightsAboveDtm(const DtmRaster& dtm, const float* xyz, std::size_t count) {
  std::vector<float> out(count);
#pragma omp parallel for schedule(static) if (count > 20000)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(count); ++i)
    out[i] = float(double(xyz[3 * i + 2]) - dtm.heightAt(xyz[3 * i], xyz[3 * i + 1]));
  return out;
}

}  // namespace dc3dcd
