#include "train/deep_cluster_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "cluster/cluster_weights.h"
#include "cluster/streaming_kmeans.h"
#include "common/error.h"
#include "common/freed_memory.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "data/batch_queue.h"
#include "data/prediction_accumulator.h"
#include "eval/clustering_metrics.h"
#include "eval/eval_report.h"
#include "predict/cloud_prediction.h"
#include "predict/grid_pass.h"
#include "train/pseudo_label_votes.h"
#include "cluster/change_balance.h"
#include "features/change_context.h"

namespace dc3dcd {

namespace {

using Clock = std::chrono::steady_clock;

// Independent random streams of one training run, each further split per epoch.
enum Stream : std::uint64_t { kOrderStream = 0x0D0E, kAssignOrderStream = 0xA551, kKMeansStream = 0x4B4D,
                              kTrainStream = 0x7241, kRankStream = 0x52414E4B, kTileStream = 0x54494C45,
                              kBalanceStream = 0x42414C };
std::uint64_t epochSeed(std::uint64_t seed, Stream stream, int epoch) {
  return deriveSeed(deriveSeed(seed, stream), std::uint64_t(epoch));
}

std::vector<std::size_t> shuffledOrder(std::size_t n, std::uint64_t seed) {
  std::vector<std::size_t> order = identityOrder(n);
  Rng rng(seed);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[std::size_t(uniformIndex(rng, i))]);
  return order;
}

std::uint64_t rowId(std::uint32_t tile, std::uint32_t point) { return std::uint64_t(tile) << 32 | point; }

// Maps [0, 1] of one epoch's phase onto the whole run and adds the ETA to the message.
class RunProgress final : public Progress {
 public:
  RunProgress(Progress& parent, int firstEpoch, int epochs) : parent_(parent), first_(firstEpoch), epochs_(epochs) {}
  void setPhase(int epoch, double begin, double end, std::string label) {
    epoch_ = epoch;
    begin_ = begin;
    end_ = end;
    label_ = std::move(label);
  }
  void report(double fraction, const std::string& message) override {
    const double inEpoch = begin_ + (end_ - begin_) * std::clamp(fraction, 0.0, 1.0);
    const double total = (double(epoch_ - 1) + inEpoch) / double(epochs_);
    const double doneHere = (double(epoch_ - first_) + inEpoch) / double(std::max(1, epochs_ - first_ + 1));
    std::string eta;
    const double elapsed = secondsSince(start_);
    if (doneHere > 0.02) {
      const int left = int(std::lround(elapsed * (1.0 - doneHere) / doneHere));
      char buf[48];
      std::snprintf(buf, sizeof buf, ", ETA %d:%02d", left / 60, left % 60);
      eta = buf;
    }
    parent_.report(total, "epoch " + std::to_string(epoch_) + "/" + std::to_string(epochs_) + " " + label_ + ": " +
                              message + eta);
  }
  bool cancelRequested() const override { return parent_.cancelRequested(); }

 private:
  Progress& parent_;
  int first_, epochs_, epoch_ = 1;
  double begin_ = 0, end_ = 1;
  std::string label_;
  Clock::time_point start_ = Clock::now();
};

std::vector<std::int32_t> concatenate(const std::vector<std::vector<std::int32_t>>& perTile) {
  std::vector<std::int32_t> all;
  for (const auto& v : perTile) all.insert(all.end(), v.begin(), v.end());
  return all;
}

// NMI over the points labelled in both (a sampled clustering pass leaves points at −1).
double nmiOfLabelled(std::vector<std::int32_t> a, std::vector<std::int32_t> b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] >= 0 && b[i] >= 0) {
      a[n] = a[i];
      b[n++] = b[i];
    }
  a.resize(n);
  b.resize(n);
  return n ? nmi(a, b) : EpochRecord::kNone;
}

}  // namespace

DatasetOptions datasetOptionsFor(const ModelConfig& config) {
  DatasetOptions o;
  o.firstGridSize = config.data.firstGridSize;
  o.cylinderRadius = config.data.cylinderRadius;
  o.handCraftedFeatures = config.network.inputFeatures;
  o.changeContext = config.network.takesChangeContext();
  o.changeContextOptions = config.network.changeContextOptions();
  o.gridMode = config.data.gridCentres == "column2d" ? GridCentreMode::PerColumn2D : GridCentreMode::PerVoxel3D;
  o.gridSpacing = config.data.gridSpacing;
  o.augmentation.minKeep = config.data.augmentMinKeep;
  return o;
}

double learningRateOfEpoch(const TrainingConfig& t, int epoch) { return t.learningRate * std::pow(t.lrDecay, epoch); }

