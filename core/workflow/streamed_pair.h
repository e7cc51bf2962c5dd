// A pair too large to hold, read from its LAS/LAZ files a block at a time (io/las.h scanLas),
// never whole. Made once: one pass over both files for their boxes (the whole pair's origin),
// and, where the input features are wanted, two passes per epoch for its DTM — the SMRF surface
// from the campaign's minimum-z raster, then the raster of its ground points: the DTM the whole
// pair's f8 uses, cell for cell. Then any tile's window on demand: a scan of both files that keeps
// the points within the tile and a buffer, with the 10 features computed on the window and a
// margin around it. Those are the points, offsets and features (to their float sums' order) that
// the whole pair read, featured and cut gives (cloud/pair_tiles.h): so a tile predicted from the
// stream gets the whole pair's clusters.
//
// A mosaic — a campaign given as tiles, several files per epoch — streams as one pair: the files
// of an epoch are read in their order as if they were one file (the same channels and scale, the
// same CRS), so that a given tile predicted in a window that reaches into its neighbours gets the
// clusters of the campaign read whole (predict DIR, fileWindow), but for the rounding of float
// sums over points that come tile by tile rather than in the whole file's order.
//
// What stays in memory besides the window: the DTM rasters (9 bytes per m² per epoch at the 1 m
// cell) and the tile list. While one epoch's DTM is built: its minimum-z raster (float, 4 bytes per
// m²), its SMRF ground test (smrfGroundBandInStrips: 8), and SMRF's working rasters (~55 bytes per
// cell) for one strip of rows and its halo at a time (~4M cells, ~250 MB; more where an empty area
// or a building reaches past the halo), not for the whole pair as before (~52 bytes per m²).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "features/change_context.h"
#include "cloud/pair_tiles.h"
#include "common/error.h"
#include "common/progress.h"
#include "features/hand_crafted.h"

namespace dc3dcd {

// The files of a mosaic's epoch cannot be read as one cloud (channels or scale differ, or the
// tiles' epoch-2 points overlap in plan).
class MosaicMismatch : public Error {
 public:
  using Error::Error;
};

class StreamedPair {
 public:
  // True when both files are LAS or LAZ (what can be streamed).
  static bool canStream(const std::string& path1, const std::string& path2);
  // The same for every file of a mosaic.
  static bool canStream(const std::vector<std::string>& files1, const std::vector<std::string>& files2);

  // The passes over both files: the tiles of `tileSize` m (planTiles), and with `features` the
  // two epochs' DTMs. Throws Error naming the file (unreadable, empty, no overlap, CRS differ, a
  // grid finer than float32).
  StreamedPair(std::string path1, std::string path2, double tileSize, bool features,
               const FeatureOptions& options = {}, Progress& progress = noProgress());
  // A mosaic: each epoch's files in their order. tileSize 0: no tile grid (tiles() empty; the
  // windows of given tiles are asked for). Also throws MosaicMismatch when two files of an epoch
  // differ in channels or scale, or two epoch-2 files overlap in plan (they cannot be one cloud).
  // `dtmArea` (absolute, plan; optional): the DTMs are built over it alone, from the blocks that
  // meet it (a tile's neighbourhood), not over the files' whole extent.
  StreamedPair(std::vector<std::string> files1, std::vector<std::string> files2, double tileSize, bool features,
               const FeatureOptions& options = {}, Progress& progress = noProgress(), const Box3d* dtmArea = nullptr);

  // With the features on, window() adds the change context (features/change_context.h) to both
  // epochs too, computed over the read margin so that a tile's points get the whole pair's values.
  void setChangeContext(bool on, const ChangeContextOptions& options = {}) {
    changeContext_ = on;
    contextOptions_ = options;
  }

  const std::vector<PlanTile>& tiles() const { return tiles_; }
  const Eigen::Vector3d& origin() const { return origin_; }

