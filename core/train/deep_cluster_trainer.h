// The DC3DCD deep-clustering loop (reference-method.md §4), on a CylinderDataset of one or several
// tiles. Every epoch:
//   1. eval-mode pass over the grid cylinders (shuffled) → the 64-d head feature of every epoch-2
//      dl0 point occurrence; mini-batch k-means on them (full k-means on the first chunk, then
//      count-weighted running means per chunk, a fresh k-means seed per epoch); with
//      training.clusterCylinders, on a random sample of that many grid cylinders, drawn afresh
//      every epoch (the pass then takes the same time whatever the area);
//   2. pseudo-label per dl0 point by integer votes over the cylinders that cover it (a sampled
//      pass: the points outside the sample get none, −1, and are left out of this epoch; the features
//      of pass 1 are kept for this while they fit `maxCachedFeatureBytes`, else a second pass);
//   3. loss weights sqrt(mean/n_k), normalised; empty clusters weight 0 (counted);
//   4. prototype layer ← the L2-normalised centroids (frozen);
//   5. one training epoch: pseudo-label-balanced, augmented cylinders, weighted NLL + L2, SGD,
//      learning rate lr · γ^e in epoch e (1-based: the reference's scheduler steps after the
//      first iteration of epoch 1 already).
// Supervised training (train --supervised, refine) is the same loop with another label source:
// the classes come from TrainerOptions::classLabelsPerTile (truth given explicitly by the command
// or the analyst's session, fixed for the run), the network has a classifier head, and each epoch
// is step 5 alone, with class weights sqrt(mean/n_c) over the labelled dl0 points, cylinders drawn
// balanced over the classes, and optional per-point weights (refine: the cluster margin). With
// monitoring truth, the classes predicted after each epoch are scored (never used for training).
// A checkpoint is written atomically after every epoch; resume() continues from it and gives
// exactly the result of an uninterrupted run with the same seed and thread count. Cancelling
// (Progress) between steps throws Cancelled and leaves the last complete checkpoint intact.
//
// Departures from the reference, and why:
// * All randomness derives from one seed (k-means seeds, cylinder order, training draws,
//   augmentation, dropout, kernel rotations); the reference seeds nothing (§4.10).
// * When the first k-means chunk holds fewer rows than K, further chunks are added to it until it
//   has K (faiss would fail); a pass with fewer than K rows in all is an Error that says so.
// * Points no grid cylinder covers take the pseudo-label of the nearest covered point instead of
//   cluster 0 (which would teach cluster 0 arbitrary points); they are counted in the log.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/progress.h"
#include "common/rng.h"
#include "data/cylinder_dataset.h"
#include "eval/class_schema.h"
#include "nn/change_segmentation_model.h"
#include "nn/model_config.h"
#include "train/epoch_record.h"

namespace dc3dcd {

struct TrainerOptions {
  ModelConfig config;                 // network, data geometry and schedule (preset + overrides)
  std::uint64_t seed = kDefaultSeed;
  std::string checkpointPath;         // written after every epoch; empty = no checkpoint
  // Ground truth for monitoring only: per tile, one label id per RAW epoch-2 point (the cloud the
  // tile was built from), ids of `truthSchema`. Empty = no monitoring.
  std::vector<std::vector<std::int32_t>> truthPerTile;
  ClassSchema truthSchema = ClassSchema::urb3dcd();
  // DC3DCD-V2 (EFS only): per tile, y_sim in [0, 1] per epoch-2 DL0 point (1 = unchanged, e.g.
  // the share of a voxel's raw points that C2C + Otsu call unchanged). Empty = plain DC3DCD.
  // The loss becomes 0.5 · NLL_W + 0.5 · mean(0.5 · y_sim · ‖F‖²) (trainStep).
  std::vector<std::vector<float>> similarityPerTile;
  // Supervised: per tile, the class index (0..C−1 of the classifier head) of every epoch-2 dl0
  // point, −1 = no label (left out of the loss and of the cylinder draw). Empty = DC3DCD.
  std::vector<std::vector<std::int32_t>> classLabelsPerTile;
  // Supervised: per tile and dl0 point, a weight >= 0 on its loss term; empty = 1 everywhere.
  std::vector<std::vector<float>> pointWeightsPerTile;
  int batchWorkers = 1;               // threads building batches beside the network
  // Data-parallel training (mpirun; optional, must outlive the trainer): this process is one
  // rank of `ranks`, holding its own tiles. Each rank draws its share of every step's batch from
  // its tiles and the gradients are averaged (SgdSettings::ranks); each epoch's clustering pass
  // takes the rank's share of the sample (proportional to its grid cylinders), k-means runs
  // across the ranks (the same centroids everywhere), the loss weights come from the counts of
  // all ranks, and the ranks' weights are compared after every epoch (an Error if they differ).
  // The pseudo-labels, the monitoring and the checkpoint are each rank's own tiles'.
  // Null or one rank: training as one process, bit for bit.
  Collectives* ranks = nullptr;
  // With ranks: every rank holds the same tiles (fewer tiles than ranks, e.g. one pair). The
  // clustering sample, drawn alike on every rank, is then split by position, each rank voting
  // on its part only (the points outside it have no pseudo-label there, −1).
  bool sharedTiles = false;
  std::size_t maxCachedFeatureBytes = std::size_t(1) << 30;
  // Called after every completed (and checkpointed) epoch with the whole log so far (resumed
  // epochs included): the CLI prints the last line and rewrites its log files, the studio plots.
  std::function<void(const std::vector<EpochRecord>&)> onEpoch;
};

struct TrainingResult {
  std::vector<EpochRecord> log;                      // every epoch, resumed ones included
  std::vector<std::vector<std::int32_t>> pseudoLabels;  // last epoch's, per tile and dl0 point (−1: outside a sample)
  int resumedFromEpoch = 0;                          // epochs taken from the checkpoint
  // training.closingClustering: the clustering after the last epoch (its pseudo-labels are
  // `pseudoLabels`, its monitoring scores here; no training fields).
  std::optional<EpochRecord> closing;
};

class DeepClusterTrainer {
 public:
  // The dataset must have been built with the options of `options.config` (dl0, radius, grid,
  // input features); its tiles must outlive the trainer. Throws Error on a mismatch.
  // `initial` (optional): the network to start from instead of a fresh one from the seed (refine
  // starts from a DC3DCD model given a classifier head); it must have the architecture of
  // options.config.
  DeepClusterTrainer(CylinderDataset& data, TrainerOptions options, ChangeSegmentationModel* initial = nullptr);
  ~DeepClusterTrainer();