std::vector<std::int32_t> dl0ClassLabels(const DatasetTile& tile, const std::vector<std::int32_t>& rawClass,
                                         const std::vector<float>& rawWeight, std::vector<float>* dl0Weight) {
  if (rawClass.size() != tile.voxelOfRaw2.size())
    throw Error("labels: tile " + tile.name + ": " + std::to_string(rawClass.size()) + " labels for " +
                std::to_string(tile.voxelOfRaw2.size()) + " epoch-2 points");
  if (!rawWeight.empty() && rawWeight.size() != rawClass.size())
    throw Error("labels: tile " + tile.name + ": " + std::to_string(rawWeight.size()) + " weights for " +
                std::to_string(rawClass.size()) + " epoch-2 points");
  const std::size_t n = tile.dl0Second.size();
  std::int32_t classes = 0;
  for (std::int32_t c : rawClass) classes = std::max(classes, c + 1);
  // Votes per (voxel, class), voxel-major: few classes, so a dense table.
  std::vector<std::uint32_t> votes(n * std::size_t(classes), 0);
  for (std::size_t i = 0; i < rawClass.size(); ++i)
    if (rawClass[i] >= 0) ++votes[std::size_t(tile.voxelOfRaw2[i]) * std::size_t(classes) + std::size_t(rawClass[i])];
  std::vector<std::int32_t> label(n, -1);
  for (std::size_t v = 0; v < n; ++v) {
    std::uint32_t best = 0;
    for (std::int32_t c = 0; c < classes; ++c)
      if (votes[v * std::size_t(classes) + std::size_t(c)] > best) {
        best = votes[v * std::size_t(classes) + std::size_t(c)];
        label[v] = c;
      }
  }
  if (dl0Weight) {
    std::vector<double> sum(n, 0.0), count(n, 0.0);
    for (std::size_t i = 0; i < rawClass.size(); ++i) {
      const std::uint32_t v = tile.voxelOfRaw2[i];
      if (rawClass[i] < 0 || rawClass[i] != label[v]) continue;
      sum[v] += rawWeight.empty() ? 1.0 : double(rawWeight[i]);
      count[v] += 1;
    }
    dl0Weight->assign(n, 0.0f);
    for (std::size_t v = 0; v < n; ++v) (*dl0Weight)[v] = count[v] > 0 ? float(sum[v] / count[v]) : 0.0f;
  }
  return label;
}

DeepClusterTrainer::DeepClusterTrainer(CylinderDataset& data, TrainerOptions options, ChangeSegmentationModel* initial)
    : data_(data),
      options_(std::move(options)),
      model_(initial ? std::move(*initial) : ChangeSegmentationModel(options_.config, options_.seed)) {
  if (const std::string diff = options_.config.firstArchitectureDifference(model_.config()); !diff.empty())
    throw Error("training: the initial network differs from the preset '" + options_.config.name + "' in " + diff);
  const DatasetOptions expected = datasetOptionsFor(options_.config);
  const DatasetOptions& got = data_.options();
  if (got.firstGridSize != expected.firstGridSize || got.cylinderRadius != expected.cylinderRadius ||
      got.handCraftedFeatures != expected.handCraftedFeatures || got.changeContext != expected.changeContext ||
      (expected.changeContext && (got.changeContextOptions.radius != expected.changeContextOptions.radius ||
                                  got.changeContextOptions.ownTopRadius != expected.changeContextOptions.ownTopRadius)) ||
      got.gridMode != expected.gridMode ||
      got.gridSpacing != expected.gridSpacing)
    throw Error("training: the dataset was built with other options than the preset '" + options_.config.name +
                "' (dl0, cylinder radius, grid or input features)");
  if (data_.tileCount() == 0) throw Error("training: the dataset has no tile");
  if (data_.streamed() && (!options_.similarityPerTile.empty() || supervised() || !options_.truthPerTile.empty()))
    throw UsageError("--truth, --supervised and --contrastive need every tile resident (they read the raw points): "
                     "give --resident-tiles 0");
  if (parallel() && options_.config.data.batchSize < options_.ranks->size())
    throw Error("training: " + std::to_string(options_.ranks->size()) + " ranks share a batch of only " +
                std::to_string(options_.config.data.batchSize) + " cylinders (use fewer ranks)");
  if (data_.gridCylinders().empty())
    throw Error("training: no grid cylinder holds points of both epochs (do the epochs overlap?)");
  if (!options_.similarityPerTile.empty()) {
    if (options_.config.network.backbone != Backbone::EncoderFusion)
      throw UsageError("the DC3DCD-V2 contrastive term is defined for the efskpconv backbone only");
    if (options_.similarityPerTile.size() != data_.tileCount())
      throw Error("training: similarity for " + std::to_string(options_.similarityPerTile.size()) + " tiles, the dataset has " +
                  std::to_string(data_.tileCount()));
    for (std::size_t t = 0; t < data_.tileCount(); ++t)
      if (options_.similarityPerTile[t].size() != data_.tile(t).dl0Second.size())
        throw Error("training: tile " + data_.tile(t).name + ": " + std::to_string(options_.similarityPerTile[t].size()) +
                    " similarity values for " + std::to_string(data_.tile(t).dl0Second.size()) + " epoch-2 dl0 points");
  }
  const bool classifier = options_.config.network.head == HeadKind::Classifier;
  if (supervised() != classifier)
    throw Error(supervised() ? "training: supervised training needs a network with a classifier head"
                             : "training: a classifier network needs class labels (supervised training)");
  if (supervised()) {
    const int classes = options_.config.network.clusters;
    if (!options_.similarityPerTile.empty())
      throw UsageError("the DC3DCD-V2 contrastive term belongs to deep clustering, not to supervised training");
    if (options_.classLabelsPerTile.size() != data_.tileCount())
      throw Error("training: class labels for " + std::to_string(options_.classLabelsPerTile.size()) +
                  " tiles, the dataset has " + std::to_string(data_.tileCount()));
    if (!options_.pointWeightsPerTile.empty() && options_.pointWeightsPerTile.size() != data_.tileCount())
      throw Error("training: point weights for " + std::to_string(options_.pointWeightsPerTile.size()) +
                  " tiles, the dataset has " + std::to_string(data_.tileCount()));
    std::int64_t labelled = 0;
    for (std::size_t t = 0; t < data_.tileCount(); ++t) {
      const std::vector<std::int32_t>& l = options_.classLabelsPerTile[t];
      if (l.size() != data_.tile(t).dl0Second.size())
        throw Error("training: tile " + data_.tile(t).name + ": " + std::to_string(l.size()) + " class labels for " +
                    std::to_string(data_.tile(t).dl0Second.size()) + " epoch-2 dl0 points");
      for (std::int32_t c : l) {
        if (c < -1 || c >= classes)
          throw Error("training: tile " + data_.tile(t).name + ": class index " + std::to_string(c) + " outside 0.." +
                      std::to_string(classes - 1));
        labelled += c >= 0;
      }
      if (!options_.pointWeightsPerTile.empty()) {
        const std::vector<float>& w = options_.pointWeightsPerTile[t];
        if (w.size() != l.size())
          throw Error("training: tile " + data_.tile(t).name + ": " + std::to_string(w.size()) + " point weights for " +
                      std::to_string(l.size()) + " epoch-2 dl0 points");
        for (float x : w)
          if (!(x >= 0) || !std::isfinite(x)) throw Error("training: point weights must be finite and >= 0");
      }
    }
    if (labelled == 0) throw Error("training: no epoch-2 point has a class label");
    if (!options_.truthPerTile.empty() && options_.truthSchema.size() != classes)
      throw Error("training: the monitoring truth's schema has " + std::to_string(options_.truthSchema.size()) +
                  " classes, the network " + std::to_string(classes));
  }
  if (!options_.truthPerTile.empty()) {
    if (options_.truthPerTile.size() != data_.tileCount())
      throw Error("training: ground truth for " + std::to_string(options_.truthPerTile.size()) + " tiles, the dataset has " +
                  std::to_string(data_.tileCount()));
    for (std::size_t t = 0; t < data_.tileCount(); ++t)
      if (options_.truthPerTile[t].size() != data_.tile(t).voxelOfRaw2.size())
        throw Error("training: tile " + data_.tile(t).name + ": " + std::to_string(options_.truthPerTile[t].size()) +
                    " ground-truth labels for " + std::to_string(data_.tile(t).voxelOfRaw2.size()) + " epoch-2 points");
  }
}

