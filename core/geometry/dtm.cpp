#include "geometry/dtm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/log.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {

struct Cell {
  long c, r;
  bool operator<(const Cell& o) const { return c < o.c || (c == o.c && r < o.r); }
  bool operator==(const Cell& o) const { return c == o.c && r == o.r; }
};

long cross(const Cell& o, const Cell& a, const Cell& b) {
  return (a.c - o.c) * (b.r - o.r) - (a.r - o.r) * (b.c - o.c);
}

// Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped.
std::vector<Cell> convexHull(std::vector<Cell> p) {
  std::sort(p.begin(), p.end());
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Cell> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// The columns [first, last] of row `r` inside the hull (first > last when none).
std::pair<long, long> hullSpan(const std::vector<Cell>& hull, long r) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const std::size_t n = hull.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Cell& a = hull[i];
    const Cell& b = hull[(i + 1) % n];
    if (r < std::min(a.r, b.r) || r > std::max(a.r, b.r)) continue;
    if (a.r == b.r) {
      lo = std::min({lo, double(a.c), double(b.c)});
      hi = std::max({hi, double(a.c), double(b.c)});
      continue;
    }
    const double x = double(a.c) + double(r - a.r) * double(b.c - a.c) / double(b.r - a.r);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  if (!(lo <= hi)) return {1, 0};
  return {long(std::ceil(lo - 1e-9)), long(std::floor(hi + 1e-9))};
}

}  // namespace

DtmRaster::DtmRaster(const float* xyz, std::size_t count, const std::uint8_t* ground, double cell) : cell_(cell) {
  if (!(cell > 0) || !std::isfinite(cell)) throw Error("DTM: cell size must be > 0");
  if (count == 0) {
    values_.assign(1, 0.0);
    measured_.assign(1, 0);
    return;
  }
  double lo[3] = {xyz[0], xyz[1], xyz[2]}, hi[2] = {xyz[0], xyz[1]};
  for (std::size_t i = 0; i < count; ++i) {
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], double(xyz[3 * i + d]));
      hi[d] = std::max(hi[d], double(xyz[3 * i + d]));
    }
    lo[2] = std::min(lo[2], double(xyz[3 * i + 2]));
  }
  xMin_ = lo[0];
  yMin_ = lo[1];
  yMax_ = hi[1];
  const double cols = std::max(1.0, std::ceil((hi[0] - lo[0]) / cell)), rows = std::max(1.0, std::ceil((hi[1] - lo[1]) / cell));
  if (cols * rows > 4e8) throw Error("DTM: the raster would have " + std::to_string(cols * rows) + " cells");
  cols_ = int(cols);
  rows_ = int(rows);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  values_.assign(std::size_t(cols_) * rows_, nan);
  measured_.assign(values_.size(), 0);
  for (std::size_t i = 0; i < count; ++i) {
    if (!ground[i]) continue;
    const long cx = long(std::floor((double(xyz[3 * i]) - xMin_) / cell));
    const long cy = long(std::floor((double(xyz[3 * i + 1]) - yMin_) / cell));
    if (cx >= cols_ || cy >= rows_) continue;  // on the max edge: dropped, as the reference
    const std::size_t k = std::size_t(rows_ - 1 - cy) * cols_ + std::size_t(cx);
    const double z = xyz[3 * i + 2];
    if (!measured_[k] || z < values_[k]) values_[k] = z;
    measured_[k] = 1;
  }
  std::vector<Cell> filled;
  std::vector<float> centres;
  std::vector<double> filledValues;
  double minValue = std::numeric_limits<double>::infinity();
  for (long r = 0; r < rows_; ++r)
    for (long c = 0; c < cols_; ++c) {
      const std::size_t k = std::size_t(r) * cols_ + std::size_t(c);
      if (!measured_[k]) continue;
      filled.push_back({c, r});
      centres.insert(centres.end(), {float(c), float(r), 0.0f});
      filledValues.push_back(values_[k]);
      minValue = std::min(minValue, values_[k]);
    }
  if (filled.empty()) {
    logWarning("DTM: no ground point found; using a flat terrain at the lowest point");
    std::fill(values_.begin(), values_.end(), lo[2]);
    return;
  }
  if (filled.size() == values_.size()) return;
  const std::vector<Cell> hull = convexHull(filled);
  const KdTree tree(centres.data(), filledValues.size(), 2);
#pragma omp parallel for schedule(dynamic, 8) if (values_.size() > 20000)
  for (long r = 0; r < rows_; ++r) {
    const auto [first, last] = hullSpan(hull, r);
    std::uint32_t idx[8];
    float dist[8];
    for (long c = 0; c < cols_; ++c) {
      double& v = values_[std::size_t(r) * cols_ + std::size_t(c)];
      if (!std::isnan(v)) continue;
      if (c < first || c > last) {
        v = minValue;
        continue;
      }
      const float q[3] = {float(c), float(r), 0.0f};
      const std::size_t k = tree.knn(q, 8, idx, dist);
      double sw = 0, sz = 0;
      for (std::size_t j = 0; j < k; ++j) {
        const double w = 1.0 / std::max(double(dist[j]), 1e-12);
        sw += w;
        sz += w * filledValues[idx[j]];
      }
      v = sz / sw;
    }
  }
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
