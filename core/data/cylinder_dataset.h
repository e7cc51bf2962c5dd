// The cylinder-pair dataset over one or several tiles (EpochPairs): the dl0 clouds of both epochs
// (gridSubsample at d, §1.3) with the voxel maps back to the raw points, the 2-D cylinder trees,
// the current (pseudo-)labels of epoch 2, and the two ways of producing NetworkBatches:
// * training (§1.4 mode 1, §1.7): centres drawn label-balanced from the r/10 candidates of the
//   current pseudo-labels, augmented (rotation + jitter);
// * the k-means / pseudo-label / prediction passes (§1.4 mode 2): the regular r/2 grid, no
//   augmentation, every (non-empty) centre once, in a given order.
// Batches are pure functions of (seed, batch index) and the dataset state, so worker threads
// can build them in any order (data/batch_queue.h) and the result does not depend on timing.
// Not thread-safe against setPseudoLabels(): update labels only while no batch is being built.
//
// Where this departs from the reference (reference-method.md §1.4, §4.10), and why:
// * Grid centres whose cylinder lacks one epoch are dropped once, up front, and counted
//   (skippedGridCylinders, logged per tile). The reference instead substitutes the next grid
//   centre, i.e. visits that one twice: for k-means that double-weights a cylinder's points and
//   for prediction it adds a second, identical vote — both accidents, not design.
// * Training draws whose cylinder lacks one epoch are redrawn from the same stream (counted in
//   redrawnTrainingCylinders); the reference has no guard and fails.
// * Every batch has its own stream deriveSeed(seed, batchIndex): the reference reseeds each
//   loader worker with its id every epoch, so rotation angles repeat across epochs.
// * The label-balanced draw runs over the candidates of all tiles at once, as the reference does
//   (a streamed dataset: over the candidates of the tiles named in setPseudoLabels).
//
// Streamed tiles (addStreamedTile, ResidencyLimits): a tile's dl0 clouds, features and trees are
// loaded on demand through its loader and released least recently used beyond the limits; only
// a small index stays per tile (name, grid cylinders, its r/10 candidate voxels and each epoch-2
// dl0 point's voxel and label: ~8 B per dl0 point). A batch holds the tiles it cuts from while
// it is built, so a tile is never freed under it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "features/change_context.h"
#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "data/cylinder_pair.h"
#include "data/network_batch.h"
#include "geometry/cylinder.h"

namespace dc3dcd {

struct DatasetOptions {
  float firstGridSize = 1.0f;    // d (Urb3DCD 1 m, AHN 0.5 m)
  float cylinderRadius = 50.0f;  // r (Urb3DCD 50 m, AHN 25 m; CPU preset 20 m)
  bool handCraftedFeatures = false;  // input [1, f0..f9] instead of [1]
  bool changeContext = false;        // with it: [1, f0..f9, the 5 change-context channels]
  ChangeContextOptions changeContextOptions;  // which channels those are (their names)
  // Epoch-2 attribute giving the initial labels (majority inside the dl0 voxels); absent → no
  // labels until setPseudoLabels() (training candidates then all carry label 0).
  std::string labelAttribute = "label_ch";
  GridCentreMode gridMode = GridCentreMode::PerVoxel3D;
  float gridSpacing = 0;  // m between grid centres; 0 = r/2 (the reference)
  bool referenceCentreIndexing = false;  // BalancedCentreDraw's floor(u·(n_k − 1)) quirk
  // Training draws whose cylinder lacks one epoch are redrawn (the reference has no guard there)
  // up to this many times per slot before giving up with an Error.
  int maxRedraws = 1000;
  AugmentOptions augmentation;
};

// The point channels a dataset reads from its pairs, after the constant 1 of the input: f0..f9,
// then the change context (none without hand-crafted features). With the label attribute, all a
// tile is built from: a loader may drop the rest before it computes them.
std::vector<std::string> datasetInputChannels(const DatasetOptions& options);

// One tile: everything the pipeline needs from an EpochPair, kept after the raw clouds are gone.
struct DatasetTile {
  std::string name;
  PointCloud dl0First, dl0Second;           // the dl0 clouds (same origin as the pair)
  std::vector<std::uint32_t> voxelOfRaw1, voxelOfRaw2;  // raw point → its dl0 point
  std::vector<float> handCrafted1, handCrafted2;        // [n_dl0, 10] when features are used
  std::unique_ptr<CylinderSampler> sampler;  // 2-D trees on the dl0 clouds
  // Estimated bytes held (clouds, maps, features, trees): what ResidencyLimits::bytes counts.
  std::size_t residentBytes() const;
};

// The pair of a streamed tile, loaded again whenever the tile is needed and not resident: the
// same points each time (with the input features when the dataset uses them).
using TilePairLoader = std::function<EpochPair(Progress&)>;

// How many streamed tiles may be resident at once (0: no limit): at most `tiles`, and while
// tiles are added, as many as fit in `bytes` (at least one). The count reached when `bytes`
// first forces a release is the limit from then on, so training sees a fixed number.
struct ResidencyLimits {
  std::size_t tiles = 0;
  std::size_t bytes = 0;
};

// A cylinder to cut: tile + centre (in that tile's offset frame).
struct CylinderRef {
  std::uint32_t tile = 0;
  CylinderCentre centre;
};

class CylinderDataset {
 public:
  static constexpr int kHandCraftedChannels = 10;
  // Per-point input columns after the constant 1: f0..f9, then the change context where taken.
  int handCraftedChannels() const;

