#include "geometry/planar_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {
// The (x, y) box of count > 0 points.
void planBox(const float* xyz, std::size_t count, float lo[2], float hi[2]) {
  lo[0] = hi[0] = xyz[0];
  lo[1] = hi[1] = xyz[1];
  for (std::size_t i = 0; i < count; ++i)
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], xyz[3 * i + d]);
      hi[d] = std::max(hi[d], xyz[3 * i + d]);
    }
}
}  // namespace

PlanarCells PlanarCells::bucket(const float* xyz, std::size_t count, float cellSize) {
  PlanarCells g;
  if (count == 0) {
    g.nx = g.ny = 1;
    g.start.assign(2, 0);
    return g;
  }
  float lo[2], hi[2];
  planBox(xyz, count, lo, hi);
  g.x0 = lo[0];
  g.y0 = lo[1];
  g.cell = cellSize > 0 && std::isfinite(cellSize) ? cellSize : 1.0f;
  const double maxCells = std::max<double>(4.0 * double(count), 65536.0);
  for (;;) {
    g.nx = long(std::floor((double(hi[0]) - g.x0) / g.cell)) + 1;
    g.ny = long(std::floor((double(hi[1]) - g.y0) / g.cell)) + 1;
    if (double(g.nx) * double(g.ny) <= maxCells) break;
    g.cell *= 2;
  }
  std::vector<std::uint32_t> cellIndex(count);
  g.start.assign(std::size_t(g.nx * g.ny) + 1, 0);
  for (std::size_t i = 0; i < count; ++i) {
    cellIndex[i] = std::uint32_t(g.cellOf(xyz[3 * i], xyz[3 * i + 1]));
    ++g.start[cellIndex[i] + 1];
  }
  std::partial_sum(g.start.begin(), g.start.end(), g.start.begin());
  g.order.resize(count);
  std::vector<std::uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < count; ++i) g.order[fill[cellIndex[i]]++] = std::uint32_t(i);
  return g;
}

long PlanarCells::column(double x) const { return long(std::floor((x - x0) / cell)); }
long PlanarCells::row(double y) const { return long(std::floor((y - y0) / cell)); }

std::size_t PlanarCells::cellOf(float x, float y) const {
  const long cx = std::clamp(column(x), 0L, std::max(nx - 1, 0L));
  const long cy = std::clamp(row(y), 0L, std::max(ny - 1, 0L));
  return std::size_t(cy * nx + cx);
}

namespace {
// Cell size for about `perCell` points per cell at the mean density of the points' plan box.
float cellSizeFor(const float* xyz, std::size_t count, double perCell) {
  if (count < 2) return 1.0f;
  float lo[2], hi[2];
  planBox(xyz, count, lo, hi);
  const double area = std::max(double(hi[0]) - lo[0], 1e-3) * std::max(double(hi[1]) - lo[1], 1e-3);
  return float(std::max(1e-3, std::sqrt(perCell * area / double(count))));
}

// Float rounding of dx² + dy² may put a point a hair nearer than its cell's exact distance: the
// ring search stops only once the next ring is farther than the best by this relative margin.
constexpr double kRingMargin = 1e-5;
}  // namespace

PlanarGrid::PlanarGrid(const float* xyz, std::size_t count, float cellSize)
    : cells_(PlanarCells::bucket(xyz, count, cellSize > 0 ? cellSize : cellSizeFor(xyz, count, 4.0))) {
  original_ = std::move(cells_.order);
  xyz_.resize(3 * count);
  for (std::size_t k = 0; k < count; ++k)
    std::copy_n(xyz + 3 * std::size_t(original_[k]), 3, xyz_.begin() + std::ptrdiff_t(3 * k));
  cellTop_.assign(cells_.start.size() - 1, -std::numeric_limits<float>::infinity());
  for (std::size_t c = 0; c + 1 < cells_.start.size(); ++c)
    for (std::uint32_t k = cells_.start[c]; k < cells_.start[c + 1]; ++k) cellTop_[c] = std::max(cellTop_[c], xyz_[3 * std::size_t(k) + 2]);
  // The mean number of points in a query's own cell (a point's, weighted by where points are).
  double load = 0;
  for (std::size_t c = 0; c + 1 < cells_.start.size(); ++c) {
    const double n = double(cells_.start[c + 1] - cells_.start[c]);
    load += n * n;
  }
  if (count && load / double(count) > kMaxCellLoad) {
    planarTree_ = std::make_unique<KdTree>(xyz_.data(), count, 2);
    spatialTree_ = std::make_unique<KdTree>(xyz_.data(), count, 3);
  }
}