DeepClusterTrainer::~DeepClusterTrainer() = default;

TrainingResult DeepClusterTrainer::train(bool resume, Progress& progress) {
  TrainingResult result;
  int done = 0;
  if (resume) {
    if (parallel())  // the checkpoint holds rank 0's pseudo-labels alone
      throw UsageError("--resume under mpirun with several ranks is not supported: train again, or resume in one process");
    if (options_.checkpointPath.empty()) throw UsageError("--resume needs a checkpoint path");
    done = loadCheckpoint();
    result.resumedFromEpoch = done;
    logInfo("resumed from " + options_.checkpointPath + " after epoch " + std::to_string(done));
  }
  if (supervised()) useClassLabels();
  const int epochs = options_.config.training.epochs;
  RunProgress run(progress, done + 1, std::max(epochs, 1));
  for (int e = done + 1; e <= epochs; ++e) {
    EpochRecord record = runEpoch(e, run);
    if (parallel()) requireSameWeights(e);
    log_.push_back(record);
    if (!options_.checkpointPath.empty()) saveCheckpoint(e);
    if (options_.onEpoch) options_.onEpoch(log_);
  }
  if (options_.config.training.closingClustering && epochs > 0 && !supervised()) {  // a classifier has no prototypes
    EpochRecord closing;
    closing.epoch = epochs + 1;
    run.setPhase(epochs, 1.0, 1.0, "closing clustering");
    clusterAndLabel(epochs + 1, closing, run);
    monitor(closing);
    if (!options_.truthPerTile.empty())
      logInfo("closing clustering: mIoU_ch " + std::to_string(100 * closing.miouChange) + " (monitoring)");
    result.closing = closing;
  }
  result.log = log_;
  result.pseudoLabels = labels_;
  return result;
}

EpochRecord DeepClusterTrainer::runEpoch(int epoch, Progress& progress) {
  RunProgress& run = static_cast<RunProgress&>(progress);
  const auto t0 = Clock::now();
  EpochRecord record;
  record.epoch = epoch;
  if (supervised()) {
    const bool monitoring = !options_.truthPerTile.empty();
    run.setPhase(epoch, 0.0, monitoring ? 0.8 : 1.0, "training");
    trainOneEpoch(epoch, record, run);
    if (monitoring) {
      run.setPhase(epoch, 0.8, 1.0, "monitoring");
      monitorPredictions(record);
    }
    record.totalSeconds = secondsSince(t0);
    return record;
  }
  run.setPhase(epoch, 0.0, 0.3, "clustering");
  clusterAndLabel(epoch, record, run);
  monitor(record);
  // glibc keeps what the pass freed (its batches and tile loads, in its workers' arenas, and
  // the heap's top up to keepFreedMemory's 1 GB), and the steps do not reuse all of it: a
  // streamed dataset hands it back between the phases, so that its peak is one phase's (4 km²,
  // 12 tiles resident: 1.66 → 1.42 GB over 6 epochs).
  if (data_.streamed()) returnFreedMemory();
  run.setPhase(epoch, 0.3, 1.0, "training");
  trainOneEpoch(epoch, record, run);
  if (data_.streamed()) returnFreedMemory();
  record.totalSeconds = secondsSince(t0);
  return record;
}