  // Fresh network from the seed (or, with resume, the state of the checkpoint), then epochs until
  // config.training.epochs. Throws Cancelled when asked, Error on bad data.
  TrainingResult train(bool resume, Progress& progress = noProgress());

  ChangeSegmentationModel& model() { return model_; }

 private:
  EpochRecord runEpoch(int epoch, Progress& progress);
  void clusterAndLabel(int epoch, EpochRecord& record, Progress& progress);
  void trainOneEpoch(int epoch, EpochRecord& record, Progress& progress);
  void monitor(EpochRecord& record) const;
  bool supervised() const { return !options_.classLabelsPerTile.empty(); }
  bool parallel() const { return options_.ranks && options_.ranks->size() > 1; }
  // Element-wise sums over the ranks (the values themselves alone).
  void sumOverRanks(std::vector<double>& values) const;
  void requireSameWeights(int epoch) const;
  // training.kmeansChangeBalance is on and the network takes the change context it needs.
  bool changeBalanced() const;
  // Each epoch-2 dl0 row's change-context cell (cluster/change_balance.h), appended to `cells`.
  void appendChangeCells(const NetworkBatch& batch, std::vector<std::uint8_t>& cells) const;
  // This rank's grid cylinders for the clustering pass of `epoch`, in pass order, only those of
  // the `working` tiles where given (workingTiles); `sampled`: the pass is a sample of the grid
  // (of all ranks' grids).
  std::vector<std::size_t> clusteringOrder(int epoch, const std::vector<std::uint32_t>& working, bool& sampled) const;
  // A streamed dataset: `order` cut into one pass per tile, and the tiles the SGD steps of `epoch`
  // draw from (at most the resident capacity, chosen by the epoch seed, or the last of the
  // `working` window), whose passes come last.
  std::vector<std::vector<std::size_t>> passesByTile(int epoch, const std::vector<std::size_t>& order,
                                                     const std::vector<std::uint32_t>& working,
                                                     std::vector<std::uint32_t>& drawTiles) const;
  // A streamed dataset of one process (R of T tiles resident), a training epoch with a sampled
  // pass: the tiles its sample and steps are drawn from, a window over the tiles in an order of
  // the seed that moves by a quarter of R each epoch, at least R tiles and enough for the
  // sample. Epoch e keeps most of epoch e − 1's tiles resident, so about R/4 are read again
  // instead of nearly every tile (4 km² at R = 12 of 30: 24 loads an epoch). In window order:
  // the kept tiles first, so the least recently used that a new one releases is one left behind.
  // Empty otherwise (every tile: the closing clustering, a dataset held whole, mpirun).
  std::vector<std::uint32_t> workingTiles(int epoch) const;
  void useClassLabels();
  void monitorPredictions(EpochRecord& record);
  std::string labelChecksum() const;
  void saveCheckpoint(int epochsDone) const;
  int loadCheckpoint();

  CylinderDataset& data_;
  TrainerOptions options_;
  ChangeSegmentationModel model_;
  std::vector<EpochRecord> log_;
  std::vector<std::vector<std::int32_t>> labels_, previousLabels_;  // per tile, per dl0 point
  std::vector<float> weights_;  // K loss weights of the current epoch
};

// Per dl0 point of `tile`, the class of its raw epoch-2 points (`rawClass`: class index or −1 per
// raw point): the majority among the labelled ones (ties to the smallest index), −1 when none is
// labelled; with `rawWeight` (one per raw point, or empty), `dl0Weight` receives the mean weight
// of the raw points that carry the voxel's class.
std::vector<std::int32_t> dl0ClassLabels(const DatasetTile& tile, const std::vector<std::int32_t>& rawClass,
                                         const std::vector<float>& rawWeight = {},
                                         std::vector<float>* dl0Weight = nullptr);

// Builds the dataset options of a preset (dl0, radius, grid centres, input features).
DatasetOptions datasetOptionsFor(const ModelConfig& config);

// The learning rate of epoch `epoch` (1-based): lr · γ^epoch.
double learningRateOfEpoch(const TrainingConfig& t, int epoch);

}  // namespace dc3dcd