PlanarGrid::PlanarGrid(PlanarGrid&&) noexcept = default;
PlanarGrid& PlanarGrid::operator=(PlanarGrid&&) noexcept = default;
PlanarGrid::~PlanarGrid() = default;

std::uint32_t PlanarGrid::nearestInPlan(const float* q, float maxRadius, float* sqOut) const {
  if (sqOut) *sqOut = std::numeric_limits<float>::infinity();
  if (original_.empty() || !(maxRadius >= 0)) return kNoNeighbour;
  if (planarTree_) {
    float d;
    const std::uint32_t k = planarTree_->nearest(q, &d);
    if (!(d <= maxRadius * maxRadius)) return kNoNeighbour;
    if (sqOut) *sqOut = d;
    return original_[k];
  }
  return ringNearest(q, maxRadius, sqOut);
}

std::uint32_t PlanarGrid::nearestInPlanByIndex(const float* q, float maxRadius, float* sqOut) const {
  if (sqOut) *sqOut = std::numeric_limits<float>::infinity();
  if (original_.empty() || !(maxRadius >= 0)) return kNoNeighbour;
  return ringNearest(q, maxRadius, sqOut);
}

void PlanarGrid::radius(const float* q, float radius, std::vector<std::uint32_t>& indices,
                        std::vector<float>* sqDistances) const {
  indices.clear();
  if (sqDistances) sqDistances->clear();
  if (original_.empty() || !(radius >= 0)) return;
  if (planarTree_) {  // the same set and distances: the tree's arithmetic is the grid's
    planarTree_->radius(q, radius, indices, sqDistances);
    for (std::uint32_t& k : indices) k = original_[k];
    return;
  }
  const float r2 = radius * radius;
  const PlanarCells& g = cells_;
  // The cells a millimetre past the circle: a float dx² + dy² a hair under r² still counts.
  const double reach = double(radius) + 1e-3;
  const long xa = std::max(0L, g.column(double(q[0]) - reach)), xb = std::min(g.nx - 1, g.column(double(q[0]) + reach));
  const long ya = std::max(0L, g.row(double(q[1]) - reach)), yb = std::min(g.ny - 1, g.row(double(q[1]) + reach));
  for (long y = ya; y <= yb && xa <= xb; ++y) {
    const std::uint32_t a = g.start[std::size_t(y * g.nx + xa)], b = g.start[std::size_t(y * g.nx + xb + 1)];
    for (std::uint32_t k = a; k < b; ++k) {
      const float dx = xyz_[3 * std::size_t(k)] - q[0], dy = xyz_[3 * std::size_t(k) + 1] - q[1];
      const float d = dx * dx + dy * dy;
      if (d <= r2) {
        indices.push_back(original_[k]);
        if (sqDistances) sqDistances->push_back(d);
      }
    }
  }
}