void DeepClusterTrainer::sumOverRanks(std::vector<double>& values) const {
  if (parallel()) options_.ranks->allreduceSum(values.data(), values.size());
}

void DeepClusterTrainer::requireSameWeights(int epoch) const {
  const int ranks = options_.ranks->size(), me = options_.ranks->rank();
  std::vector<double> halves(2 * std::size_t(ranks), 0.0);  // 32-bit halves: exact in doubles
  const std::uint64_t h = model_.stateChecksum();
  halves[2 * std::size_t(me)] = double(h >> 32);
  halves[2 * std::size_t(me) + 1] = double(h & 0xFFFFFFFFu);
  sumOverRanks(halves);
  for (int r = 1; r < ranks; ++r)
    if (halves[2 * std::size_t(r)] != halves[0] || halves[2 * std::size_t(r) + 1] != halves[1])
      throw Error("training: after epoch " + std::to_string(epoch) + " the weights of rank " + std::to_string(r) +
                  " differ from rank 0's (the data-parallel ranks diverged)");
}

std::vector<std::size_t> DeepClusterTrainer::clusteringOrder(int epoch, const std::vector<std::uint32_t>& working,
                                                             bool& sampled) const {
  // The pass visits every grid cylinder in a fresh random order, or the first clusterCylinders of
  // that order: a sample whose size, and so the pass's time, does not grow with the area.
  const std::size_t cap = std::size_t(std::max(0, options_.config.training.clusterCylinders));
  const std::size_t grid = data_.gridCylinders().size();
  const std::uint64_t seed = epochSeed(options_.seed, kOrderStream, epoch);
  if (!parallel() || options_.sharedTiles) {
    std::vector<std::size_t> order = shuffledOrder(grid, seed);
    if (!working.empty()) {
      std::vector<char> in(data_.tileCount(), 0);
      for (std::uint32_t t : working) in[t] = 1;
      const std::vector<CylinderRef>& cylinders = data_.gridCylinders();
      order.erase(std::remove_if(order.begin(), order.end(), [&](std::size_t i) { return !in[cylinders[i].tile]; }),
                  order.end());
    }
    sampled = cap > 0 && order.size() > cap;
    if (sampled) order.resize(cap);
    if (!parallel()) return order;
    // The same tiles and order on every rank: rank r takes its slice of the positions.
    const std::size_t n = order.size(), r = std::size_t(options_.ranks->rank()), N = std::size_t(options_.ranks->size());
    return std::vector<std::size_t>(order.begin() + std::ptrdiff_t(n * r / N), order.begin() + std::ptrdiff_t(n * (r + 1) / N));
  }
  // Own tiles: the sample's share of each rank is proportional to its grid cylinders.
  const int r = options_.ranks->rank();
  std::vector<double> grids(std::size_t(options_.ranks->size()), 0.0);
  grids[std::size_t(r)] = double(grid);
  sumOverRanks(grids);
  double before = 0, total = 0;
  for (std::size_t i = 0; i < grids.size(); ++i) {
    if (int(i) < r) before += grids[i];
    total += grids[i];
  }
  std::vector<std::size_t> order = shuffledOrder(grid, deriveSeed(seed, kRankStream + std::uint64_t(r)));
  sampled = cap > 0 && total > double(cap);
  if (sampled) {
    const auto share = std::size_t(std::floor(double(cap) * (before + double(grid)) / total) -
                                   std::floor(double(cap) * before / total));
    order.resize(std::min(order.size(), share));
  }
  return order;
}

std::vector<std::uint32_t> DeepClusterTrainer::workingTiles(int epoch) const {
  const std::size_t cap = std::size_t(std::max(0, options_.config.training.clusterCylinders));
  const std::size_t T = data_.tileCount(), R = data_.residentCapacity();
  if (parallel() || !data_.streamed() || cap == 0 || epoch > options_.config.training.epochs) return {};
  std::vector<std::size_t> cylinders(T, 0);
  for (const CylinderRef& c : data_.gridCylinders()) ++cylinders[c.tile];
  const std::vector<std::size_t> order = shuffledOrder(T, deriveSeed(options_.seed, kTileStream));
  const std::size_t step = std::max<std::size_t>(1, R / 4), start = (std::size_t(epoch - 1) * step) % T;
  std::vector<std::uint32_t> tiles;
  std::size_t held = 0;
  for (std::size_t k = 0; k < T && (tiles.size() < R || held <= cap); ++k) {
    const std::size_t t = order[(start + k) % T];
    tiles.push_back(std::uint32_t(t));
    held += cylinders[t];
  }
  return tiles;
}

