#include "geometry/smrf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "common/error.h"
#include "common/log.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Grid = SmrfGrid;

// A row's reach (inpaintNearest8) when fewer than 8 filled cells were found: every row.
constexpr int kEveryRow = 1 << 29;

// Fills NaN cells with the mean of the (up to) 8 nearest non-NaN cells, distances between cell
// centres (PDAL's knnfill), ties broken by row-major order: the neighbours do not depend on the
// tree, so a band of rows holding every cell up to the 8th's distance finds the same ones, summed
// in the same order. Leaves the raster as is when no cell is filled. `reach` (if given) gets per
// row how far the filling looked: the largest row distance at which a cell could have been one of
// the 8 of an empty cell of that row (-1: no empty cell, kEveryRow: fewer than 8 found).
void inpaintNearest8(std::vector<double>& z, const Grid& g, std::vector<int>* reach = nullptr) {
  if (reach) reach->assign(std::size_t(g.rows), -1);
  std::vector<float> centres;
  std::vector<double> values;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const double v = z[std::size_t(r) * g.cols + c];
      if (std::isnan(v)) continue;
      centres.insert(centres.end(), {float(c), float(r), 0.0f});
      values.push_back(v);
    }
  if (values.size() == g.size()) return;
  if (values.empty()) {
    if (reach) reach->assign(std::size_t(g.rows), kEveryRow);
    return;
  }
  const KdTree tree(centres.data(), values.size(), 2);
