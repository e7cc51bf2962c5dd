// A directory of tiles (cli.md: a directory of pairs is accepted wherever a pair is; outputs then go
// to a directory, one file per tile, under the tile's name): finding the pairs, naming a tile's
// outputs, and finding per-tile results (cluster ids, labels) again by tile name.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/tile_eval.h"

namespace dc3dcd {

struct PairFiles {
  std::string epoch1, epoch2, name;
};

// A directory of pairs: every sub-directory (sorted by name) holding exactly two point-cloud
// files — Urb3DCD's pointCloud0* / pointCloud1*, AHN's *AHN3* / *AHN4*, else the two names in
// sorted order — or the directory itself when it holds exactly two. Throws Error naming the
// directory when nothing pairs up.
std::vector<PairFiles> findEpochPairs(const std::string& dir);

// The command-line form: `E1 E2` (two files) or `DIR` (one directory of pairs).
std::vector<PairFiles> epochPairsFromArguments(const std::vector<std::string>& inputs);

// A tile too few points to train on: a pair whose edge lies on a multiple of the tile size
// leaves a column or row of tiles holding a point or two each (`dc3dcd tile`: x = the east edge),
// nothing to learn from and too small for the pair checks (overlap, ground).
struct SliverTile {
  PairFiles files;
  std::uint64_t points1 = 0, points2 = 0;  // as the files' headers say
  std::uint64_t least = 0;                 // the points each epoch needed
};
struct TileSelection {
  std::vector<PairFiles> kept;  // in the given order
  std::vector<SliverTile> slivers;
};
// The tiles of a directory of pairs parted into those to train on and the slivers: tiles with
// fewer points in either epoch than 1 % of the largest tile's (in either epoch) or than 100,
// counted from the headers (pointCountOf). One tile alone is no sliver (as a pair E1 E2 is not).
TileSelection separateSliverTiles(const std::vector<PairFiles>& tiles);

// `<dir>/<tile><suffix>` after creating `dir` (e.g. suffix ".las", "_stats.json").
std::string tileOutputPath(const std::string& dir, const std::string& tile, const std::string& suffix);

// One tile's file of per-point values (cluster ids or labels).
struct TileFile {
  std::string name, path;
};

// The per-tile result files of a directory (what `predict DIR` writes): text columns (.txt) and
// clouds (.las, .laz, .ply), each named by its file name without the extension; a tile with a text
// column and a cloud is read from the text column. Sorted by name; throws Error naming the
// directory when it holds none.
std::vector<TileFile> perTileFiles(const std::string& dir);

// The ground truth of a directory of tiles: a directory of pairs (findEpochPairs), each tile's
// epoch 2 (its label attribute is read), or a directory of per-tile text files `<tile>.txt` (one
// holding text files and no point cloud). Sorted by name.
std::vector<TileFile> truthFilesByTile(const std::string& dir);

// The file of each tile of `names`, in that order; throws Error naming the first tile that
// `files` (found in `where`, called `what`: "truth") lacks.
std::vector<TileFile> filesForTiles(const std::vector<std::string>& names, const std::vector<TileFile>& files,
                                    const std::string& where, const std::string& what);

// Per-point values of each tile of `files` (readPerPointValues with `attribute`), checked against
// `expectedCounts` when given (one per tile); throws Error naming the tile, its file and both counts.
std::vector<std::vector<std::int32_t>> readTileValues(const std::vector<TileFile>& files, const std::string& attribute,
                                                      const std::vector<std::size_t>& expectedCounts = {});

// `dc3dcd eval --pred DIR --truth DIR`: the cluster ids of every tile of `predDir` (perTileFiles)
// with the labels of the same tile in `truthDir` (truthFilesByTile), matched by tile name. Throws
// Error naming a tile missing on one side, or whose prediction and truth differ in length.
std::vector<TileLabels> readTileLabels(const std::string& predDir, const std::string& truthDir,
                                       const std::string& predAttribute, const std::string& truthAttribute);

}  // namespace dc3dcd