float PlanarGrid::topWithin(const float* q, float r, float floor) const {
  float top = floor;
  if (original_.empty() || !(r >= 0)) return top;
  if (planarTree_) {
    std::vector<std::uint32_t> near;
    planarTree_->radius(q, r, near);  // the tree's indices are cell order
    for (const std::uint32_t k : near) top = std::max(top, xyz_[3 * std::size_t(k) + 2]);
    return top;
  }
  const float r2 = r * r;
  const PlanarCells& g = cells_;
  const double reach = double(r) + 1e-3;  // as radius(): a hair past the circle
  const long xa = std::max(0L, g.column(double(q[0]) - reach)), xb = std::min(g.nx - 1, g.column(double(q[0]) + reach));
  const long ya = std::max(0L, g.row(double(q[1]) - reach)), yb = std::min(g.ny - 1, g.row(double(q[1]) + reach));
  // A cell whose farthest corner is a millimetre inside the circle holds only points its float
  // test would keep: its highest z stands for them.
  const double inside = std::max(0.0, double(r) - 1e-3), inside2 = inside * inside;
  for (long y = ya; y <= yb; ++y) {
    const double cy0 = double(g.y0) + double(y) * g.cell, cy1 = cy0 + g.cell;
    const double fy = std::max(std::abs(cy0 - q[1]), std::abs(cy1 - q[1]));
    for (long x = xa; x <= xb; ++x) {
      const std::size_t c = std::size_t(y * g.nx + x);
      if (!(cellTop_[c] > top)) continue;  // nothing higher there (or no point)
      const double cx0 = double(g.x0) + double(x) * g.cell, cx1 = cx0 + g.cell;
      const double fx = std::max(std::abs(cx0 - q[0]), std::abs(cx1 - q[0]));
      if (fx * fx + fy * fy <= inside2) {
        top = cellTop_[c];
        continue;
      }
      for (std::uint32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
        const float dx = xyz_[3 * std::size_t(k)] - q[0], dy = xyz_[3 * std::size_t(k) + 1] - q[1];
        if (dx * dx + dy * dy <= r2) top = std::max(top, xyz_[3 * std::size_t(k) + 2]);
      }
    }
  }
  return top;
}

std::uint32_t PlanarGrid::ringNearest(const float* q, float maxRadius, float* sqOut) const {
  std::uint32_t best = kNoNeighbour;
  float bestSq = maxRadius * maxRadius;
  const float qx = q[0], qy = q[1];
  const PlanarCells& g = cells_;
  const long cx = g.column(qx), cy = g.row(qy);
  auto scan = [&](std::uint32_t a, std::uint32_t b) {
    for (std::uint32_t k = a; k < b; ++k) {
      const float dx = xyz_[3 * std::size_t(k)] - qx, dy = xyz_[3 * std::size_t(k) + 1] - qy;
      const float d = dx * dx + dy * dy;
      if (d < bestSq || (d == bestSq && original_[k] < best)) {
        bestSq = d;
        best = original_[k];
      }
    }
  };
  // Cells [xa, xb] of row y, clipped to the grid (a row's cells are contiguous).
  auto scanRow = [&](long y, long xa, long xb) {
    if (y < 0 || y >= g.ny) return;
    xa = std::max(xa, 0L);
    xb = std::min(xb, g.nx - 1);
    if (xa <= xb) scan(g.start[std::size_t(y * g.nx + xa)], g.start[std::size_t(y * g.nx + xb + 1)]);
  };
  // Distance from q to the nearest side of its own cell: ring k (cells k steps away) is at
  // least that plus k - 1 cells away.
  const double ox = double(g.x0) + double(cx) * g.cell, oy = double(g.y0) + double(cy) * g.cell;
  const double edge = std::max(0.0, std::min({qx - ox, ox + g.cell - qx, qy - oy, oy + g.cell - qy}));
  for (long k = 0;; ++k) {
    if (k > 0) {
      const double gap = edge + double(k - 1) * g.cell;
      if (gap * gap > double(bestSq) * (1 + kRingMargin)) break;
      // Rings up to k - 1 covered the whole grid.
      if (cx - (k - 1) <= 0 && cx + (k - 1) >= g.nx - 1 && cy - (k - 1) <= 0 && cy + (k - 1) >= g.ny - 1) break;
    }
    if (k == 0) {
      scanRow(cy, cx, cx);
      continue;
    }
    scanRow(cy - k, cx - k, cx + k);
    scanRow(cy + k, cx - k, cx + k);
    const long ya = std::max(cy - k + 1, 0L), yb = std::min(cy + k - 1, g.ny - 1);
    for (long y = ya; y <= yb; ++y) {
      scanRow(y, cx - k, cx - k);
      scanRow(y, cx + k, cx + k);
    }
  }
  if (sqOut && best != kNoNeighbour) *sqOut = bestSq;
  return best;
}

