// A pair too large to process whole, cut into a grid of square tiles, each with a buffer of the
// neighbouring points around it: a tile's outputs are its own (core) points only, the buffer is
// there so that what a point gets does not depend on where the tile edge fell. Tiles are aligned
// on multiples of their size in the pair's coordinates (the same grid whatever the extent) and
// keep the pair's origin, so a point has the same float offsets in every tile that holds it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"

namespace dc3dcd {

struct PlanTile {
  std::string name;  // "<x0>_<y0>": the south-west corner in whole metres of the pair's coordinates
  double x0 = 0, y0 = 0, size = 0;  // core [x0, x0 + size) × [y0, y0 + size), absolute coordinates
};

// The tiles of `size` m that hold at least one epoch-2 point, in row-major order (south to north,
// west to east). Throws Error when size is not > 0 or the tiles would be more than 2^24.
std::vector<PlanTile> planTiles(const EpochPair& pair, double size);

// planTiles point by point, for a pair streamed rather than held: the grid over epoch 2's
// absolute box, then each epoch-2 point's absolute x, y, then tiles().
class TilePlanner {
 public:
  TilePlanner(const Box3d& epoch2Bounds, double size);  // throws as planTiles
  void add(double x, double y);
  std::vector<PlanTile> tiles() const;

 private:
  double size_;
  std::int64_t i0_ = 0, j0_ = 0, nx_ = 0, ny_ = 0;
  std::vector<char> occupied_;
};

struct CutTile {
  EpochPair pair;                      // both epochs within `buffer` m of the core (plan), the pair's origin
  std::vector<std::uint32_t> core2;    // indices into pair.epoch2(): the points inside the core, ascending
  std::vector<std::uint32_t> source2;  // per point of pair.epoch2(): its index in the whole pair's epoch 2
};

// Cuts `tile` with `buffer` m around it out of `pair` (points keep their order). Throws Error
// naming the tile when one epoch has no point there.
CutTile cutTile(const EpochPair& pair, const PlanTile& tile, double buffer);

// Part `part` (1-based) of `parts` of a list of n tiles, for job arrays and ranks: tiles
// part − 1, part − 1 + parts, ... (round-robin, so that parts of a sorted grid get alike areas).
std::vector<std::size_t> tilesOfPart(std::size_t n, int part, int parts);
// "I/N" → {I, N}; throws UsageError unless 1 <= I <= N.
std::pair<int, int> parseTilePart(const std::string& text);

}  // namespace dc3dcd