std::vector<std::vector<std::size_t>> DeepClusterTrainer::passesByTile(int epoch, const std::vector<std::size_t>& order,
                                                                      const std::vector<std::uint32_t>& working,
                                                                      std::vector<std::uint32_t>& drawTiles) const {
  const std::vector<CylinderRef>& grid = data_.gridCylinders();
  if (!working.empty()) {
    // The window in its order; the steps draw from its last R tiles (the ones resident at its end).
    std::vector<std::size_t> position(data_.tileCount(), 0);
    for (std::size_t k = 0; k < working.size(); ++k) position[working[k]] = k;
    std::vector<std::vector<std::size_t>> passes(working.size());
    for (std::size_t i : order) passes[position[grid[i].tile]].push_back(i);
    std::vector<std::uint32_t> sampledTiles;
    for (std::size_t k = 0; k < working.size(); ++k)
      if (!passes[k].empty()) sampledTiles.push_back(working[k]);
    passes.erase(std::remove_if(passes.begin(), passes.end(), [](const std::vector<std::size_t>& p) { return p.empty(); }),
                 passes.end());
    const std::size_t draws = std::min(data_.residentCapacity(), sampledTiles.size());
    drawTiles.assign(sampledTiles.end() - std::ptrdiff_t(draws), sampledTiles.end());
    return passes;
  }
  // The sample's tiles in a random order of the epoch seed: the first R (the resident capacity)
  // are the ones the SGD steps draw from, and their passes come last.
  std::vector<std::uint32_t> tiles;
  for (std::size_t i : order) tiles.push_back(grid[i].tile);
  std::sort(tiles.begin(), tiles.end());
  tiles.erase(std::unique(tiles.begin(), tiles.end()), tiles.end());
  const std::vector<std::size_t> shuffled = shuffledOrder(tiles.size(), epochSeed(options_.seed, kTileStream, epoch));
  const std::size_t draws = std::min(data_.residentCapacity(), tiles.size());
  std::vector<std::size_t> position(data_.tileCount(), 0);
  drawTiles.clear();
  for (std::size_t k = 0; k < shuffled.size(); ++k) {
    const std::uint32_t t = tiles[shuffled[k]];
    if (k < draws) drawTiles.push_back(t);
    position[t] = k < draws ? shuffled.size() - draws + k : k - draws;
  }
  std::vector<std::vector<std::size_t>> passes(tiles.size());
  for (std::size_t i : order) passes[position[grid[i].tile]].push_back(i);
  return passes;
}

bool DeepClusterTrainer::changeBalanced() const {
  const double share = options_.config.training.kmeansChangeBalance;
  return share > 0 && share < 1 && data_.handCraftedChannels() == CylinderDataset::kHandCraftedChannels + kChangeContextFeatures;
}

void DeepClusterTrainer::appendChangeCells(const NetworkBatch& batch, std::vector<std::uint8_t>& cells) const {
  // Input columns: the constant 1, f0..f9, then the context (above, below, cloud-to-cloud, ...).
  const std::size_t channels = std::size_t(batch.epoch2.featureChannels);
  const std::size_t context = 1 + std::size_t(CylinderDataset::kHandCraftedChannels);
  const std::size_t rows = batch.sourceIndex2.size();
  for (std::size_t r = 0; r < rows; ++r) {
    const float* f = batch.epoch2.features.data() + r * channels + context;
    cells.push_back(std::uint8_t(changeBalanceCell(f[0], f[1], f[2])));
  }
}

