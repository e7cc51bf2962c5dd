#include "geometry/column_counter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "geometry/planar_grid.h"

namespace dc3dcd {

namespace {
// Relative safety margin on r² for the cell-level shortcuts (float distances are accurate to
// ~1e-7 relative; anything within the margin is tested point by point).
constexpr double kMargin = 1e-5;

}  // namespace

ColumnCounter::ColumnCounter(const float* xyz, std::size_t count, float radius) {
  // r/2, measured best on an ALS-like scene at 10 points/m² (r/2: 0.5 µs per query, r/6: 1.8 µs,
  // r/1: 0.6 µs): with vectorised scans over merged runs, touching ~1.3× the counted points
  // costs less than visiting many small cells. Coarser for sparse, wide clouds (PlanarCells).
  PlanarCells cells = PlanarCells::bucket(xyz, count, radius > 0 && std::isfinite(radius) ? radius / 2.0f : 1.0f);
  x0_ = cells.x0;
  y0_ = cells.y0;
  cell_ = cells.cell;
  nx_ = cells.nx;
  ny_ = cells.ny;
  std::vector<std::uint32_t>& order = cells.order;
  start_ = std::move(cells.start);
  if (count == 0) return;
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

namespace {
// The exact per-point tests, in the k-d tree's float arithmetic (plain loops the compiler
// vectorises; cloned for AVX2 where the CPU has it — same results, only wider lanes, and no
// FMA contraction since the AVX2 clone does not enable FMA).
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define DC3DCD_SIMD_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DC3DCD_SIMD_CLONES
#endif
DC3DCD_SIMD_CLONES std::size_t ballScan(const float* x, const float* y, const float* z, std::uint32_t a, std::uint32_t b, float qx,
                     float qy, float qz, float r2) {
  std::uint32_t n = 0;  // 32-bit lanes vectorise better than size_t
  for (std::uint32_t k = a; k < b; ++k) {
    const float dx = x[k] - qx, dy = y[k] - qy, dz = z[k] - qz;
    n += (dx * dx + dy * dy) + dz * dz <= r2;
  }
  return n;
}
DC3DCD_SIMD_CLONES void bothScan(const float* x, const float* y, const float* z, std::uint32_t a, std::uint32_t b, float qx, float qy,
              float qz, float r2, ColumnCounter::Counts& n) {
  std::uint32_t cyl = 0, ball = 0;
  for (std::uint32_t k = a; k < b; ++k) {
    const float dx = x[k] - qx, dy = y[k] - qy, dz = z[k] - qz;
    const float p2 = dx * dx + dy * dy;
    cyl += p2 <= r2;
    ball += p2 + dz * dz <= r2;
  }
  n.cylinder += cyl;
  n.ball += ball;
}
}  // namespace

ColumnCounter::Counts ColumnCounter::count(const float* q, float radius) const {
  Counts n;
  if (z_.empty() || !(radius >= 0)) return n;
  const float qx = q[0], qy = q[1], qz = q[2];
  const float r2 = radius * radius;
  const double inner = double(r2) * (1 - kMargin), outer = double(r2) * (1 + kMargin);
  const long cxa = std::max(0L, long(std::floor((double(qx) - radius - x0_) / cell_)));
  const long cxb = std::min(nx_ - 1, long(std::floor((double(qx) + radius - x0_) / cell_)));
  const long cya = std::max(0L, long(std::floor((double(qy) - radius - y0_) / cell_)));
  const long cyb = std::min(ny_ - 1, long(std::floor((double(qy) + radius - y0_) / cell_)));
  const float *x = x_.data(), *y = y_.data(), *z = z_.data();
  // Consecutive cells needing the same per-point test are merged into one run (cells of a row
  // are contiguous in memory), so the vectorised loops see long runs rather than a few points.
  enum Scan { None, Ball, Both };
  Scan pending = None;
  std::uint32_t runA = 0, runB = 0;
  auto flush = [&] {
    if (pending == Ball) n.ball += ballScan(x, y, z, runA, runB, qx, qy, qz, r2);
    if (pending == Both) bothScan(x, y, z, runA, runB, qx, qy, qz, r2, n);
    pending = None;
  };
  auto scan = [&](Scan type, std::uint32_t a, std::uint32_t b) {
    if (a == b) return;
    if (pending == type && runB == a) {
      runB = b;
      return;
    }
    flush();
    pending = type;
    runA = a;
    runB = b;
  };
  for (long cy = cya; cy <= cyb; ++cy) {
    const double ry0 = double(y0_) + double(cy) * cell_, ry1 = ry0 + cell_;
    const double dyMin = std::max({0.0, ry0 - qy, double(qy) - ry1});
    const double dyMax = std::max(std::fabs(qy - ry0), std::fabs(qy - ry1));
    const double wOut2 = outer - dyMin * dyMin;
    if (wOut2 < 0) continue;  // the row misses the circle
    // Along the row: cells within the chord |dx| <= wIn are entirely inside the circle, cells
    // beyond |dx| > wOut entirely outside, the ones between are crossed by it.
    const double wOut = std::sqrt(wOut2), wIn2 = inner - dyMax * dyMax;
    const long oa = std::max(cxa, long(std::floor((qx - wOut - x0_) / cell_)));
    const long ob = std::min(cxb, long(std::floor((qx + wOut - x0_) / cell_)));
    if (oa > ob) continue;
    long ia = ob + 1, ib = ob;  // inside range [ia, ib], empty by default
    if (wIn2 > 0) {
      const double wIn = std::sqrt(wIn2);
      ia = std::max(oa, long(std::ceil((qx - wIn - x0_) / cell_)));
      ib = std::min(ob, long(std::floor((qx + wIn - x0_) / cell_)) - 1);
      if (ia > ib) ia = ob + 1, ib = ob;
    }
    const std::size_t row = std::size_t(cy * nx_);
    if (ia > ob) {  // no cell entirely inside: the whole range is crossed
      scan(Both, start_[row + oa], start_[row + ob + 1]);
      continue;
    }
    scan(Both, start_[row + oa], start_[row + ia]);
    n.cylinder += start_[row + ib + 1] - start_[row + ia];
    for (long cx = ia; cx <= ib; ++cx) {
      const std::uint32_t a = start_[row + cx], b = start_[row + cx + 1];
      if (a == b) continue;
      const double rx0 = double(x0_) + double(cx) * cell_, rx1 = rx0 + cell_;
      const double dxMin = std::max({0.0, rx0 - qx, double(qx) - rx1});
      const double dxMax = std::max(std::fabs(qx - rx0), std::fabs(qx - rx1));
      const double dMin2 = dxMin * dxMin + dyMin * dyMin, dMax2 = dxMax * dxMax + dyMax * dyMax;
      // Ball: the cell's z range (sorted: first and last) decides in O(1) when it lies entirely
      // inside or outside the sphere's slab over this cell; otherwise test the points.
      const double dzLo = double(z[a]) - qz, dzHi = double(z[b - 1]) - qz;
      const double dzMax = std::max(std::fabs(dzLo), std::fabs(dzHi));
      const double dzMin = dzLo <= 0 && dzHi >= 0 ? 0.0 : std::min(std::fabs(dzLo), std::fabs(dzHi));
      if (dMax2 + dzMax * dzMax <= inner)
        n.ball += b - a;
      else if (dMin2 + dzMin * dzMin <= outer)
        scan(Ball, a, b);
    }
    scan(Both, start_[row + ib + 1], start_[row + ob + 1]);
  }
  flush();
  return n;
}

}  // namespace dc3dcd
