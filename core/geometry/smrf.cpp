#include "geometry/smrf.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Grid = SmrfGrid;

// Fills NaN cells with the mean of the (up to) 8 nearest non-NaN cells, distances between cell
// centres (PDAL's knnfill). Leaves the raster as is when no cell is filled.
void inpaintNearest8(std::vector<double>& z, const Grid& g) {
  std::vector<float> centres;
  std::vector<double> values;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const double v = z[std::size_t(r) * g.cols + c];
      if (std::isnan(v)) continue;
      centres.insert(centres.end(), {float(c), float(r), 0.0f});
      values.push_back(v);
    }
  if (values.empty() || values.size() == g.size()) return;
  const KdTree tree(centres.data(), values.size(), 2);
#pragma omp parallel for schedule(dynamic, 16) if (g.size() > 20000)
  for (int r = 0; r < g.rows; ++r) {
    std::uint32_t idx[8];
    float dist[8];
    for (int c = 0; c < g.cols; ++c) {
      double& v = z[std::size_t(r) * g.cols + c];
      if (!std::isnan(v)) continue;
      const float q[3] = {float(c), float(r), 0.0f};
      const std::size_t k = tree.knn(q, 8, idx, dist);
      double sum = 0;
      for (std::size_t j = 0; j < k; ++j) sum += values[idx[j]];
      v = sum / double(k);
    }
  }
}

// One pass of 4-neighbour (cross) erosion (`takeMin`) or dilation: a diamond of radius 1.
// Cells outside the raster are ignored. Serial on purpose: the progressive filter runs ~600
// passes of ~1 ns per cell, and a parallel region per pass costs more in barriers than it saves
// (badly so on a loaded machine); callers overlap SMRF with other work instead.
void crossPass(std::vector<double>& z, std::vector<double>& tmp, const Grid& g, bool takeMin) {
  tmp.swap(z);
  z.resize(tmp.size());
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const std::size_t i = std::size_t(r) * g.cols + c;
      double v = tmp[i];
      auto take = [&](double w) { v = takeMin ? std::min(v, w) : std::max(v, w); };
      if (c > 0) take(tmp[i - 1]);
      if (c + 1 < g.cols) take(tmp[i + 1]);
      if (r > 0) take(tmp[i - g.cols]);
      if (r + 1 < g.rows) take(tmp[i + g.cols]);
      z[i] = v;
    }
}

// Pingel et al.'s progressive morphological filter: 1 = object cell.
std::vector<std::uint8_t> progressiveFilter(const std::vector<double>& surface, const Grid& g, double cell,
                                            double slope, double maxWindow, Progress& progress) {
  const int maxRadius = int(std::ceil(maxWindow / cell));
  std::vector<std::uint8_t> object(g.size(), 0);
  std::vector<double> previous = surface, erosion = surface, opening, tmp;
  for (int radius = 1; radius <= maxRadius; ++radius) {
    progress.checkCancel();
    // Erosion by a diamond of radius `radius` = the previous erosion eroded once more.
    crossPass(erosion, tmp, g, true);
    opening = erosion;
    for (int k = 0; k < radius; ++k) crossPass(opening, tmp, g, false);
    const double threshold = slope * cell * radius;
    for (std::size_t i = 0; i < g.size(); ++i)
      if (std::fabs(previous[i] - opening[i]) > threshold) object[i] = 1;
    previous.swap(opening);
    progress.report(double(radius) / maxRadius, "ground filter: morphological opening");
  }
  return object;
}

// Central differences inside, one-sided at the edges, 0 along a dimension of size 1.
double gradientAt(const std::vector<double>& z, const Grid& g, int c, int r, bool alongX) {
  const int n = alongX ? g.cols : g.rows;
  const int k = alongX ? c : r;
  if (n < 2) return 0;
  auto at = [&](int kk) { return alongX ? z[std::size_t(r) * g.cols + kk] : z[std::size_t(kk) * g.cols + c]; };
  if (k == 0) return at(1) - at(0);
  if (k == n - 1) return at(n - 1) - at(n - 2);
  return 0.5 * (at(k + 1) - at(k - 1));
}