void DeepClusterTrainer::clusterAndLabel(int epoch, EpochRecord& record, Progress& progress) {
  const ModelConfig& c = options_.config;
  const int K = c.network.clusters, dim = c.network.headWidth;
  const std::size_t rowBytes = sizeof(float) * std::size_t(dim) + sizeof(std::uint64_t);
  KMeansOptions km;
  km.k = K;
  km.iterations = c.training.kmeansIterations;
  km.init = KMeansInit::Random;
  km.seed = epochSeed(options_.seed, kKMeansStream, epoch);
  StreamingKMeans kmeans(km, options_.ranks);

  std::vector<float> chunk, cache;
  std::vector<std::uint64_t> chunkIds, cacheIds;
  std::vector<std::uint8_t> chunkCells;  // each row's change-context cell, when the fit is balanced
  const bool balanced = changeBalanced();
  const std::uint64_t balanceSeed = epochSeed(options_.seed, kBalanceStream, epoch);
  std::vector<float> fitted;
  bool caching = true;
  int batchesInChunk = 0;
  double kmeansSeconds = 0;
  auto flush = [&] {
    const auto t0 = Clock::now();
    const float* rows = chunk.data();
    std::int64_t n = std::int64_t(chunkIds.size());
    if (balanced) {
      const double kept = changeBalancedRows(chunk.data(), chunkIds, chunkCells, dim, c.training.kmeansChangeBalance,
                                             balanceSeed, parallel() ? options_.ranks : nullptr, fitted);
      // The first chunk's full k-means needs K rows: fitted whole if the balanced share has fewer.
      if (kept >= K || kmeans.initialised()) {
        rows = fitted.data();
        n = std::int64_t(fitted.size() / std::size_t(dim));
      }
    }
    record.kmeansFitRows += n;
    if (!kmeans.initialised()) {
      kmeans.init(rows, n, dim);
      record.kmeansInitRows = std::accumulate(kmeans.counts().begin(), kmeans.counts().end(), std::int64_t(0));  // all ranks'

    } else {
      kmeans.update(rows, n, dim);
    }
    kmeansSeconds += secondsSince(t0);
    if (caching && (cacheIds.size() + chunkIds.size()) * rowBytes <= options_.maxCachedFeatureBytes) {
      cache.insert(cache.end(), chunk.begin(), chunk.end());
      cacheIds.insert(cacheIds.end(), chunkIds.begin(), chunkIds.end());
    } else if (caching) {
      caching = false;
      std::vector<float>().swap(cache);
      std::vector<std::uint64_t>().swap(cacheIds);
    }
    chunk.clear();
    chunkIds.clear();
    chunkCells.clear();
    batchesInChunk = 0;
  };

  GridPassOptions pass;
  pass.batchSize = c.data.batchSize;
  pass.logProbs = false;
  pass.workers = options_.batchWorkers;
  const auto t0 = Clock::now();
  SubProgress featureProgress(progress, 0.0, 0.75);
  bool sampled = false;
  const std::vector<std::uint32_t> working = workingTiles(epoch);
  const std::vector<std::size_t> order = clusteringOrder(epoch, working, sampled);
  record.clusterCylinders = std::int64_t(order.size());
  // A streamed dataset: one pass per tile of the sample, the tiles this epoch's SGD steps draw
  // from last, so that they are still resident when the steps begin.
  const std::size_t loadsBefore = data_.tileLoads();
  std::vector<std::uint32_t> drawTiles;
  const std::vector<std::vector<std::size_t>> passes =
      data_.streamed() ? passesByTile(epoch, order, working, drawTiles) : std::vector<std::vector<std::size_t>>{order};
  // Only part of the grid voted here: the points outside it get no pseudo-label (−1). A streamed
  // dataset leaves them so too (the nearest voted point's label would need every tile's points).
  const bool partial = sampled || (parallel() && options_.sharedTiles) || data_.streamed();
  // Several ranks flush their chunks together, batch round by batch round: a rank whose part
  // has fewer batches goes on with empty ones until the last rank's last batch.
  std::vector<double> batches(std::size_t(parallel() ? options_.ranks->size() : 1), 0.0);
  for (const std::vector<std::size_t>& part : passes)
    batches[parallel() ? std::size_t(options_.ranks->rank()) : 0] += double(CylinderDataset::batchCount(part.size(), pass.batchSize));
  sumOverRanks(batches);
  const double rounds = *std::max_element(batches.begin(), batches.end());
  double roundsDone = 0;
  // The rows of the current chunk on all ranks (asked only where it decides something).
  auto chunkRows = [&] {
    std::vector<double> n{double(chunkIds.size())};
    sumOverRanks(n);
    return std::int64_t(n[0]);
  };
  auto endOfRound = [&] {
    ++roundsDone;
    const int limit = kmeans.initialised() ? c.training.kmeansChunkBatches : c.training.kmeansInitBatches;
    // The first chunk must hold at least K rows for a full k-means.
    if (++batchesInChunk >= limit && (kmeans.initialised() || chunkRows() >= K)) flush();
  };
  for (std::size_t p = 0; p < passes.size(); ++p) {
    SubProgress partProgress(featureProgress, double(p) / double(passes.size()), double(p + 1) / double(passes.size()));
    runGridPass(model_, data_, passes[p], pass,
                [&](const NetworkBatch& batch, const ModelOutput& out) {
                  const std::vector<std::uint32_t> tile = tileOfRows(batch);
                  chunk.insert(chunk.end(), out.features.begin(), out.features.end());
                  for (std::size_t r = 0; r < tile.size(); ++r) chunkIds.push_back(rowId(tile[r], batch.sourceIndex2[r]));
                  if (balanced) appendChangeCells(batch, chunkCells);
                  record.featureRows += std::int64_t(tile.size());
                  endOfRound();
                },
                partProgress);
  }
  while (roundsDone < rounds) endOfRound();
  if (const std::int64_t rows = chunkRows(); rows > 0) {
    if (!kmeans.initialised() && rows < K)
      throw Error("training: the k-means pass has only " + std::to_string(rows) +
                  " epoch-2 point features (dl0 points × covering cylinders), fewer than K = " + std::to_string(K) +
                  " clusters; use a smaller --k, a finer dl0 or more data");
    flush();
  }
  record.kmeansSeconds = kmeansSeconds;
  record.featureSeconds = secondsSince(t0) - kmeansSeconds;

  // Pseudo-labels by votes (§4.4).
  const auto t1 = Clock::now();
  std::vector<PseudoLabelVotes> votes;
  for (std::size_t t = 0; t < data_.tileCount(); ++t) votes.emplace_back(data_.dl0Points2(t));
  auto vote = [&](const float* rows, const std::uint64_t* ids, std::size_t n) {
    const std::vector<std::int32_t> nearest = kmeans.assign(rows, std::int64_t(n), dim);
    for (std::size_t r = 0; r < n; ++r) votes[ids[r] >> 32].add(std::uint32_t(ids[r]), nearest[r]);
  };
  if (caching) {
    vote(cache.data(), cacheIds.data(), cacheIds.size());
  } else {
    record.secondPass = true;
    SubProgress assignProgress(progress, 0.75, 1.0);
    // Votes do not depend on the order; a sample is revisited as it is (a streamed one tile by tile).
    const std::vector<std::vector<std::size_t>> again =
        partial ? passes
                : std::vector<std::vector<std::size_t>>{
                      shuffledOrder(data_.gridCylinders().size(), epochSeed(options_.seed, kAssignOrderStream, epoch))};
    for (std::size_t p = 0; p < again.size(); ++p) {
      SubProgress partProgress(assignProgress, double(p) / double(again.size()), double(p + 1) / double(again.size()));
      runGridPass(model_, data_, again[p], pass,
                  [&](const NetworkBatch& batch, const ModelOutput& out) {
                    const std::vector<std::uint32_t> tile = tileOfRows(batch);
                    std::vector<std::uint64_t> ids(tile.size());
                    for (std::size_t r = 0; r < tile.size(); ++r) ids[r] = rowId(tile[r], batch.sourceIndex2[r]);
                    vote(out.features.data(), ids.data(), ids.size());
                  },
                  partProgress);
    }
  }
  previousLabels_ = std::move(labels_);
  labels_.assign(data_.tileCount(), {});
  std::vector<std::int64_t> counts(std::size_t(K), 0);
  for (std::size_t t = 0; t < data_.tileCount(); ++t) {
    CloudPrediction voted;
    voted.cluster = votes[t].labels();
    if (partial) {
      // Outside the sample, no pseudo-label this epoch (−1: left out of the loss and the draw);
      // the next epoch's sample covers other places.
      labels_[t] = std::move(voted.cluster);
      for (std::int32_t l : labels_[t]) {
        if (l < 0) ++record.unlabelledPoints;
        else ++counts[std::size_t(l)];
      }
      continue;
    }
    for (std::int32_t l : voted.cluster) record.unvotedPoints += l < 0;
    // Unvoted points: the label of the nearest voted dl0 point (transfer onto the dl0 points themselves).
    const DatasetTile& tile = data_.tile(t);
    std::vector<std::uint32_t> self(voted.cluster.size());
    for (std::uint32_t i = 0; i < self.size(); ++i) self[i] = i;
    labels_[t] = transferToRawPoints(voted, tile.dl0Second.positions(), tile.dl0Second.positions(), self);
    for (std::int32_t& l : labels_[t]) {
      if (l < 0) l = 0;  // a tile without any covered point (its grid was empty): nothing to learn there
      ++counts[std::size_t(l)];
    }
  }
  if (parallel()) {  // the loss weights of all ranks' points; the log's counts too
    std::vector<double> all(counts.begin(), counts.end());
    all.push_back(double(record.unlabelledPoints));
    all.push_back(double(record.unvotedPoints));
    all.push_back(double(record.featureRows));
    all.push_back(double(record.clusterCylinders));
    all.push_back(double(record.kmeansFitRows));
    sumOverRanks(all);
    for (int k = 0; k < K; ++k) counts[std::size_t(k)] = std::int64_t(all[std::size_t(k)]);
    record.unlabelledPoints = std::int64_t(all[std::size_t(K)]);
    record.unvotedPoints = std::int64_t(all[std::size_t(K) + 1]);
    record.featureRows = std::int64_t(all[std::size_t(K) + 2]);
    record.clusterCylinders = std::int64_t(all[std::size_t(K) + 3]);
    record.kmeansFitRows = std::int64_t(all[std::size_t(K) + 4]);
  }
  std::int64_t empty = 0;
  const std::vector<double> w = inverseSqrtFrequencyWeights(counts, &empty);
  weights_.assign(w.begin(), w.end());
  record.emptyClusters = int(empty);
  const double total = double(std::accumulate(counts.begin(), counts.end(), std::int64_t(0)));
  for (std::int64_t n : counts) {
    if (n == 0) continue;
    const double p = double(n) / total;
    record.sizeEntropy -= p * std::log(p);
    record.largestCluster = std::max(record.largestCluster, n);
  }
  record.sizeEntropyRatio = K > 1 ? record.sizeEntropy / std::log(double(K)) : 1.0;
  if (!previousLabels_.empty()) record.nmiPrevious = nmiOfLabelled(concatenate(labels_), concatenate(previousLabels_));
  if (empty) logInfo("epoch " + std::to_string(epoch) + ": " + std::to_string(empty) + " of " + std::to_string(K) +
                     " clusters are empty (loss weight 0)");

  model_.setPrototypes(kmeans.centroids().data(), K, dim);
  data_.setPseudoLabels(labels_, drawTiles);
  record.assignSeconds = secondsSince(t1);
  if (data_.streamed())
    logInfo("epoch " + std::to_string(epoch) + ": clustering pass over " + std::to_string(passes.size()) + " of " +
            std::to_string(data_.tileCount()) + " tiles (" + std::to_string(data_.tileLoads() - loadsBefore) +
            " loaded, at most " + std::to_string(data_.residentCapacity()) + " resident); the steps draw from " +
            std::to_string(drawTiles.size()));
}

