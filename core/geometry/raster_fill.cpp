#include "geometry/raster_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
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

std::size_t fillEmptyCells(std::vector<double>& values, const std::vector<std::uint8_t>& measured, int cols, int rows) {
  if (values.size() != std::size_t(cols) * std::size_t(rows) || measured.size() != values.size())
    throw Error("raster fill: " + std::to_string(values.size()) + " values for " + std::to_string(cols) + " x " +
                std::to_string(rows) + " cells");
  std::vector<Cell> filled;
  std::vector<float> centres;
  std::vector<double> filledValues;
  double minValue = std::numeric_limits<double>::infinity();
  for (long r = 0; r < rows; ++r)
    for (long c = 0; c < cols; ++c) {
      const std::size_t k = std::size_t(r) * cols + std::size_t(c);
      if (!measured[k]) continue;
      filled.push_back({c, r});
      centres.insert(centres.end(), {float(c), float(r), 0.0f});
      filledValues.push_back(values[k]);
      minValue = std::min(minValue, values[k]);
    }
  if (filled.empty() || filled.size() == values.size()) return filled.size();
  const std::vector<Cell> hull = convexHull(filled);
  const KdTree tree(centres.data(), filledValues.size(), 2);
#pragma omp parallel for schedule(dynamic, 8) if (values.size() > 20000)
  for (long r = 0; r < rows; ++r) {
    const auto [first, last] = hullSpan(hull, r);
    std::uint32_t idx[8];
    float dist[8];
    for (long c = 0; c < cols; ++c) {
      double& v = values[std::size_t(r) * cols + std::size_t(c)];
      if (measured[std::size_t(r) * cols + std::size_t(c)]) continue;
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
  return filled.size();
}

}  // namespace dc3dcd
