// dc3dcd train (E1 E2 | DIR): DC3DCD deep-clustering training, or with --supervised LABELS the
// same network and pipeline trained on true classes; a checkpoint after every epoch, --resume; the
// options are shared with `run`.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "common/atomic_file.h"
#include "common/log.h"
#include "common/process_group.h"
#include "network_commands.h"
#include "io/las.h"
#include "workflow/streamed_pair.h"
#include "workflow/tile_cut.h"

namespace dc3dcd::cli {

void addFeatureOptions(CLI::App* cmd, FeatureOptions& o);

void addTrainOptions(CLI::App* cmd, TrainCommandOptions& o) {
  cmd->add_option("inputs", o.inputs, "Epoch 1 and epoch 2 files, or one directory of pairs (tiles)")
      ->required()->expected(1, 2)->check(CLI::ExistingPath);
  cmd->add_option("--preset", o.job.settings.preset, "cpu (laptop-sized network) or paper, or a preset JSON file")
      ->capture_default_str();
  cmd->add_option("--backbone", o.backbone, "efskpconv (encoder fusion) or siamkpconv (default: the preset's)")
      ->check(CLI::IsMember({"efskpconv", "siamkpconv"}));
  cmd->add_flag("--input-features", o.withFeatures, "Feed the 10 hand-crafted features [1, f0..f9] (default: the preset's)");
  cmd->add_flag("--no-input-features", o.withoutFeatures, "Feed only the constant 1 channel")->excludes("--input-features");
  cmd->add_option("--k", o.clusters, "Number of pseudo-clusters K (default: the preset's, 1000)")->check(CLI::Range(2, 65534));
  cmd->add_option("--epochs", o.epochs,
                  "Training epochs (default: the preset's training.epochs; train --supervised: its training.supervisedEpochs)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--cluster-cylinders", o.clusterCylinders,
                  "Grid cylinders of each epoch's clustering pass, a random sample drawn every epoch (default: the "
                  "preset's; 0: all, as the reference)")
      ->check(CLI::Range(0, 1 << 30));
  cmd->add_option("--seed", o.job.settings.seed, "Random seed (weights, k-means, sampling, augmentation, dropout)")
      ->capture_default_str();
  cmd->add_option("--truth", o.job.truth,
                  "Ground truth for monitoring only (a labels file, or an epoch-2 attribute such as label_ch)");
  cmd->add_option("--classes", o.job.truthSchema,
                  "Class schema of --truth and of --supervised labels: urb3dcd, ahn or a JSON file")
      ->capture_default_str();
  cmd->add_option("--contrastive", o.job.contrastive,
                  "DC3DCD-V2 (efskpconv): unchanged-similarity term from c2c-otsu, m3c2 or truth (default: off)")
      ->check(CLI::IsMember({"c2c-otsu", "m3c2", "truth"}));
  cmd->add_flag("--resume", o.job.resume, "Continue from MODEL.checkpoint (same seed and options)");
  cmd->add_option("--resident-tiles", o.residentTiles,
                  "A directory of pairs: tiles held at once, the others read again when needed (auto: as many as "
                  "fit in 512 MiB; 0: all, read once)")
      ->capture_default_str()
      ->check([](const std::string& v) {
        return v == "auto" || (!v.empty() && v.size() < 10 && v.find_first_not_of("0123456789") == std::string::npos)
                   ? std::string()
                   : std::string("expected auto or a number of tiles >= 0");
      });
  cmd->add_option("--tile-size", o.tileSize,
                  "One LAS/LAZ pair: cut it into tiles of this size (m) beside the model, as `dc3dcd tile` does, and "
                  "train them as a directory (held --resident-tiles at a time); the tiles are removed afterwards. "
                  "train DIR: each of its tiles cut so (large given tiles: memory bounded by these; disk: a copy). "
                  "0: read whole. Default: a pair of more than 3 M epoch-2 points in tiles of about 1 M, else whole")
      ->check(CLI::NonNegativeNumber);
  addFeatureOptions(cmd, o.job.settings.features);
  addPairPreparationOptions(cmd, o.prep);
}

void applyTrainOverrides(TrainCommandOptions& o) {
  o.job.supervised.schema = o.job.truthSchema;
  if (!o.job.supervised.clusters.empty() && o.job.supervised.labels.empty())
    throw UsageError("--clusters goes with --supervised MAPPING.json");
  if (!o.backbone.empty()) o.job.settings.backbone = parseBackbone(o.backbone);
  if (o.withFeatures) o.job.settings.inputFeatures = true;
  if (o.withoutFeatures) o.job.settings.inputFeatures = false;
  if (o.clusters) o.job.settings.clusters = o.clusters;
  if (o.epochs) o.job.settings.epochs = o.epochs;
  if (o.clusterCylinders >= 0) o.job.settings.clusterCylinders = o.clusterCylinders;
}

namespace {

// The pairs to train on: a directory's tiles less its slivers, each named in one warning (by rank
// 0 under mpirun) and kept in o.slivers for prediction.
std::vector<PairFiles> pairsToTrainOn(TrainCommandOptions& o) {
  std::vector<PairFiles> pairs = epochPairsFromArguments(o.inputs);
  if (o.inputs.size() != 1) return pairs;
  TileSelection tiles = separateSliverTiles(pairs);
  if (ProcessGroup::world().rank() == 0)
    for (const SliverTile& s : tiles.slivers)
      logWarning("tile " + s.files.name + ": " + std::to_string(s.points1) + " epoch-1 and " + std::to_string(s.points2) +
                 " epoch-2 points, too few to train on (< " + std::to_string(s.least) + "); left out");
  if (tiles.kept.empty())
    throwFileError(o.inputs[0], "every tile has under " + std::to_string(tiles.slivers[0].least) +
                                    " points in an epoch: too few to train on");
  if (!o.job.cutFrom.is_null()) o.job.cutFrom["tiles"] = tiles.kept.size();
  o.slivers = std::move(tiles.slivers);
  return tiles.kept;
}

}  // namespace

std::vector<PairFiles> trainingPairsOfThisRank(TrainCommandOptions& o) {
  std::vector<PairFiles> pairs = pairsToTrainOn(o);
  ProcessGroup& ranks = ProcessGroup::world();
  if (ranks.size() <= 1) return pairs;
  // The scores would be rank 0's tiles' alone (--resume: the trainer refuses it).
  if (!o.job.truth.empty())
    throw UsageError("--truth under mpirun with several ranks is not supported (each rank sees its own tiles): "
                     "score the model with predict and eval");
  o.job.ranks = &ranks;
  o.job.sharedTiles = pairs.size() < std::size_t(ranks.size());
  if (ranks.rank() > 0) {
    setLogLevel(LogLevel::Warning);
    if (!std::freopen("/dev/null", "w", stdout)) throw Error("rank " + std::to_string(ranks.rank()) + ": cannot silence stdout");
  } else {
    logInfo("data-parallel training on " + std::to_string(ranks.size()) + " ranks: " +
            (o.job.sharedTiles ? "every rank holds all " + std::to_string(pairs.size()) + " pair(s) and clusters its part of the grid"
                               : std::to_string(pairs.size()) + " tiles shared round robin"));
  }
  if (o.job.sharedTiles) return pairs;
  std::vector<PairFiles> mine;
  for (std::size_t t : tilesOfPart(pairs.size(), ranks.rank() + 1, ranks.size())) mine.push_back(pairs[t]);
  return mine;
}

TrainingData trainingDataOfThisRank(TrainCommandOptions& o, const ModelConfig& config, Progress& progress) {
  const std::vector<PairFiles> pairs = trainingPairsOfThisRank(o);
  const PairPreparation& preparation = resolvePairPreparation(o.prep);
  const bool automatic = o.residentTiles == "auto";
  ResidencyLimits limits;
  // 512 MiB of tiles (~27 B per point of both epochs: ~19 M points) beside LibTorch's ~0.3 GB,
  // the steps, and a tile being read in the pass (its raw points, features and searches live):
  // 4 km² (12 tiles of 400 m, 475 MiB) peaks at 1.48 GB. 384 MiB (9 tiles) peaked lower, but its
  // smaller window gave models 2.6 and 4.1 mIoU_ch worse in two seeds (docs/benchmarks.md,
  // "One big pair").
  if (automatic) limits.bytes = std::size_t(512) << 20;
  else limits.tiles = std::size_t(std::stoul(o.residentTiles));
  // These read the raw points of every tile during training.
  const bool rawPoints = !o.job.truth.empty() || !o.job.supervised.labels.empty() || !o.job.contrastive.empty();
  if (rawPoints && limits.tiles > 0)
    throw UsageError("--resident-tiles: --truth, --supervised and --contrastive need every tile held (give 0 or auto)");
  if (o.inputs.size() == 2 || pairs.size() <= 1 || (limits.tiles == 0 && limits.bytes == 0) || rawPoints)
    return prepareTrainingData(pairs, config, o.job.settings.features, progress, &preparation);
  return streamedTrainingData(pairs, config, limits, o.job.settings.features, progress, &preparation);
}

namespace {

// Labels or truth given as a file or directory (one value per point of the whole pair, or per
// given tile), or empty; an attribute (label_ch) travels with the tiles' points.
std::string labelsInAFile(const TrainCommandOptions& o) {
  for (const std::string* labels : {&o.job.truth, &o.job.supervised.labels})
    if (!labels->empty() && std::filesystem::exists(*labels)) return *labels;
  return "";
}

// Why one pair must be read whole (empty: it may be cut into tiles).
std::string needsWholePair(TrainCommandOptions& o) {
  if (ProcessGroup::world().size() > 1) return "mpirun";
  const PairPreparation& p = resolvePairPreparation(o.prep);
  if (p.registerEpochs) return "--register";
  if (p.removeOutliers) return "--remove-outliers";
  if (p.reprojectEpoch2) return "--reproject";
  if (const std::string labels = labelsInAFile(o); !labels.empty()) return "labels in a file or directory (" + labels + ")";
  return "";
}

// --tile-size's default: a big LAS/LAZ pair, or a directory of LAS/LAZ tiles the largest of which
// is big, cut at trainingTileSize (of that pair or tile), said; anything else read whole.
double resolveTrainingTileSize(TrainCommandOptions& o) {
  if (!std::isfinite(o.tileSize)) throw UsageError("--tile-size: expected a size in m (0: the pair whole), not " + std::to_string(o.tileSize));
  if (o.tileSize >= 0) return o.tileSize;
  std::vector<std::string> files1, files2;
  for (const PairFiles& f : epochPairsFromArguments(o.inputs)) files1.push_back(f.epoch1), files2.push_back(f.epoch2);
  if (files2.empty() || !StreamedPair::canStream(files1, files2)) return 0;
  CloudInfo epoch2;
  for (const std::string& f : files2)
    if (CloudInfo i = inspectLas(f); i.pointCount > epoch2.pointCount) epoch2 = std::move(i);
  const double side = trainingTileSize(epoch2.pointCount, epoch2.bounds);
  if (side <= 0) return 0;
  char msg[200];
  std::snprintf(msg, sizeof msg, "%s has %.1f M points: ", epoch2.path.c_str(), double(epoch2.pointCount) / 1e6);
  if (const std::string why = needsWholePair(o); !why.empty()) {
    logInfo(msg + ("read whole, as " + why + " needs (memory grows with the pair)"));
    return 0;
  }
  std::snprintf(msg + std::strlen(msg), sizeof msg - std::strlen(msg),
                "trained on tiles of %g m cut on the fly, memory of a tile rather than of the pair (--tile-size 0: whole)",
                side);
  logInfo(msg);
  return side;
}

}  // namespace

CutPairForTraining::CutPairForTraining(TrainCommandOptions& o, Progress& progress, bool pairOnly) {
  if (pairOnly && o.inputs.size() == 1) {
    if (o.tileSize > 0)
      throw UsageError("run DIR --tile-size: its outputs are per given tile; cut them with `dc3dcd tile`, or train "
                       "DIR --tile-size and predict DIR");
    return;
  }
  const double tileSize = resolveTrainingTileSize(o);
  if (tileSize == 0) return;  // the option's check refuses sizes < 0, resolveTrainingTileSize NaN and infinity
  if (ProcessGroup::world().size() > 1)
    throw UsageError("--tile-size under mpirun: cut the pairs once with `dc3dcd tile`, then train the directory");
  if (const std::string labels = labelsInAFile(o); !labels.empty())
    throw UsageError("--tile-size with labels in a file (" + labels +
                     "): give an epoch-2 attribute such as label_ch, or cut with `dc3dcd tile` and give per-tile labels");
  dir_ = o.job.modelPath + ".tiles-" + std::to_string(::getpid());
  std::filesystem::remove_all(dir_);
  char size[32];
  std::snprintf(size, sizeof size, "%g", tileSize);
  std::size_t tiles = 0;
  if (o.inputs.size() == 2) {
    pair_ = epochPairsFromArguments(o.inputs)[0];
    tiles = cutPairIntoTileFiles(o.inputs[0], o.inputs[1], tileSize, 0.0, dir_, progress).written.size();
    logInfo("cut " + o.inputs[0] + " and " + o.inputs[1] + " into " + std::to_string(tiles) + " tiles of " + size +
            " m under " + dir_ + " (removed after training)");
    o.job.cutFrom = {{"epoch1", o.inputs[0]}, {"epoch2", o.inputs[1]}};
  } else {
    const std::vector<PairFiles> given = epochPairsFromArguments(o.inputs);
    tiles = cutEachTile(given, tileSize, progress);
    logInfo("cut the " + std::to_string(given.size()) + " tiles of " + o.inputs[0] + " into " + std::to_string(tiles) +
            " tiles of " + size + " m under " + dir_ + " (removed after training)");
    o.job.cutFrom = {{"directory", o.inputs[0]}, {"given_tiles", given.size()}};
  }
  // "tiles": those trained, the slivers left out (trainingPairsOfThisRank).
  o.job.cutFrom["tile_size_m"] = tileSize;
  o.job.cutFrom["tiles"] = tiles;
  o.inputs = {dir_};
}

CutPairForTraining::~CutPairForTraining() {
  std::error_code ignored;
  if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
}

// Each given tile cut into its own folder, its tiles then moved beside the others under the
// given tile's name. A tile that cannot be cut (a sliver whose epochs do not meet) is said and
// left out, as training leaves slivers out. Returns how many tiles were written.
std::size_t CutPairForTraining::cutEachTile(const std::vector<PairFiles>& given, double tileSize, Progress& progress) {
  std::filesystem::create_directories(dir_);
  const std::string part = dir_ + "/.cutting";
  std::size_t tiles = 0;
  for (std::size_t t = 0; t < given.size(); ++t) {
    SubProgress one(progress, double(t) / double(given.size()), double(t + 1) / double(given.size()));
    std::filesystem::remove_all(part);
    try {
      for (const TileCutSummary::Tile& c : cutPairIntoTileFiles(given[t].epoch1, given[t].epoch2, tileSize, 0.0, part, one).written) {
        std::filesystem::rename(part + "/" + c.name, dir_ + "/" + given[t].name + "-" + c.name);
        ++tiles;
      }
    } catch (const Cancelled&) {
      throw;
    } catch (const Error& e) {
      logWarning("tile " + given[t].name + " is left out of training: " + e.what());
    }
  }
  std::filesystem::remove_all(part);
  return tiles;
}

void printEpoch(const std::vector<EpochRecord>& log) {
  const EpochRecord& r = log.back();
  char line[320];
  if (std::isfinite(r.trainAccuracy)) {  // supervised: no clustering
    std::snprintf(line, sizeof line, "epoch %d: loss %.4f, lr %.3g, training accuracy %.3f; training %.1f s%s", r.epoch,
                  r.loss, r.learningRate, r.trainAccuracy, r.trainSeconds,
                  std::isfinite(r.miouChange) ? (", monitor mIoU_ch " + std::to_string(100 * r.miouChange).substr(0, 5) +
                                                 " mAcc " + std::to_string(100 * r.meanAccuracy).substr(0, 5))
                                                    .c_str()
                                              : "");
    logInfo(line);
    return;
  }
  std::snprintf(line, sizeof line,
                "epoch %d: loss %.4f, lr %.3g, NMI(t, t-1) %s, size entropy %.3f, empty %d, largest %lld; "
                "features %.1f s, k-means %.1f s, labels %.1f s, training %.1f s%s",
                r.epoch, r.loss, r.learningRate,
                std::isfinite(r.nmiPrevious) ? std::to_string(r.nmiPrevious).substr(0, 5).c_str() : "-",
                r.sizeEntropyRatio, r.emptyClusters, (long long)r.largestCluster, r.featureSeconds, r.kmeansSeconds,
                r.assignSeconds, r.trainSeconds,
                std::isfinite(r.miouChange)
                    ? (", monitor mIoU_ch " + std::to_string(100 * r.miouChange).substr(0, 5) + " mAcc " +
                       std::to_string(100 * r.meanAccuracy).substr(0, 5))
                          .c_str()
                    : "");
  logInfo(line);
}

void registerTrain(CLI::App& app) {
  auto* cmd = app.add_subcommand("train", moduleCommandDescription("train"));
  auto o = std::make_shared<TrainCommandOptions>();
  addTrainOptions(cmd, *o);
  cmd->add_option("--supervised", o->job.supervised.labels,
                  "Supervised training on these labels instead of deep clustering: a labels file (one class per "
                  "epoch-2 point), a directory of per-tile labels, an epoch-2 attribute (label_ch), a studio session, "
                  "or a mapping JSON with --clusters");
  cmd->add_option("--clusters", o->job.supervised.clusters,
                  "With --supervised MAPPING.json: the clusters file the mapping names (cluster_id per epoch-2 point)")
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->job.modelPath, "The trained model (also MODEL.checkpoint, MODEL.log.csv/.jsonl, MODEL.json)")
      ->required();

  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      applyTrainOverrides(*o);
      if (ProcessGroup::world().rank() == 0) prepareOutput(o->job.modelPath);  // before hours of training
      const ModelConfig config = o->job.settings.resolve();
      ProgressBar bar("train");
      SubProgress cutting(bar, 0.0, 0.02), prepare(bar, 0.02, 0.1), train(bar, 0.1, 1.0);
      const CutPairForTraining tiles(*o, cutting);
      TrainingData data = trainingDataOfThisRank(*o, config, prepare);
      o->job.releaseClouds = true;  // nothing predicts on them here
      const TrainJobResult r = runTrainJob(data, o->job, train, printEpoch);
      const std::string outputs = r.labels ? std::to_string(r.config.network.clusters) + " classes of " + r.labels->schema.name +
                                                 ", supervised by " + r.labels->source
                                           : "K = " + std::to_string(r.config.network.clusters);
      std::printf("trained %s (%s, %s input features, %s, %d epochs, seed %llu) in %.1f s; wrote %s\n",
                  config.name.c_str(), backboneName(config.network.backbone).c_str(),
                  config.network.inputFeatures ? "with" : "without", outputs.c_str(), r.config.training.epochs,
                  (unsigned long long)o->job.settings.seed, r.trainSeconds, o->job.modelPath.c_str());
    });
  });
}

}  // namespace dc3dcd::cli