void checkOptions(const SmrfOptions& o) {
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  if (!positive(o.cell)) throw Error("ground filter (SMRF): cell must be > 0");
  if (!positive(o.window)) throw Error("ground filter (SMRF): window must be > 0");
  if (!(o.slope >= 0) || !(o.threshold >= 0) || !(o.scalar >= 0) || !std::isfinite(o.slope + o.threshold + o.scalar))
    throw Error("ground filter (SMRF): slope, threshold and scalar must be finite and >= 0");
}

}  // namespace

SmrfGrid smrfGrid(double minX, double minY, double maxX, double maxY, const SmrfOptions& o) {
  checkOptions(o);
  const double cols = std::floor((maxX - minX) / o.cell) + 1, rows = std::floor((maxY - minY) / o.cell) + 1;
  if (cols * rows > 4e8)
    throw Error("ground filter (SMRF): the raster would have " + std::to_string(cols * rows) +
                " cells; use a larger cell or split the tile");
  return SmrfGrid{int(cols), int(rows), minX, minY, o.cell};
}

SmrfSurface smrfSurface(const SmrfGrid& g, std::vector<double> zMin, const SmrfOptions& o, Progress& progress) {
  checkOptions(o);
  // 1. Minimum surface, inpainted.
  inpaintNearest8(zMin, g);

  // 2-3. Low outliers (inverted surface, slope 5, one cell) and objects.
  std::vector<double> negated(zMin);
  for (double& v : negated) v = -v;
  SubProgress lowProgress(progress, 0.0, 0.05), objProgress(progress, 0.05, 0.9);
  const std::vector<std::uint8_t> low = progressiveFilter(negated, g, o.cell, 5.0, o.cell, lowProgress);
  negated = {};
  const std::vector<std::uint8_t> object = progressiveFilter(zMin, g, o.cell, o.slope, o.window, objProgress);

  // 4. Provisional DEM.
  SmrfSurface out;
  out.grid = g;
  std::vector<double>& zPro = out.provisionalDem;
  zPro = std::move(zMin);
  for (std::size_t i = 0; i < g.size(); ++i)
    if (object[i] || low[i]) zPro[i] = kNaN;
  inpaintNearest8(zPro, g);  // all-object raster: stays NaN, no point becomes ground

  // 5. Slope-scaled threshold per cell.
  out.threshold.resize(g.size());
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const double gx = gradientAt(zPro, g, c, r, true) / o.cell, gy = gradientAt(zPro, g, c, r, false) / o.cell;
      out.threshold[std::size_t(r) * g.cols + c] = o.threshold + o.scalar * std::sqrt(gx * gx + gy * gy);
    }
  return out;
}

SmrfResult smrfGround(const float* xyz, std::size_t count, const SmrfOptions& o, Progress& progress) {
  checkOptions(o);
  SmrfResult result;
  result.ground.assign(count, 0);
  if (count == 0) return result;
  double lo[2] = {xyz[0], xyz[1]}, hi[2] = {xyz[0], xyz[1]};
  for (std::size_t i = 0; i < count; ++i)
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], double(xyz[3 * i + d]));
      hi[d] = std::max(hi[d], double(xyz[3 * i + d]));
    }
  const SmrfGrid g = smrfGrid(lo[0], lo[1], hi[0], hi[1], o);
  std::vector<double> zMin(g.size(), kNaN);
  for (std::size_t i = 0; i < count; ++i) {
    double& v = zMin[g.cellOf(xyz[3 * i], xyz[3 * i + 1])];
    const double z = xyz[3 * i + 2];
    if (std::isnan(v) || z < v) v = z;
  }
  SmrfSurface surface = smrfSurface(g, std::move(zMin), o, progress);
  for (std::size_t i = 0; i < count; ++i)
    if (surface.isGround(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2])) {
      result.ground[i] = 1;
      ++result.groundCount;
    }
  result.provisionalDem = std::move(surface.provisionalDem);
  result.cols = g.cols;
  result.rows = g.rows;
  result.minX = lo[0];
  result.minY = lo[1];
  progress.report(1.0, "ground filter: done");
  return result;
}

}  // namespace dc3dcd