void DeepClusterTrainer::trainOneEpoch(int epoch, EpochRecord& record, Progress& progress) {
  const ModelConfig& c = options_.config;
  const std::uint64_t steps = CylinderDataset::batchCount(std::size_t(c.data.samplesPerEpoch), c.data.batchSize);
  SgdSettings sgd = SgdSettings::from(c.training);
  sgd.learningRate = learningRateOfEpoch(c.training, epoch);
  sgd.ranks = options_.ranks;
  record.learningRate = sgd.learningRate;
  std::uint64_t seed = epochSeed(options_.seed, kTrainStream, epoch);
  // Several ranks: each draws its share of the batch from its own tiles, from its own stream;
  // the steps per epoch are the one process's.
  int batchSize = c.data.batchSize;
  if (parallel()) {
    const int r = options_.ranks->rank(), N = options_.ranks->size();
    batchSize = c.data.batchSize / N + (r < c.data.batchSize % N ? 1 : 0);
    seed = deriveSeed(seed, kRankStream + std::uint64_t(r));
  }
  BatchQueueOptions queueOptions;
  queueOptions.workers = std::max(1, options_.batchWorkers);
  const auto t0 = Clock::now();
  BatchQueue queue([&](std::uint64_t i) { return data_.trainingBatch(seed, i, batchSize); }, steps, queueOptions);
  double loss = 0, nll = 0, contrastive = 0;
  std::int64_t labelled = 0, correct = 0;
  const bool v2 = !options_.similarityPerTile.empty(), weighted = !options_.pointWeightsPerTile.empty();
  // Per row of a batch, the value of a per-tile, per-dl0-point table.
  auto perRow = [](const NetworkBatch& batch, const std::vector<std::vector<float>>& table) {
    const std::vector<std::uint32_t> tile = tileOfRows(batch);
    std::vector<float> out(tile.size());
    for (std::size_t r = 0; r < tile.size(); ++r) out[r] = table[tile[r]][batch.sourceIndex2[r]];
    return out;
  };
  std::vector<float> similarity, pointWeights;
  while (std::optional<NetworkBatch> batch = queue.next()) {
    progress.checkCancel();
    if (v2) similarity = perRow(*batch, options_.similarityPerTile);
    if (weighted) pointWeights = perRow(*batch, options_.pointWeightsPerTile);
    const TrainStepResult r =
        model_.trainStep(*batch, {}, weights_, sgd, v2 ? &similarity : nullptr, weighted ? &pointWeights : nullptr);
    contrastive += r.contrastive;
    labelled += r.labelled;
    correct += r.correct;
    if (!std::isfinite(r.loss))
      throw Error("training diverged at epoch " + std::to_string(epoch) + ", step " + std::to_string(record.steps + 1) +
                  " (loss is not finite)");
    loss += r.loss;
    nll += r.nll;
    ++record.steps;
    char msg[96];
    std::snprintf(msg, sizeof msg, "step %d/%llu, loss %.3f", record.steps, (unsigned long long)steps,
                  loss / record.steps);
    progress.report(double(record.steps) / double(steps), msg);
  }
  if (record.steps) {
    record.loss = loss / record.steps;
    record.nll = nll / record.steps;
    if (v2) record.contrastive = contrastive / record.steps;
    if (supervised() && labelled) record.trainAccuracy = double(correct) / double(labelled);
  }
  record.trainSeconds = secondsSince(t0);
}

