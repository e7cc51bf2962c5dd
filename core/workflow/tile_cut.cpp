#include "workflow/tile_cut.h"

#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "workflow/streamed_pair.h"

namespace dc3dcd {

namespace fs = std::filesystem;

namespace {

void requireNewOrEmptyDirectory(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throwFileError(dir, "exists and is not a directory");
  if (!fs::is_empty(dir, ec))
    throwFileError(dir, "is not empty: give a new or empty directory (a tile left from another cut would join the set)");
}

// The source's own record layout where a writer can give it back (0-3, 6-8); else the writer's
// choice from the channels.
WriteOptions sourceLayout(const PointCloud& tile) {
  WriteOptions w;
  w.format = FileFormat::Las;
  const int pf = tile.header().pointFormat;
  if ((pf >= 0 && pf <= 3) || (pf >= 6 && pf <= 8)) w.lasPointFormat = pf;
  return w;
}

}  // namespace

TileCutSummary cutPairIntoTileFiles(const std::string& path1, const std::string& path2, double tileSize, double buffer,
                                    const std::string& outDir, Progress& progress) {
  if (!(tileSize > 0) || !std::isfinite(tileSize)) throw UsageError("tile: --tile-size must be a number > 0 (m)");
  if (!(buffer >= 0) || !std::isfinite(buffer)) throw UsageError("tile: --buffer must be a number >= 0 (m)");
  if (!StreamedPair::canStream(path1, path2))
    throw UsageError("tile: both epochs must be LAS or LAZ files (" + path1 + ", " + path2 +
                     "); convert other formats first (dc3dcd convert)");
  requireNewOrEmptyDirectory(outDir);
  SubProgress plan(progress, 0.0, 0.1), cut(progress, 0.1, 1.0);
  const StreamedPair pair(path1, path2, tileSize, false, FeatureOptions{}, plan);
  TileCutSummary summary;
  summary.sourcePoints1 = inspectLas(path1).pointCount;
  summary.sourcePoints2 = inspectLas(path2).pointCount;
  const std::vector<PlanTile>& tiles = pair.tiles();
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    const PlanTile& tile = tiles[t];
    SubProgress step(cut, double(t) / double(tiles.size()), double(t + 1) / double(tiles.size()));
    SubProgress read(step, 0.0, 0.7), write(step, 0.7, 1.0);
    PointCloud e[2];
    for (int k = 0; k < 2; ++k) {
      SubProgress r(read, 0.5 * k, 0.5 * (k + 1));
      e[k] = pair.epochWindow(k, tile, buffer, r);
    }
    if (e[0].empty() || e[1].empty()) {
      const int empty = e[0].empty() ? 1 : 2;
      summary.skipped.push_back({tile.name, empty, e[2 - empty].size()});
      continue;
    }
    const std::string dir = (fs::path(outDir) / tile.name).string();
    fs::create_directories(dir);
    TileCutSummary::Tile out{tile.name, (fs::path(dir) / "epoch1.las").string(), (fs::path(dir) / "epoch2.las").string(),
                             e[0].size(), e[1].size()};
    SubProgress w1(write, 0.0, 0.5), w2(write, 0.5, 1.0);
    writeCloud(e[0], out.epoch1, sourceLayout(e[0]), w1);
    writeCloud(e[1], out.epoch2, sourceLayout(e[1]), w2);
    summary.written.push_back(std::move(out));
  }
  if (summary.written.empty())
    throw Error("tile: no tile of " + std::to_string(tileSize) + " m holds points of both " + path1 + " and " + path2);
  return summary;
}

double trainingTileSize(std::uint64_t points2, const Box3d& box2) {
  if (points2 <= kWholeTrainingPoints) return 0;
  const double w = box2.max.x() - box2.min.x(), h = box2.max.y() - box2.min.y();
  const double area = std::isfinite(w * h) ? std::max(1.0, w * h) : 1.0;
  const double side = std::sqrt(kTrainingTilePoints * area / double(points2));
  return std::max(100.0, 50.0 * std::ceil(side / 50.0));
}

}  // namespace dc3dcd
