#include "cloud/pair_tiles.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace dc3dcd {

namespace {

// Absolute plan coordinates of point i (double: the tile grid is in the pair's coordinates).
double absolute(const PointCloud& c, std::size_t i, int axis) { return c.origin()[axis] + double(c.positions()[3 * i + axis]); }

std::vector<std::uint32_t> pointsWithin(const PointCloud& c, double x0, double y0, double x1, double y1) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double x = absolute(c, i, 0), y = absolute(c, i, 1);
    if (x >= x0 && x < x1 && y >= y0 && y < y1) out.push_back(std::uint32_t(i));
  }
  return out;
}

}  // namespace

TilePlanner::TilePlanner(const Box3d& box, double size) : size_(size) {
  if (!(size > 0) || !std::isfinite(size)) throw Error("tiles: the tile size must be > 0 m");
  i0_ = std::int64_t(std::floor(box.min.x() / size));
  j0_ = std::int64_t(std::floor(box.min.y() / size));
  nx_ = std::int64_t(std::floor(box.max.x() / size)) - i0_ + 1;
  ny_ = std::int64_t(std::floor(box.max.y() / size)) - j0_ + 1;
  if (nx_ * ny_ > (std::int64_t(1) << 24))
    throw Error("tiles: " + std::to_string(nx_) + " x " + std::to_string(ny_) + " tiles of " + std::to_string(size) +
                " m; give a larger tile size");
  occupied_.assign(std::size_t(nx_ * ny_), 0);
}

void TilePlanner::add(double x, double y) {
  const std::int64_t ix = std::clamp<std::int64_t>(std::int64_t(std::floor(x / size_)) - i0_, 0, nx_ - 1);
  const std::int64_t iy = std::clamp<std::int64_t>(std::int64_t(std::floor(y / size_)) - j0_, 0, ny_ - 1);
  occupied_[std::size_t(iy * nx_ + ix)] = 1;
}

std::vector<PlanTile> TilePlanner::tiles() const {
  std::vector<PlanTile> tiles;
  for (std::int64_t iy = 0; iy < ny_; ++iy)
    for (std::int64_t ix = 0; ix < nx_; ++ix) {
      if (!occupied_[std::size_t(iy * nx_ + ix)]) continue;
      PlanTile t;
      t.x0 = double(i0_ + ix) * size_;
      t.y0 = double(j0_ + iy) * size_;
      t.size = size_;
      t.name = std::to_string(std::llround(std::floor(t.x0))) + "_" + std::to_string(std::llround(std::floor(t.y0)));
      tiles.push_back(std::move(t));
    }
  return tiles;
}

std::vector<PlanTile> planTiles(const EpochPair& pair, double size) {
  const PointCloud& e2 = pair.epoch2();
  TilePlanner planner(e2.bounds(), size);
  for (std::size_t i = 0; i < e2.size(); ++i) planner.add(absolute(e2, i, 0), absolute(e2, i, 1));
  return planner.tiles();
}

CutTile cutTile(const EpochPair& pair, const PlanTile& tile, double buffer) {
  if (!(buffer >= 0)) throw Error("tiles: the buffer must be >= 0 m");
  const double x0 = tile.x0 - buffer, y0 = tile.y0 - buffer, x1 = tile.x0 + tile.size + buffer, y1 = tile.y0 + tile.size + buffer;
  const std::vector<std::uint32_t> keep1 = pointsWithin(pair.epoch1(), x0, y0, x1, y1);
  std::vector<std::uint32_t> keep2 = pointsWithin(pair.epoch2(), x0, y0, x1, y1);
  if (keep1.empty() || keep2.empty())
    throw Error("tile " + tile.name + ": " + (keep1.empty() ? pair.name1() : pair.name2()) +
                " has no point within the tile and its buffer");
  PointCloud e1 = pair.epoch1().subset(keep1), e2 = pair.epoch2().subset(keep2);
  CutTile cut{EpochPair(std::move(e1), std::move(e2), pair.name1() + " [tile " + tile.name + "]",
                        pair.name2() + " [tile " + tile.name + "]", EpochPair::KeepOrigin{}),
              {}, std::move(keep2)};
  const PointCloud& c2 = cut.pair.epoch2();
  for (std::size_t i = 0; i < c2.size(); ++i) {
    const double x = absolute(c2, i, 0), y = absolute(c2, i, 1);
    if (x >= tile.x0 && x < tile.x0 + tile.size && y >= tile.y0 && y < tile.y0 + tile.size) cut.core2.push_back(std::uint32_t(i));
  }
  return cut;
}

std::vector<std::size_t> tilesOfPart(std::size_t n, int part, int parts) {
  if (parts < 1 || part < 1 || part > parts) throw UsageError("tiles: part " + std::to_string(part) + " of " + std::to_string(parts));
  std::vector<std::size_t> out;
  for (std::size_t t = std::size_t(part - 1); t < n; t += std::size_t(parts)) out.push_back(t);
  return out;
}

std::pair<int, int> parseTilePart(const std::string& text) {
  const std::size_t slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      std::size_t a = 0, b = 0;
      const int i = std::stoi(text.substr(0, slash), &a), n = std::stoi(text.substr(slash + 1), &b);
      if (a == slash && b == text.size() - slash - 1 && n >= 1 && i >= 1 && i <= n) return {i, n};
    }
  } catch (const std::exception&) {
  }
  throw UsageError("--tiles: expected I/N with 1 <= I <= N (e.g. 3/10 for the third of ten parts), found '" + text + "'");
}

}  // namespace dc3dcd