void DeepClusterTrainer::useClassLabels() {
  labels_ = options_.classLabelsPerTile;
  previousLabels_.clear();
  const int classes = options_.config.network.clusters;
  std::vector<std::int64_t> counts(std::size_t(classes), 0);
  for (const std::vector<std::int32_t>& tile : labels_)
    for (std::int32_t c : tile)
      if (c >= 0) ++counts[std::size_t(c)];
  if (parallel()) {  // the class weights of all ranks' points
    std::vector<double> all(counts.begin(), counts.end());
    sumOverRanks(all);
    for (int c = 0; c < classes; ++c) counts[std::size_t(c)] = std::int64_t(all[std::size_t(c)]);
  }
  std::int64_t absent = 0;
  const std::vector<double> w = inverseSqrtFrequencyWeights(counts, &absent);
  weights_.assign(w.begin(), w.end());
  if (absent) logInfo("supervised training: " + std::to_string(absent) + " of " + std::to_string(classes) +
                      " classes have no labelled point (loss weight 0)");
  data_.setPseudoLabels(labels_);  // the cylinder draw, balanced over the classes
}

void DeepClusterTrainer::monitorPredictions(EpochRecord& record) {
  const std::vector<CloudPrediction> dl0 = predictDl0Clusters(model_, data_, 0);
  std::vector<std::int32_t> predicted, truth;
  for (std::size_t t = 0; t < data_.tileCount(); ++t) {
    // A point no grid cylinder covered scores as the first class (no change), for monitoring only.
    for (std::uint32_t v : data_.tile(t).voxelOfRaw2) predicted.push_back(std::max(dl0[t].cluster[v], 0));
    truth.insert(truth.end(), options_.truthPerTile[t].begin(), options_.truthPerTile[t].end());
  }
  EvalOptions eo;
  eo.clusters = options_.config.network.clusters;
  eo.seed = options_.seed;
  eo.mapping = options_.truthSchema.ids;  // output c is class c: no majority mapping
  const EvalReport r = evaluateClustering(predicted, truth, options_.truthSchema, eo);
  record.miouChange = r.metrics.mIoUChange;
  record.meanAccuracy = r.metrics.mAcc;
  record.overallAccuracy = r.metrics.overallAccuracy;
  record.nmiTruth = r.nmi;
}

std::string DeepClusterTrainer::labelChecksum() const {
  std::uint64_t h = 0xCBF29CE484222325ull;
  auto add = [&](const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
  };
  for (const auto& t : options_.classLabelsPerTile) add(t.data(), t.size() * sizeof(std::int32_t));
  for (const auto& t : options_.pointWeightsPerTile) add(t.data(), t.size() * sizeof(float));
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

void DeepClusterTrainer::monitor(EpochRecord& record) const {
  if (options_.truthPerTile.empty()) return;
  std::vector<std::int32_t> clusters, truth;
  for (std::size_t t = 0; t < data_.tileCount(); ++t) {
    const DatasetTile& tile = data_.tile(t);
    for (std::size_t i = 0; i < tile.voxelOfRaw2.size(); ++i)
      if (const std::int32_t l = labels_[t][tile.voxelOfRaw2[i]]; l >= 0) {  // a sampled pass: the labelled points
        clusters.push_back(l);
        truth.push_back(options_.truthPerTile[t][i]);
      }
  }
  EvalOptions eo;
  eo.clusters = options_.config.network.clusters;
  eo.seed = options_.seed;
  const EvalReport r = evaluateClustering(clusters, truth, options_.truthSchema, eo);
  record.miouChange = r.metrics.mIoUChange;
  record.meanAccuracy = r.metrics.mAcc;
  record.overallAccuracy = r.metrics.overallAccuracy;
  record.nmiTruth = r.nmi;
}

}  // namespace dc3dcd
