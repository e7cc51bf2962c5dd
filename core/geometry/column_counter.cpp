#include "geometry/column_counter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dc3dcd {

namespace {
// Relative safety margin on r² for the cell-level shortcuts (float distances are accurate to
// ~1e-7 relative; anything within the margin is tested point by point).
constexpr double kMargin = 1e-5;
}  // namespace

ColumnCounter::ColumnCounter(const float* xyz, std::size_t count, float radius) {
  if (count == 0) {
    start_.assign(1, 0);
    return;
  }
  float lo[2] = {xyz[0], xyz[1]}, hi[2] = {xyz[0], xyz[1]};
  for (std::size_t i = 0; i < count; ++i)
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], xyz[3 * i + d]);
      hi[d] = std::max(hi[d], xyz[3 * i + d]);
    }
  x0_ = lo[0];
  y0_ = lo[1];
  // r/6: a query covers ~13 × 13 cells, of which the inner ~100 are counted wholesale and the
  // boundary ring (~30 % of the points) point by point. Coarser for sparse, wide clouds so the
  // grid never has many more cells than points.
  cell_ = radius > 0 && std::isfinite(radius) ? radius / 6.0f : 1.0f;
  const double maxCells = std::max<double>(4.0 * double(count), 65536.0);
  for (;;) {
    nx_ = long(std::floor((double(hi[0]) - x0_) / cell_)) + 1;
    ny_ = long(std::floor((double(hi[1]) - y0_) / cell_)) + 1;
    if (double(nx_) * double(ny_) <= maxCells) break;
    cell_ *= 2;
  }
  std::vector<std::uint32_t> cellIndex(count);
  start_.assign(std::size_t(nx_ * ny_) + 1, 0);
  for (std::size_t i = 0; i < count; ++i) {
    cellIndex[i] = std::uint32_t(cellOf(xyz[3 * i], xyz[3 * i + 1]));
    ++start_[cellIndex[i] + 1];
  }
  std::partial_sum(start_.begin(), start_.end(), start_.begin());
  std::vector<std::uint32_t> order(count);
  {
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < count; ++i) order[fill[cellIndex[i]]++] = std::uint32_t(i);
  }
  for (std::size_t c = 0; c + 1 < start_.size(); ++c)
    std::sort(order.begin() + start_[c], order.begin() + start_[c + 1],
              [&](std::uint32_t a, std::uint32_t b) { return xyz[3 * a + 2] < xyz[3 * b + 2]; });
  x_.resize(count);
  y_.resize(count);
  z_.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    x_[k] = xyz[3 * std::size_t(order[k])];
    y_[k] = xyz[3 * std::size_t(order[k]) + 1];
    z_[k] = xyz[3 * std::size_t(order[k]) + 2];
  }
}

std::size_t ColumnCounter::cellOf(float x, float y) const {
  const long cx = std::clamp(long(std::floor((double(x) - x0_) / cell_)), 0L, std::max(nx_ - 1, 0L));
  const long cy = std::clamp(long(std::floor((double(y) - y0_) / cell_)), 0L, std::max(ny_ - 1, 0L));
  return std::size_t(cy * nx_ + cx);
}

ColumnCounter::Counts ColumnCounter::count(const float* q, float radius) const {
  Counts n;
  if (z_.empty() || !(radius >= 0)) return n;
  const float qx = q[0], qy = q[1], qz = q[2];
  const float r2 = radius * radius;
  const double r2d = double(r2);
  const long cxa = std::max(0L, long(std::floor((double(qx) - radius - x0_) / cell_)));
  const long cxb = std::min(nx_ - 1, long(std::floor((double(qx) + radius - x0_) / cell_)));
  const long cya = std::max(0L, long(std::floor((double(qy) - radius - y0_) / cell_)));
  const long cyb = std::min(ny_ - 1, long(std::floor((double(qy) + radius - y0_) / cell_)));
  // The exact per-point test, in the k-d tree's float arithmetic.
  auto testRange = [&](std::uint32_t a, std::uint32_t b, bool countCylinder) {
    for (std::uint32_t k = a; k < b; ++k) {
      const float dx = x_[k] - qx, dy = y_[k] - qy, dz = z_[k] - qz;
      const float p2 = dx * dx + dy * dy;
      if (countCylinder) n.cylinder += p2 <= r2;
      n.ball += p2 + dz * dz <= r2;
    }
  };
  for (long cy = cya; cy <= cyb; ++cy) {
    const double ry0 = double(y0_) + double(cy) * cell_, ry1 = ry0 + cell_;
    const double dyMin = std::max({0.0, ry0 - qy, double(qy) - ry1});
    const double dyMax = std::max(std::fabs(qy - ry0), std::fabs(qy - ry1));
    for (long cx = cxa; cx <= cxb; ++cx) {
      const std::size_t c = std::size_t(cy * nx_ + cx);
      const std::uint32_t a = start_[c], b = start_[c + 1];
      if (a == b) continue;
      const double rx0 = double(x0_) + double(cx) * cell_, rx1 = rx0 + cell_;
      const double dxMin = std::max({0.0, rx0 - qx, double(qx) - rx1});
      const double dxMax = std::max(std::fabs(qx - rx0), std::fabs(qx - rx1));
      const double dMin2 = dxMin * dxMin + dyMin * dyMin, dMax2 = dxMax * dxMax + dyMax * dyMax;
      if (dMin2 > r2d * (1 + kMargin)) continue;
      if (dMax2 > r2d * (1 - kMargin)) {  // the circle crosses the cell
        testRange(a, b, true);
        continue;
      }
      n.cylinder += b - a;
      // Ball: |dz| ≤ hIn is certainly inside, |dz| > hOut certainly outside (z sorted).
      const double hOut = std::sqrt(r2d * (1 + kMargin) - dMin2);
      const double in2 = r2d * (1 - kMargin) - dMax2;
      const float* z = z_.data();
      const std::uint32_t lo = std::uint32_t(std::lower_bound(z + a, z + b, float(qz - hOut) - 1e-6f * std::fabs(qz)) - z);
      const std::uint32_t hi = std::uint32_t(std::upper_bound(z + lo, z + b, float(qz + hOut) + 1e-6f * std::fabs(qz)) - z);
      if (in2 <= 0) {
        testRange(lo, hi, false);
        continue;
      }
      const double hIn = std::sqrt(in2);
      // Inner bounds shrunk by one float step so that rounding of qz ± hIn never includes a
      // point that is not certainly inside.
      const float zInLo = std::nextafter(float(qz - hIn), std::numeric_limits<float>::infinity());
      const float zInHi = std::nextafter(float(qz + hIn), -std::numeric_limits<float>::infinity());
      if (!(zInLo <= zInHi)) {
        testRange(lo, hi, false);
        continue;
      }
      const std::uint32_t inLo = std::uint32_t(std::lower_bound(z + lo, z + hi, zInLo) - z);
      const std::uint32_t inHi = std::uint32_t(std::upper_bound(z + inLo, z + hi, zInHi) - z);
      testRange(lo, inLo, false);
      n.ball += inHi - inLo;
      testRange(inHi, hi, false);
    }
  }
  return n;
}

}  // namespace dc3dcd