#pragma omp parallel for schedule(dynamic, 16) if (g.size() > 20000)
  for (int r = 0; r < g.rows; ++r) {
    std::uint32_t idx[8];
    float dist[8];
    int rowReach = -1;
    for (int c = 0; c < g.cols; ++c) {
      double& v = z[std::size_t(r) * g.cols + c];
      if (!std::isnan(v)) continue;
      const float q[3] = {float(c), float(r), 0.0f};
      const std::size_t k = tree.knnByIndex(q, 8, idx, dist);
      double sum = 0;
      for (std::size_t j = 0; j < k; ++j) sum += values[idx[j]];
      v = sum / double(k);
      // The farthest row whose cell straight above or below (the nearest of that row, float
      // distance as the tree's) is not beyond the 8th.
      int far = k < 8 ? kEveryRow : int(std::sqrt(double(dist[7])));
      if (far != kEveryRow) {
        while (float(far + 1) * float(far + 1) <= dist[7]) ++far;
        while (far > 0 && float(far) * float(far) > dist[7]) --far;
      }
      rowReach = std::max(rowReach, far);
    }
    if (reach) (*reach)[std::size_t(r)] = rowReach;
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


// Steps 1-4: ZIpro from the minimum raster. `filledReach`, `demReach` (if given) get each row's
// reach of the two inpaintings (inpaintNearest8).
std::vector<double> provisionalDem(const Grid& g, std::vector<double> zMin, const SmrfOptions& o, Progress& progress,
                                   std::vector<int>* filledReach = nullptr, std::vector<int>* demReach = nullptr) {
  // 1. Minimum surface, inpainted.
  inpaintNearest8(zMin, g, filledReach);

  // 2-3. Low outliers (inverted surface, slope 5, one cell) and objects.
  std::vector<double> negated(zMin);
  for (double& v : negated) v = -v;
  SubProgress lowProgress(progress, 0.0, 0.05), objProgress(progress, 0.05, 0.9);
  const std::vector<std::uint8_t> low = progressiveFilter(negated, g, o.cell, 5.0, o.cell, lowProgress);
  negated = {};
  const std::vector<std::uint8_t> object = progressiveFilter(zMin, g, o.cell, o.slope, o.window, objProgress);

  // 4. Provisional DEM.
  std::vector<double> zPro = std::move(zMin);
  for (std::size_t i = 0; i < g.size(); ++i)
    if (object[i] || low[i]) zPro[i] = kNaN;
  inpaintNearest8(zPro, g, demReach);  // all-object raster: stays NaN, no point becomes ground
  return zPro;
}

// 5. The slope-scaled threshold of a cell.
double thresholdAt(const std::vector<double>& zPro, const Grid& g, int c, int r, const SmrfOptions& o) {
  const double gx = gradientAt(zPro, g, c, r, true) / o.cell, gy = gradientAt(zPro, g, c, r, false) / o.cell;
  return o.threshold + o.scalar * std::sqrt(gx * gx + gy * gy);
}

// How many rows away a cell's object or low flag looks: the opening of radius k erodes then
// dilates k times (one row a pass), up to the largest window; the low outliers' is 2.
int flagReach(const SmrfOptions& o) { return 2 * std::max(1, int(std::ceil(o.window / o.cell))); }

// A strip's window of the raster filtered on its own: its rows, and whether rows of the raster
// lie below or above it. A flag or an inpainted value that could have seen beyond a cut edge is
// not the whole raster's; exact() says whether every cell of the rows [c0, c1) is.
struct WindowRows {
  int rows;
  bool cutBelow, cutAbove;

  // Rows [r - reach, r + reach] (those in the raster) all in the window and all `ok`; `okBefore`
  // holds the count of ok rows before each row.
  bool spanOk(int r, int reach, const std::vector<int>& okBefore) const {
    if ((cutBelow && r - reach < 0) || (cutAbove && r + reach >= rows)) return false;
    const int lo = std::max(0, r - reach), hi = std::min(rows - 1, r + reach);
    return okBefore[std::size_t(hi) + 1] - okBefore[std::size_t(lo)] == hi - lo + 1;
  }
  std::vector<int> countBefore(const std::vector<bool>& ok) const {
    std::vector<int> before(ok.size() + 1, 0);
    for (std::size_t r = 0; r < ok.size(); ++r) before[r + 1] = before[r] + int(ok[r]);
    return before;
  }
  bool exact(int flagReach, const std::vector<int>& filledReach, const std::vector<int>& demReach, int c0,
             int c1) const {
    const std::vector<int> all = countBefore(std::vector<bool>(static_cast<std::size_t>(rows), true));
    // ZImin inpainted: its neighbours within the window (no cut within their distance).
    const std::size_t n = static_cast<std::size_t>(rows);
    std::vector<bool> filled(n), flags(n);
    for (int r = 0; r < rows; ++r) {
      const int reach = filledReach[std::size_t(r)];
      filled[std::size_t(r)] = reach < 0 || spanOk(r, reach, all);
    }
    // The flags: ZImin exact on every row they look at.
    const std::vector<int> filledBefore = countBefore(filled);
    for (int r = 0; r < rows; ++r) flags[std::size_t(r)] = spanOk(r, flagReach, filledBefore);
    // ZIpro: its own flags, and those of every row its inpainting looked at.
    const std::vector<int> flagsBefore = countBefore(flags);
    for (int r = c0; r < c1; ++r) {
      const int reach = demReach[std::size_t(r)];
      if (!flags[std::size_t(r)] || (reach >= 0 && !spanOk(r, reach, flagsBefore))) return false;
    }
    return true;
  }
};

// The cells a strip's window holds by default (~55 bytes each while it is filtered: bench_smrf_strips).
constexpr double kStripCells = double(1 << 22);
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
  SmrfSurface out;
  out.grid = g;
  out.provisionalDem = provisionalDem(g, std::move(zMin), o, progress);
  out.threshold.resize(g.size());
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) out.threshold[std::size_t(r) * g.cols + c] = thresholdAt(out.provisionalDem, g, c, r, o);
  return out;
}

int smrfStripHalo(const SmrfOptions& o) { return 2 * flagReach(o); }

int smrfStripRows(const SmrfGrid& g, const SmrfOptions& o) {
  if (o.stripRows > 0) return o.stripRows;
  const int halo = smrfStripHalo(o);
  return std::max(halo, int(kStripCells / std::max(1, g.cols)) - 2 * halo);
}