  CylinderDataset(DatasetOptions options, PyramidSpec spec);
  CylinderDataset(const CylinderDataset&) = delete;
  CylinderDataset& operator=(const CylinderDataset&) = delete;

  // Subsamples both epochs at d and indexes them. Throws Error naming the tile when features are
  // requested and a channel f0..f9 is missing.
  void addTile(const EpochPair& pair, const std::string& name, Progress& progress = noProgress());
  // Loads the tile once to index it; later loads go through `loader` (see ResidencyLimits). The
  // training draw of streamed tiles is built by setPseudoLabels.
  void setResidencyLimits(ResidencyLimits limits) { limits_ = limits; }
  void addStreamedTile(const std::string& name, TilePairLoader loader, Progress& progress = noProgress());
  // The most tiles resident at once (tileCount() without a limit) and whether that is fewer than
  // all: training must then take the tiles a few at a time (DeepClusterTrainer).
  std::size_t residentCapacity() const { return std::min(capacity_, tiles_.size()); }
  bool streamed() const { return residentCapacity() < tiles_.size(); }
  // Estimated bytes of the resident tiles (DatasetTile::residentBytes).
  std::size_t residentBytes() const;
  // Loads of streamed tiles after their indexing (all threads together).
  std::size_t tileLoads() const { return loads_.load(); }

  const DatasetOptions& options() const { return options_; }
  const PyramidSpec& spec() const { return spec_; }
  int featureChannels() const { return 1 + handCraftedChannels(); }
  std::size_t tileCount() const { return tiles_.size(); }
  // A resident tile (every tile of a dataset that is not streamed); throws Error otherwise.
  const DatasetTile& tile(std::size_t t) const;
  // What the index keeps of every tile, resident or not.
  const std::string& tileName(std::size_t t) const { return tiles_.at(t).name; }
  std::size_t dl0Points2(std::size_t t) const { return tiles_.at(t).dl0Points2; }
  // Current (pseudo-)label per epoch-2 dl0 point of tile t, or empty.
  const std::vector<std::int32_t>& labels2(std::size_t t) const { return tiles_.at(t).labels2; }

  // ---- labels ----
  // Replaces the labels of every tile (one per epoch-2 dl0 point each) and rebuilds the balanced
  // training draw (§4.6: after every clustering step). A label −1 means "no label" (supervised
  // training on part of the points): candidates whose majority is −1 are never drawn.
  // `drawTiles` (a streamed dataset): the draw is over these tiles' candidates only; empty = all.
  void setPseudoLabels(std::vector<std::vector<std::int32_t>> labelsPerTile,
                       std::vector<std::uint32_t> drawTiles = {});
  bool hasLabels() const;
  // The global draw over the candidates of all tiles (throws Error when there is none).
  const BalancedCentreDraw& trainingDraw() const;

  // ---- training ----
  // batchSize cylinders drawn with Rng(deriveSeed(seed, batchIndex)), augmented.
  NetworkBatch trainingBatch(std::uint64_t seed, std::uint64_t batchIndex, int batchSize) const;
  // Training draws rejected so far because one epoch was empty (all threads together).
  std::size_t redrawnTrainingCylinders() const { return redrawn_.load(); }