  // Both epochs within `buffer` m of the tile (the whole pair's origin and point order), each
  // with f0..f9 when the features are on; cutTile(window, tile, buffer) gives what it gives on
  // the whole pair. Throws Error when an epoch has no point there.
  // With `fileOf2`: per epoch-2 point of the window, the index of the file it came from.
  // With `pointOf2`: its index in that file.
  EpochPair window(const PlanTile& tile, double buffer, Progress& progress = noProgress(),
                   std::vector<std::uint32_t>* fileOf2 = nullptr, std::vector<std::uint32_t>* pointOf2 = nullptr) const;
  // A mosaic's given tile `file` (its epoch-2 file) with `buffer` m of its neighbours around it:
  // window() over the square on its points (a centimetre wider, so that those on its east and
  // north edges are inside); `core2` gets the window's epoch-2 points of that file, which are all
  // of them, in file order.
  EpochPair fileWindow(std::size_t file, const std::string& name, double buffer, std::vector<std::uint32_t>& core2,
                       Progress& progress = noProgress()) const;
  // A given tile too large for one window, window by window: the squares of `size` m from the
  // south-west corner of its epoch-2 points that hold some of them, each with how many (a scan of
  // the file; points a rounding past its first pass's box are in the edge cells).
  struct FileCell {
    PlanTile tile;
    std::size_t points = 0;
    std::size_t index = 0, nx = 0, ny = 0;  // row-major in the tile's nx × ny cells
  };
  // `visit` (if set) sees each block of the scan (as scanLas reads it, rebased on the origin).
  std::vector<FileCell> fileCells(std::size_t file, double size, Progress& progress = noProgress(),
                                  const std::function<void(const PointCloud&)>& visit = {}) const;
  // window() over one of them with `buffer` m around it; `core2` gets the window's epoch-2 points
  // of `file` inside the cell, in file order, and `at` their indices in the file. Throws Error
  // when they are not the cell's count.
  EpochPair fileCellWindow(std::size_t file, const FileCell& cell, double buffer, std::vector<std::uint32_t>& core2,
                           std::vector<std::uint32_t>& at, Progress& progress = noProgress()) const;
  // Epoch 2's file `file`: its points' absolute box and how many points it holds (first pass).
  const Box3d& fileBox2(std::size_t file) const { return fileBoxes_[1].at(file); }
  std::size_t filePoints2(std::size_t file) const { return filePoints_[1].at(file); }

  // Epoch `epoch`'s (0, 1) points within `buffer` m of the tile as the file holds them (no
  // features), in file order on the pair's origin; empty when it has none there (`dc3dcd tile`).
  PointCloud epochWindow(int epoch, const PlanTile& tile, double buffer, Progress& progress = noProgress()) const;

  // For run records: streamed, the margin, the DTM sizes.
  nlohmann::json record() const;
  // Each block of a file (its first point, its absolute box) from the first pass, by first point.
  using BlockBoxes = std::vector<std::pair<std::size_t, Box3d>>;

 private:
  // The points of epoch `epoch` (0, 1) with absolute x, y in [x0, x1) × [y0, y1), rebased on the
  // origin; `fileOf` (optional) gets each point's file.
  // `pointOf` (optional) its index in the file.
  PointCloud readWindow(int epoch, double x0, double y0, double x1, double y1, Progress& progress,
                        std::vector<std::uint32_t>* fileOf = nullptr, std::vector<std::uint32_t>* pointOf = nullptr) const;
  // Every block of every file of epoch `epoch`, in order (the pair's point order); with `area`,
  // only the files and blocks whose boxes meet it.
  void scanEpoch(int epoch, const std::function<void(PointCloud&)>& visit, Progress& progress,
                 const Box3d* area = nullptr) const;
  // Whether the block of epoch `epoch`'s file `file` that starts at point `at` may hold points in
  // the absolute plan rectangle [x0, x1) × [y0, y1) (its first-pass box, a metre wider).
  bool blockMeets(int epoch, std::size_t file, std::size_t at, double x0, double y0, double x1, double y1) const;

  std::vector<std::string> files_[2];
  std::string path1_, path2_;  // the epochs' names in messages: the file, or the first file and how many more
  bool features_;
  bool changeContext_ = false;
  ChangeContextOptions contextOptions_;
  FeatureOptions options_;
  Eigen::Vector3d origin_;
  Box3d pairBox_;  // absolute, both epochs
  std::vector<PlanTile> tiles_;
  std::vector<DtmRaster> dtm_;  // epoch 1, epoch 2 (features on)
  std::vector<BlockBoxes> blocks_[2];  // per epoch, per file
  std::vector<Box3d> fileBoxes_[2];    // per epoch, per file
  std::vector<std::size_t> filePoints_[2];  // per epoch, per file
  PointCloud heads_[2];             // each file's channels and header, no points, on the origin
};

}  // namespace dc3dcd