bool PlanarGrid::anyWithin(const float* q, double radius) const {
  if (original_.empty() || !(radius >= 0)) return false;
  if (spatialTree_) {
    float d;
    spatialTree_->nearest(q, &d);
    return double(d) <= radius * radius;
  }
  const PlanarCells& g = cells_;
  const double r2 = radius * radius;
  const long xa = std::max(0L, g.column(q[0] - radius)), xb = std::min(g.nx - 1, g.column(q[0] + radius));
  const long ya = std::max(0L, g.row(q[1] - radius)), yb = std::min(g.ny - 1, g.row(q[1] + radius));
  for (long y = ya; y <= yb && xa <= xb; ++y) {
    const std::uint32_t a = g.start[std::size_t(y * g.nx + xa)], b = g.start[std::size_t(y * g.nx + xb + 1)];
    for (std::uint32_t k = a; k < b; ++k) {
      const float dx = xyz_[3 * std::size_t(k)] - q[0], dy = xyz_[3 * std::size_t(k) + 1] - q[1],
                  dz = xyz_[3 * std::size_t(k) + 2] - q[2];
      if (double(dx * dx + dy * dy + dz * dz) <= r2) return true;
    }
  }
  return false;
}

std::vector<std::uint32_t> PlanarGrid::nearestInPlanBatch(const float* queries, std::size_t n, float maxRadius,
                                                          std::vector<float>* sq) const {
  std::vector<std::uint32_t> out(n);
  if (sq) sq->resize(n);
  const std::ptrdiff_t count = std::ptrdiff_t(n);
#pragma omp parallel for schedule(dynamic, 4096) if (n > 8192)
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    float d;
    out[std::size_t(i)] = nearestInPlan(queries + 3 * i, maxRadius, &d);
    if (sq) (*sq)[std::size_t(i)] = d;
  }
  return out;
}

std::vector<std::uint8_t> PlanarGrid::anyWithinBatch(const float* queries, std::size_t n, double radius) const {
  std::vector<std::uint8_t> out(n);
  const std::ptrdiff_t count = std::ptrdiff_t(n);
#pragma omp parallel for schedule(dynamic, 4096) if (n > 8192)
  for (std::ptrdiff_t i = 0; i < count; ++i) out[std::size_t(i)] = anyWithin(queries + 3 * i, radius);
  return out;
}

std::vector<std::uint32_t> PlanarGrid::nearestInPlanAnywhere(const float* queries, std::size_t n,
                                                             std::vector<float>* sq) const {
  std::vector<float> d;
  std::vector<std::uint32_t> out = nearestInPlanBatch(queries, n, 8 * cells_.cell, &d);
  std::vector<std::size_t> far;
  for (std::size_t i = 0; i < n; ++i)
    if (out[i] == kNoNeighbour) far.push_back(i);
  if (!far.empty() && !original_.empty()) {
    std::vector<float> farQueries(3 * far.size());
    for (std::size_t j = 0; j < far.size(); ++j) std::copy_n(queries + 3 * far[j], 3, farQueries.begin() + std::ptrdiff_t(3 * j));
    std::unique_ptr<KdTree> built;
    const KdTree& tree = planarTree_ ? *planarTree_ : *(built = std::make_unique<KdTree>(xyz_.data(), size(), 2));
    std::vector<float> farSq;
    const std::vector<std::uint32_t> got = tree.nearestBatch(farQueries.data(), far.size(), &farSq);
    for (std::size_t j = 0; j < far.size(); ++j) {
      out[far[j]] = original_[got[j]];
      d[far[j]] = farSq[j];
    }
  }
  if (sq) *sq = std::move(d);
  return out;
}

}  // namespace dc3dcd
