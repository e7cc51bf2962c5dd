// dc3dcd tile E1 E2 --tile-size S [--buffer B] -o DIR: one big LAS/LAZ pair cut into a directory of
// tile pairs (DIR/<x0>_<y0>/epoch1.las, epoch2.las) for train DIR, predict MODEL DIR, eval and
// baseline; the tiles of predict --tile-size, one tile in memory at a time (workflow/tile_cut.h).
#include <cstdio>

#include "cli_support.h"
#include "common/log.h"
#include "workflow/tile_cut.h"

namespace dc3dcd::cli {

void registerTile(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "tile", "Cut one LAS/LAZ pair into a directory of tile pairs (DIR/<x0>_<y0>/epoch1.las, epoch2.las), a tile "
              "in memory at a time: the tiles of predict --tile-size");
  struct Opts {
    std::string epoch1, epoch2, out;
    double tileSize = 0, buffer = 0;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("epoch1", o->epoch1, "Epoch 1, LAS or LAZ")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->epoch2, "Epoch 2, LAS or LAZ")->required()->check(CLI::ExistingFile);
  cmd->add_option("--tile-size", o->tileSize,
                  "Side of the square tiles, m, aligned on its multiples (tiles named <x0>_<y0>, as predict "
                  "--tile-size names them); only tiles holding epoch-2 points are written")
      ->required();
  cmd->add_option("--buffer", o->buffer,
                  "Points within this many m around a tile are written with it (0: every point in exactly one tile)")
      ->capture_default_str();
  cmd->add_option("-o,--out", o->out, "Output directory, new or empty: one sub-folder per tile")->required();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("tile");
      const TileCutSummary s = cutPairIntoTileFiles(o->epoch1, o->epoch2, o->tileSize, o->buffer, o->out, bar);
      std::size_t points[2] = {0, 0};
      for (const TileCutSummary::Tile& t : s.written) {
        std::printf("tile %s: %zu epoch-1 and %zu epoch-2 points\n", t.name.c_str(), t.points1, t.points2);
        points[0] += t.points1;
        points[1] += t.points2;
      }
      for (const TileCutSummary::Skipped& t : s.skipped)
        logWarning("tile " + t.name + ": epoch " + std::to_string(t.emptyEpoch) +
                   " has no point within the tile and its buffer; skipped (" + std::to_string(t.otherPoints) +
                   " epoch-" + std::to_string(3 - t.emptyEpoch) + " points there not written)");
      std::printf("wrote %zu tile pairs of %g m (buffer %g m) under %s: %zu epoch-1 and %zu epoch-2 points%s\n",
                  s.written.size(), o->tileSize, o->buffer, o->out.c_str(), points[0], points[1],
                  o->buffer > 0 ? " (a buffer point counted in every tile that holds it)" : "");
      if (o->buffer > 0) return;
      // The tiles are epoch 2's (as predict --tile-size's): epoch-1 points elsewhere have no pair.
      std::size_t skipped1 = 0;
      for (const TileCutSummary::Skipped& t : s.skipped) skipped1 += t.emptyEpoch == 2 ? t.otherPoints : 0;
      const std::uint64_t outside = s.sourcePoints1 - points[0] - skipped1;
      if (outside > 0)
        logWarning(o->epoch1 + ": " + std::to_string(outside) + " of " + std::to_string(s.sourcePoints1) +
                   " points lie in no tile holding epoch-2 points; not written");
    });
  });
}

}  // namespace dc3dcd::cli