namespace {
// Runs the strips: `take(a, b, zPro, window, w0)` for rows [a, b) of the raster, given the
// window's ZIpro (its rows from raster row w0), exact on [a − 1, b + 1).
template <class Take>
void forEachStrip(const SmrfGrid& g, const std::vector<float>& zMin, const SmrfOptions& o, Progress& progress,
                  Take&& take) {
  checkOptions(o);
  if (zMin.size() != g.size()) throw Error("ground filter (SMRF): the minimum raster does not match its grid");
  const int stripRows = smrfStripRows(g, o);
  const std::size_t cols = std::size_t(g.cols);
  for (int a = 0; a < g.rows; a += stripRows) {
    const int b = std::min(g.rows, a + stripRows);
    SubProgress step(progress, double(a) / g.rows, double(b) / g.rows);
    for (int halo = smrfStripHalo(o);; halo *= 2) {
      const int w0 = std::max(0, a - halo), w1 = std::min(g.rows, b + halo);
      Grid wg = g;
      wg.rows = w1 - w0;
      wg.minY = g.minY + w0 * g.cell;
      std::vector<double> z(zMin.begin() + std::ptrdiff_t(w0 * cols), zMin.begin() + std::ptrdiff_t(w1 * cols));
      std::vector<int> filledReach, demReach;
      std::vector<double> zPro = provisionalDem(wg, std::move(z), o, step, &filledReach, &demReach);
      const WindowRows rows{wg.rows, w0 > 0, w1 < g.rows};
      if (!rows.exact(flagReach(o), filledReach, demReach, std::max(0, a - 1) - w0, std::min(g.rows, b + 1) - w0)) {
        logInfo("ground filter (SMRF): rows " + std::to_string(a) + "-" + std::to_string(b) +
                ": an empty or object area reaches beyond a " + std::to_string(halo) + "-row halo; widening it");
        continue;
      }
      take(a, b, zPro, wg, w0);
      break;
    }
  }
}

// The float z that |double(z) − pro| <= thr accepts: an interval, since double(z) − pro rounds
// monotonically; empty (lo > hi) when the float nearest pro is not in it (NaN included).
std::pair<float, float> groundBand(double pro, double thr) {
  const auto ok = [&](float z) { return std::fabs(double(z) - pro) <= thr; };
  constexpr float inf = std::numeric_limits<float>::infinity();
  if (!ok(float(pro))) return {inf, -inf};
  float lo = float(pro - thr), hi = float(pro + thr);  // within an ulp or two of the ends
  while (lo > -inf && ok(std::nextafter(lo, -inf))) lo = std::nextafter(lo, -inf);
  while (!ok(lo)) lo = std::nextafter(lo, inf);  // stops at float(pro) at the latest
  while (hi < inf && ok(std::nextafter(hi, inf))) hi = std::nextafter(hi, inf);
  while (!ok(hi)) hi = std::nextafter(hi, -inf);
  return {lo, hi};
}
}  // namespace

SmrfSurface smrfSurfaceInStrips(const SmrfGrid& g, const std::vector<float>& zMin, const SmrfOptions& o, Progress& progress) {
  if (smrfStripRows(g, o) >= g.rows && zMin.size() == g.size())
    return smrfSurface(g, std::vector<double>(zMin.begin(), zMin.end()), o, progress);
  SmrfSurface out;
  out.grid = g;
  const std::size_t cols = std::size_t(g.cols);
  forEachStrip(g, zMin, o, progress, [&](int a, int b, const std::vector<double>& zPro, const Grid& wg, int w0) {
    if (out.threshold.empty()) {  // once the first strip's working rasters are gone
      out.provisionalDem.resize(g.size());
      out.threshold.resize(g.size());
    }
    std::copy(zPro.begin() + std::ptrdiff_t((a - w0) * cols), zPro.begin() + std::ptrdiff_t((b - w0) * cols),
              out.provisionalDem.begin() + std::ptrdiff_t(a * cols));
    for (int r = a; r < b; ++r)
      for (int c = 0; c < g.cols; ++c) out.threshold[r * cols + c] = thresholdAt(zPro, wg, c, r - w0, o);
  });
  return out;
}

SmrfGroundBand smrfGroundBand(const SmrfSurface& s) {
  SmrfGroundBand out;
  out.grid = s.grid;
  out.lo.resize(s.grid.size());
  out.hi.resize(s.grid.size());
  for (std::size_t i = 0; i < s.grid.size(); ++i) std::tie(out.lo[i], out.hi[i]) = groundBand(s.provisionalDem[i], s.threshold[i]);
  return out;
}

SmrfGroundBand smrfGroundBandInStrips(const SmrfGrid& g, const std::vector<float>& zMin, const SmrfOptions& o,
                                      Progress& progress) {
  SmrfGroundBand out;
  out.grid = g;
  const std::size_t cols = std::size_t(g.cols);
  forEachStrip(g, zMin, o, progress, [&](int a, int b, const std::vector<double>& zPro, const Grid& wg, int w0) {
    if (out.lo.empty()) {  // once the first strip's working rasters are gone (one strip: the whole raster's)
      out.lo.resize(g.size());
      out.hi.resize(g.size());
    }
    for (int r = a; r < b; ++r)
      for (int c = 0; c < g.cols; ++c) {
        const std::size_t i = r * cols + c;
        std::tie(out.lo[i], out.hi[i]) = groundBand(zPro[(r - w0) * cols + c], thresholdAt(zPro, wg, c, r - w0, o));
      }
  });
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