  // ---- grid passes ----
  // Non-empty regular-grid cylinders of all tiles, tile by tile, each tile's in grid-key order
  // (x-major: spatial order, what the streaming PredictionAccumulator wants).
  const std::vector<CylinderRef>& gridCylinders() const { return grid_; }
  // Grid centres dropped because one epoch had no point in their cylinder.
  std::size_t skippedGridCylinders() const { return gridSkipped_; }
  // Batch `batchIndex` of the grid cylinders listed in `order` (indices into gridCylinders(),
  // e.g. a shuffled permutation for the k-means pass); the last batch may be shorter.
  NetworkBatch gridBatch(const std::vector<std::size_t>& order, std::uint64_t batchIndex, int batchSize) const;
  static std::size_t batchCount(std::size_t cylinders, int batchSize);
  // Per epoch-2 dl0 point of tile t: how many grid cylinders contain it (what the streaming
  // accumulator needs to finalise a point once its last covering cylinder is done).
  std::vector<std::uint16_t> gridCoverCounts(std::size_t t) const;
  // The same over the grid cylinders of tile t that hold at least one of the epoch-2 dl0 points
  // flagged in `wanted` (one flag per dl0 point of the tile: a cut tile's core), listed in `kept`
  // (indices into gridCylinders(), in its order): the cylinders that a core point's prediction
  // sums, none of those that cover the buffer alone.
  std::vector<std::uint16_t> gridCoverCounts(std::size_t t, const std::vector<char>& wanted, std::vector<std::size_t>& kept) const;

  // ---- one cylinder / one batch ----
  // Cuts one pair; augmented when `rng` is given. Throws Error when one epoch is empty.
  CylinderPair cylinderPair(const CylinderRef& ref, Rng* rng) const;
  NetworkBatch batchOf(const std::vector<CylinderRef>& cylinders, Rng* rng) const;

 private:
  // One tile's index entry; `resident` is null while a streamed tile is released.
  struct TileEntry {
    std::string name;
    std::size_t dl0Points2 = 0;
    std::vector<std::int32_t> labels2;  // current (pseudo-)label per epoch-2 dl0 point, or empty
    CandidateVoxels candidates;         // r/10 voxels of epoch 2 (training candidates)
    TilePairLoader loader;              // empty: added whole, never released
    std::shared_ptr<const DatasetTile> resident;
    std::uint64_t lastUse = 0;
  };
  // `epoch1Done` (optional) is called once epoch 1's dl0 is built: a streamed read frees its raw
  // epoch 1 there rather than hold it through epoch 2's.
  std::unique_ptr<DatasetTile> buildTile(const EpochPair& pair, const std::string& name, Progress& progress,
                                         const std::function<void()>& epoch1Done = {}) const;
  void indexTile(std::unique_ptr<DatasetTile> tile, const EpochPair& pair, TilePairLoader loader);
  // The tile, loaded if it is not resident (then the least recently used beyond the capacity is
  // released). Thread-safe.
  std::shared_ptr<const DatasetTile> acquire(std::uint32_t t) const;
  void releaseBeyond(std::size_t capacity, std::uint32_t keep) const;
  std::size_t residentCount() const;
  std::size_t residentBytesLocked() const;
  void rebuildTrainingDraw();
  void addGridCylinders(std::uint32_t t, const DatasetTile& tile);

  DatasetOptions options_;
  PyramidSpec spec_;
  mutable std::vector<TileEntry> tiles_;  // `resident` and `lastUse` change under mutex_
  mutable std::mutex mutex_;
  mutable std::uint64_t useClock_ = 0;
  mutable std::atomic<std::size_t> loads_{0};
  ResidencyLimits limits_;
  std::size_t capacity_ = SIZE_MAX;
  std::vector<std::uint32_t> drawTiles_;
  std::vector<CylinderRef> grid_;
  std::size_t gridSkipped_ = 0;
  std::unique_ptr<BalancedCentreDraw> draw_;
  std::vector<std::uint32_t> drawTile_;  // tile of draw_->candidates()[i]
  mutable std::atomic<std::size_t> redrawn_{0};
};

}  // namespace dc3dcd
