// `dc3dcd tile`: one big LAS/LAZ pair cut into a directory of tile pairs, <dir>/<tile>/epoch1.las
// and epoch2.las, the layout that every command taking a directory of pairs reads (tile_files.h).
// The tiles are those of `predict --tile-size` (cloud/pair_tiles.h: the grid on multiples of the
// size, named <x0>_<y0>, the tiles holding an epoch-2 point), read through a StreamedPair: one
// tile and its buffer in memory, never the pair. Each epoch's points of the tile and its buffer
// are written in file order with every dimension and extra byte of the source, its point format,
// scale, offset and CRS. With no buffer every point of a written tile is in exactly one tile.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"
#include "common/progress.h"

namespace dc3dcd {

struct TileCutSummary {
  struct Tile {
    std::string name, epoch1, epoch2;  // the tile and its two files
    std::size_t points1 = 0, points2 = 0;
  };
  std::vector<Tile> written;
  // A planned tile left out: an epoch has no point within it and its buffer (the other epoch's
  // points there are not written).
  struct Skipped {
    std::string name;
    int emptyEpoch = 0;  // 1 or 2
    std::size_t otherPoints = 0;
  };
  std::vector<Skipped> skipped;
  std::uint64_t sourcePoints1 = 0, sourcePoints2 = 0;  // the files' point counts
};

// Cuts the pair (both LAS or LAZ) into tiles of `tileSize` m with `buffer` m around each, under
// `outDir` (created; it must be new or empty, so that no tile of another cut joins the set).
// Throws UsageError for a size not > 0, a buffer < 0 or a formats that cannot be streamed, Error
// naming the file for an unreadable file, epochs that do not overlap, differing CRSs, and when no
// tile holds both epochs.
TileCutSummary cutPairIntoTileFiles(const std::string& path1, const std::string& path2, double tileSize, double buffer,
                                    const std::string& outDir, Progress& progress = noProgress());

// One pair of more epoch-2 points than this is trained on tiles cut on the fly (train and run
// without --tile-size): read whole it holds ~180 B per point of both epochs until it is indexed
// (2.05 GB at 1 km², 11 M points), where tiles of about kTrainingTilePoints hold one tile being
// read beside the resident ones (docs/benchmarks.md, "One big pair, trained on tiles").
inline constexpr std::uint64_t kWholeTrainingPoints = 3'000'000;
inline constexpr double kTrainingTilePoints = 1'000'000;

// The tiles' side for training a pair whose epoch 2 has `points2` points over the header's
// `box2`: 0 (read whole) up to kWholeTrainingPoints; otherwise the side of a square holding about
// kTrainingTilePoints at the mean density, rounded up to a multiple of 50 m (at least 100 m).
double trainingTileSize(std::uint64_t points2, const Box3d& box2);

}  // namespace dc3dcd
