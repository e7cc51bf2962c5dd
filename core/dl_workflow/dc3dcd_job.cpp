#include "dl_workflow/dc3dcd_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "common/atomic_file.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "features/change_context.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "baselines/c2c.h"
#include "baselines/m3c2.h"
#include "baselines/otsu.h"
#include "geometry/planar_grid.h"
#include "review/cluster_statistics.h"
#include "workflow/baseline_job.h"
#include "workflow/change_map_export.h"
#include "registration/coverage.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"
#include "workflow/streamed_pair.h"

namespace dc3dcd {

namespace fs = std::filesystem;

TrainingData prepareTrainingData(const std::vector<PairFiles>& files, const ModelConfig& config,
                                 const FeatureOptions& features, Progress& progress,
                                 const PairPreparation* preparation) {
  std::vector<EpochPair> pairs;
  std::vector<nlohmann::json> preparations(files.size(), nlohmann::json::object());
  const auto t0 = std::chrono::steady_clock::now();
  SubProgress load(progress, 0.0, 0.2);
  for (std::size_t t = 0; t < files.size(); ++t) {
    SubProgress one(load, double(t) / double(files.size()), double(t + 1) / double(files.size()));
    pairs.push_back(loadEpochPair(files[t].epoch1, files[t].epoch2, one));
    if (preparation) preparations[t] = preparePair(pairs.back(), *preparation, one);
  }
  SubProgress rest(progress, 0.2, 1.0);
  TrainingData data = trainingDataFromPairs(std::move(pairs), files, config, features, rest);
  data.preparations = std::move(preparations);
  data.loadSeconds = secondsSince(t0) - data.featureSeconds - data.indexSeconds;
  return data;
}

TrainingData trainingDataFromPairs(std::vector<EpochPair> pairs, const std::vector<PairFiles>& files,
                                   const ModelConfig& config, const FeatureOptions& features, Progress& progress) {
  if (pairs.size() != files.size() || pairs.empty()) throw Error("training data: one name per pair expected");
  TrainingData data;
  data.files = files;
  data.pairs = std::move(pairs);
  data.preparations.assign(files.size(), nlohmann::json::object());
  data.dataset = std::make_unique<CylinderDataset>(datasetOptionsFor(config), config.pyramidSpec());
  const double share = 1.0 / double(files.size());
  for (std::size_t t = 0; t < files.size(); ++t) {
    const double base = share * double(t);
    EpochPair& pair = data.pairs[t];
    auto t0 = std::chrono::steady_clock::now();
    SubProgress step(progress, base, base + 0.8 * share);
    ensureNetworkInputs(pair, config.network, features, step);
    data.featureSeconds += secondsSince(t0);
    t0 = std::chrono::steady_clock::now();
    SubProgress index(progress, base + 0.8 * share, base + share);
    data.dataset->addTile(pair, files[t].name, index);
    data.indexSeconds += secondsSince(t0);
  }
  return data;
}

TrainingData streamedTrainingData(const std::vector<PairFiles>& files, const ModelConfig& config, ResidencyLimits limits,
                                  const FeatureOptions& features, Progress& progress, const PairPreparation* preparation) {
  if (files.empty()) throw Error("training data: no pair");
  TrainingData data;
  data.files = files;
  data.preparations.assign(files.size(), nlohmann::json::object());
  data.dataset = std::make_unique<CylinderDataset>(datasetOptionsFor(config), config.pyramidSpec());
  data.dataset->setResidencyLimits(limits);
  const std::optional<PairPreparation> prepare = preparation ? std::optional<PairPreparation>(*preparation) : std::nullopt;
  const NetworkConfig network = config.network;
  // What a tile is built from; the source's other dimensions (~26 B a point of LAS 1.2) would
  // stay beside the features while they are computed, in the pass's peak.
  std::vector<std::string> kept = datasetInputChannels(data.dataset->options());
  kept.push_back(data.dataset->options().labelAttribute);
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t t = 0; t < files.size(); ++t) {
    auto record = std::make_shared<nlohmann::json>(nlohmann::json::object());
    const PairFiles f = files[t];
    TilePairLoader load = [f, prepare, network, features, record, kept](Progress& p) {
      SubProgress read(p, 0.0, 0.5), compute(p, 0.5, 1.0);
      EpochPair pair = loadEpochPair(f.epoch1, f.epoch2, read);
      if (prepare) *record = preparePair(pair, *prepare, read);
      for (PointCloud* epoch : {&pair.epoch1(), &pair.epoch2()}) {
        epoch->retainAttributes(kept);
        epoch->dropSourceGrid();  // the records of a grid finer than float: for writing, not training
      }
      ensureNetworkInputs(pair, network, features, compute);
      return pair;
    };
    SubProgress one(progress, double(t) / double(files.size()), double(t + 1) / double(files.size()));
    data.dataset->addStreamedTile(f.name, std::move(load), one);
    data.preparations[t] = *record;
  }
  data.indexSeconds = secondsSince(t0);
  const std::string held = std::to_string(data.dataset->residentBytes() >> 20) + " MiB held";
  if (data.dataset->streamed())
    logInfo(std::to_string(files.size()) + " tiles streamed, at most " + std::to_string(data.dataset->residentCapacity()) +
            " resident (" + held + ")");
  else
    logInfo(std::to_string(files.size()) + " tiles indexed, all resident (" + held + ")");
  return data;
}

void ensureNetworkInputs(EpochPair& pair, const NetworkConfig& network, const FeatureOptions& features, Progress& progress) {
  if (!network.inputFeatures) return;
  SubProgress featuring(progress, 0.0, network.takesChangeContext() ? 0.8 : 1.0), context(progress, 0.8, 1.0);
  ensureFeatureChannels(pair, features, featuring);
  if (network.takesChangeContext()) ensureChangeContextChannels(pair, network.changeContextOptions(), context);
}

ModelConfig TrainSettings::resolve(bool supervised) const {
  ModelConfig c = ModelConfig::preset(preset);
  if (supervised && c.training.supervisedEpochs > 0) c.training.epochs = c.training.supervisedEpochs;
  if (supervised && c.data.supervisedAugmentMinKeep > 0) c.data.augmentMinKeep = c.data.supervisedAugmentMinKeep;
  if (backbone) c.network.backbone = *backbone;
  if (inputFeatures) c.network.inputFeatures = *inputFeatures;
  if (!c.network.inputFeatures) c.network.changeContext = false;  // it follows f0..f9: without them, none
  if (clusters) {
    if (*clusters < 2 || *clusters > 65534) throw UsageError("--k must be in 2..65534");
    c.network.clusters = *clusters;
  }
  if (epochs) {
    if (*epochs < 1) throw UsageError("--epochs must be >= 1");
    c.training.epochs = *epochs;
  }
  if (clusterCylinders) {
    if (*clusterCylinders < 0) throw UsageError("--cluster-cylinders must be >= 0 (0: every grid cylinder)");
    c.training.clusterCylinders = *clusterCylinders;
  }
  return c;
}

std::vector<std::vector<std::int32_t>> readTruthPerTile(const TrainingData& data, const std::string& truth) {
  std::vector<std::vector<std::int32_t>> out;
  if (truth.empty()) return out;
  if (fs::is_regular_file(truth)) {
    if (data.pairs.size() != 1)
      throw UsageError("--truth FILE is for one pair; with a directory of pairs give an attribute name (e.g. label_ch) "
                       "or a directory of per-tile truth (<tile>.txt)");
    out.push_back(readPerPointValues(truth));
    if (out[0].size() != data.pairs[0].epoch2().size())
      throwFileError(truth, std::to_string(out[0].size()) + " labels for " +
                                std::to_string(data.pairs[0].epoch2().size()) + " epoch-2 points of " +
                                data.files[0].epoch2);
    return out;
  }
  if (fs::is_directory(truth)) {
    std::vector<std::string> names;
    std::vector<std::size_t> counts;
    for (std::size_t t = 0; t < data.pairs.size(); ++t) {
      names.push_back(data.files[t].name);
      counts.push_back(data.pairs[t].epoch2().size());
    }
    return readTileValues(filesForTiles(names, truthFilesByTile(truth), truth, "truth"), "", counts);
  }
  for (std::size_t t = 0; t < data.pairs.size(); ++t) {
    if (!data.pairs[t].epoch2().find(truth))
      throwFileError(data.files[t].epoch2, "--truth: no file or directory named '" + truth + "' and no such attribute in epoch 2");
    out.push_back(integerValues(data.pairs[t].epoch2(), truth));
  }
  return out;
}

std::vector<std::vector<float>> similarityPerTile(TrainingData& data, const std::string& source,
                                                  const std::vector<std::vector<std::int32_t>>& truthPerTile,
                                                  const ClassSchema& schema, Progress& progress) {
  std::vector<std::vector<float>> out;
  if (source.empty()) return out;
  if (source != "truth" && source != "c2c-otsu" && source != "m3c2")
    throw UsageError("--contrastive: expected c2c-otsu, m3c2 or truth, found '" + source + "'");
  if (source == "truth" && truthPerTile.empty()) throw UsageError("--contrastive truth needs --truth");
  for (std::size_t t = 0; t < data.pairs.size(); ++t) {
    SubProgress step(progress, double(t) / double(data.pairs.size()), double(t + 1) / double(data.pairs.size()));
    const EpochPair& pair = data.pairs[t];
    std::vector<std::uint8_t> unchanged(pair.epoch2().size());
    if (source == "truth") {
      for (std::size_t i = 0; i < unchanged.size(); ++i) unchanged[i] = truthPerTile[t][i] == schema.ids[0];
    } else if (source == "c2c-otsu") {
      const C2CResult c2c = computeC2C(pair, {}, step);
      // The threshold from the points epoch 1 covers (registration/coverage.h); the others, far
      // from any epoch-1 point, stay "not unchanged".
      const double t = otsuThreshold(coveredOnly(c2c.distance, epoch2Coverage(pair, FeatureOptions{}.radius)));
      const std::vector<std::uint8_t> changed = changedAbove(c2c.distance, t);
      for (std::size_t i = 0; i < unchanged.size(); ++i) unchanged[i] = !changed[i];
    } else {
      // Radii of 1.5 m / 5 m half-length: a few metres of context at 1 m dl0, as M3C2 is used on ALS.
      M3C2Options m;
      m.normalRadius = 1.5;
      m.cylinderRadius = 1.5;
      m.cylinderHalfLength = 5.0;
      std::vector<std::uint32_t> all(pair.epoch2().size());
      for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
      const M3C2Result r = computeM3C2(pair, all, m, step);
      for (std::size_t i = 0; i < unchanged.size(); ++i) unchanged[i] = !r.significant[i];
    }
    const DatasetTile& tile = data.dataset->tile(t);
    std::vector<double> sum(tile.dl0Second.size(), 0.0), count(tile.dl0Second.size(), 0.0);
    for (std::size_t i = 0; i < unchanged.size(); ++i) {
      sum[tile.voxelOfRaw2[i]] += unchanged[i];
      count[tile.voxelOfRaw2[i]] += 1;
    }
    std::vector<float> y(sum.size());
    for (std::size_t v = 0; v < y.size(); ++v) y[v] = count[v] > 0 ? float(sum[v] / count[v]) : 0.0f;
    out.push_back(std::move(y));
  }
  if (source == "truth")
    logWarning("--contrastive truth: the ground truth's unchanged class steers training (supervision; the reference's "
               "AHN feature dataset does this silently) — scores are then not unsupervised");
  return out;
}

ModelConfig withClassifierHead(ModelConfig c, const ClassSchema& schema) {
  c.network.head = HeadKind::Classifier;
  c.network.clusters = schema.size();
  c.classes = schema.toJson().dump();
  return c;
}

ClassSchema classSchemaOf(const ChangeSegmentationModel& model, const std::string& modelPath) {
  const ModelConfig& c = model.config();
  if (c.network.head != HeadKind::Classifier || c.classes.empty())
    throwFileError(modelPath, "a DC3DCD model (pseudo-clusters), not a supervised one (classes)");
  const ClassSchema schema = ClassSchema::fromJson(nlohmann::json::parse(c.classes), modelPath + " (classes)");
  if (schema.size() != c.network.clusters) throwFileError(modelPath, "its classes do not match its classifier head");
  return schema;
}

TrainJobResult runTrainJob(TrainingData& data, const TrainJobOptions& options, Progress& progress,
                           const std::function<void(const std::vector<EpochRecord>&)>& onEpoch) {
  if (options.modelPath.empty()) throw UsageError("train: give -o MODEL");
  TrainJobResult result;
  const bool supervised = !options.supervised.labels.empty();
  result.config = options.settings.resolve(supervised);
  if (supervised) {
    if (options.settings.clusters)
      throw UsageError("--k is DC3DCD's number of pseudo-clusters; a supervised network has one output per class");
    if (!options.contrastive.empty()) throw UsageError("--contrastive is a DC3DCD term; not with --supervised");
    std::vector<const EpochPair*> pairs;
    for (const EpochPair& p : data.pairs) pairs.push_back(&p);
    result.labels = readTrainingLabels(options.supervised, data.files, pairs);
    result.config = withClassifierHead(result.config, result.labels->schema);
    const char* from = options.settings.epochs ? "--epochs"
                       : result.config.training.supervisedEpochs > 0 ? "the preset's training.supervisedEpochs"
                                                                      : "the preset's training.epochs";
    logInfo("supervised training on " + result.labels->source + ", " + std::to_string(result.config.training.epochs) +
            " epochs (" + from + ")");
  }
  result.checkpointPath = options.modelPath + ".checkpoint";
  result.logCsvPath = options.modelPath + ".log.csv";
  result.logJsonPath = options.modelPath + ".log.jsonl";
  // Under mpirun, rank 0 writes the files; the others train alike and write nothing.
  const bool writes = !options.ranks || options.ranks->rank() == 0;
  TrainerOptions to;
  to.config = result.config;
  to.seed = options.settings.seed;
  to.ranks = options.ranks;
  to.sharedTiles = options.sharedTiles;
  if (writes) to.checkpointPath = result.checkpointPath;
  to.truthPerTile = readTruthPerTile(data, options.truth);
  if (!to.truthPerTile.empty()) to.truthSchema = supervised ? result.labels->schema : ClassSchema::load(options.truthSchema);
  if (supervised)
    for (std::size_t t = 0; t < data.pairs.size(); ++t)
      to.classLabelsPerTile.push_back(dl0ClassLabels(data.dataset->tile(t), result.labels->tiles[t].classIndex));
  to.similarityPerTile = similarityPerTile(data, options.contrastive, to.truthPerTile, to.truthSchema, progress);
  to.batchWorkers = options.batchWorkers;
  to.onEpoch = [&](const std::vector<EpochRecord>& log) {
    if (!writes) return;
    writeTextFileAtomically(result.logCsvPath, epochLogCsv(log));
    writeTextFileAtomically(result.logJsonPath, epochLogJsonLines(log));
    if (onEpoch) onEpoch(log);
  };
  nlohmann::json config = nlohmann::json::parse(result.config.toJson());
  nlohmann::json inputs = nlohmann::json::array();
  for (std::size_t t = 0; t < data.files.size(); ++t) {
    const PairFiles& f = data.files[t];
    inputs.push_back({{"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"name", f.name}, {"preparation", data.preparations[t]}});
  }
  config["inputs"] = inputs;
  if (!options.cutFrom.is_null()) config["cut_from"] = options.cutFrom;
  config["features"] = {{"knn", options.settings.features.knn}, {"radius_m", options.settings.features.radius}};
  config["resume"] = options.resume;
  if (options.ranks && options.ranks->size() > 1)  // data-parallel: "inputs" are rank 0's tiles
    config["mpi"] = {{"ranks", options.ranks->size()}, {"shared_tiles", options.sharedTiles}};
  config["monitoring_truth"] = options.truth;
  config["contrastive"] = options.contrastive.empty() ? "off" : options.contrastive;
  config["objective"] = supervised ? "supervised" : "deep-clustering";
  if (supervised) config["supervised"] = result.labels->record;
  result.record = makeRunRecord("train", options.settings.seed, config);

  if (options.releaseClouds)
    for (EpochPair& pair : data.pairs) {
      pair.epoch1() = PointCloud();  // the moved-from buffers go with the temporary
      pair.epoch2() = PointCloud();
    }
  const auto t0 = std::chrono::steady_clock::now();
  DeepClusterTrainer trainer(*data.dataset, to);
  result.training = trainer.train(options.resume, progress);
  result.trainSeconds = secondsSince(t0);
  if (!writes) return result;
  trainer.model().save(options.modelPath);
  nlohmann::json record = result.record;
  nlohmann::json log = nlohmann::json::array();
  for (const EpochRecord& r : result.training.log) log.push_back(r.toJson());
  record["log"] = log;
  record["train_seconds"] = result.trainSeconds;
  writeJsonFile(options.modelPath + ".json", record);
  return result;
}

namespace {

// Tile t's epoch-2 points predicted (dl0 clusters brought to the raw points); a cut tile's
// epoch 2 is cut to its core, its prediction too.
RawPrediction predictCorePoints(ChangeSegmentationModel& model, TrainingData& data, std::size_t t, Progress& progress) {
  const std::vector<std::uint32_t>* core = t < data.core2.size() && !data.core2[t].empty() ? &data.core2[t] : nullptr;
  const CloudPrediction dl0 = predictTileDl0Clusters(model, *data.dataset, t, 0, progress, core);
  EpochPair& pair = data.pairs[t];
  RawPrediction p = toRawPoints(dl0, data.dataset->tile(t), pair.epoch2());
  if (core) {  // a cut tile: its buffer is not its output
    p = p.subset(*core);
    pair.epoch2() = pair.epoch2().subset(*core);
  }
  return p;
}

// What the cluster statistics measure per epoch-2 point against epoch 1 (none for a supervised
// model, which writes a change map instead).
PointChange pointChangeFor(const EpochPair& pair, bool supervised) {
  if (supervised) return {};
  const PlanarGrid grid1(pair.epoch1().positions(), pair.epoch1().size());
  return pointChangeOf(pair, grid1);
}

struct WrittenPrediction {
  nlohmann::json stats;
  double statsSeconds = 0;
};

void warnUncovered(const std::string& name, std::size_t uncovered, bool classes) {
  if (uncovered)
    logWarning(name + ": " + std::to_string(uncovered) + " epoch-2 points lie in no grid cylinder; they take the " +
               (classes ? "class" : "cluster") + " of the nearest covered point (flagged covered = 0)");
}

// The statistics --stats writes: the cluster table, K and the uncovered points.
nlohmann::json predictionStats(const ChangeSegmentationModel& model, const ClusterStatsTable& table, std::size_t uncovered) {
  nlohmann::json stats = table.toJson();
  stats["clusters_k"] = model.config().network.clusters;
  stats["uncovered_points"] = uncovered;
  return stats;
}

void writePredictionStats(const std::string& path, const nlohmann::json& stats, const nlohmann::json& record) {
  if (path.empty()) return;
  nlohmann::json withRecord = stats;
  withRecord["run"] = record;
  writeJsonFile(path, withRecord);
}

// Epoch 2's points as predict writes them: their inputs but the change context, then the
// cluster, its margin, whether a cylinder covered them, and the run record.
void addPredictionChannels(PointCloud& e2, const RawPrediction& p, const nlohmann::json& record) {
  removeChangeContextChannels(e2);  // this pair's only (after the statistics, which do not read it)
  addClusterChannel(e2, p.cluster);
  e2.add("cluster_margin", p.margin, "mean log-probability margin of the cluster (confidence)");
  e2.add("covered", p.covered, "1: in a prediction cylinder, 0: took the nearest covered point's cluster");
  attachRunRecord(e2, record);
}

// A supervised model's class codes of its per-point class indices.
std::vector<int> classCodes(const ClassSchema& classes, const std::vector<std::int32_t>& index) {
  std::vector<int> code(index.size());
  for (std::size_t i = 0; i < code.size(); ++i) code[i] = classes.ids[std::size_t(index[i])];
  return code;
}

void addCoveredClassChannel(PointCloud& map, const std::vector<std::uint8_t>& covered) {
  map.add("covered", covered, "1: in a prediction cylinder, 0: took the nearest covered point's class");
}

// One tile's outputs from its epoch-2 points `e2` (their inputs there), their prediction and
// their change against epoch 1 (pointChangeFor): `e2` gets the output channels.
WrittenPrediction writePrediction(const ChangeSegmentationModel& model, const std::optional<ClassSchema>& classes,
                                  const std::string& name, PointCloud& e2, const RawPrediction& p,
                                  const PointChange& change, const PredictOutputs& out, const nlohmann::json& record,
                                  Progress& progress) {
  warnUncovered(name, p.uncoveredPoints, classes.has_value());
  SubProgress writeStep(progress, 0.5, 1.0);
  if (classes) {  // a supervised model: the change map itself
    PointCloud map = e2;
    removeChangeContextChannels(map);  // this pair's only
    addCoveredClassChannel(map, p.covered);
    const std::vector<int> code = classCodes(*classes, p.cluster);
    const ChangeMapExportResult written = exportClassMap(std::move(map), code, *classes, {{}, p.confidence},
                                                         predictMapOptions(out, record), {{"uncovered_points", p.uncoveredPoints}}, writeStep);
    if (!out.textPath.empty()) writePerPointValues(out.textPath, std::vector<std::int32_t>(code.begin(), code.end()));
    return {written.report, 0.0};
  }
  const auto t0 = std::chrono::steady_clock::now();
  progress.report(0.0, "cluster statistics");
  nlohmann::json stats = predictionStats(model, statisticsFromPointChange(e2, p.cluster, change, {}), p.uncoveredPoints);
  const double statsSeconds = secondsSince(t0);
  addPredictionChannels(e2, p, record);
  writeEpochResult(e2, p.cluster, {out.cloudPath, out.textPath}, writeStep);
  writePredictionStats(out.statsPath, stats, record);
  return {std::move(stats), statsSeconds};
}

std::optional<ClassSchema> classesOf(const ChangeSegmentationModel& model) {
  if (model.config().network.head != HeadKind::Classifier) return std::nullopt;
  return classSchemaOf(model, "the model");
}

}  // namespace

PredictJobResult runPredictJob(ChangeSegmentationModel& model, TrainingData& data, const std::vector<PredictOutputs>& outputs,
                               const nlohmann::json& record, Progress& progress) {
  if (outputs.size() != data.pairs.size())
    throw Error("prediction: " + std::to_string(outputs.size()) + " sets of outputs for " +
                std::to_string(data.pairs.size()) + " tiles");
  PredictJobResult result;
  const std::optional<ClassSchema> classes = classesOf(model);
  for (std::size_t t = 0; t < data.pairs.size(); ++t) {
    const double n = double(data.pairs.size());
    SubProgress tileStep(progress, double(t) / n, double(t + 1) / n);
    SubProgress predictStep(tileStep, 0.0, 0.8), writeStep(tileStep, 0.8, 1.0);
    const auto t0 = std::chrono::steady_clock::now();
    result.tiles.push_back(predictCorePoints(model, data, t, predictStep));
    result.predictSeconds += secondsSince(t0);
    EpochPair& pair = data.pairs[t];
    const auto t1 = std::chrono::steady_clock::now();
    const PointChange change = pointChangeFor(pair, classes.has_value());
    result.statsSeconds += classes ? 0.0 : secondsSince(t1);
    WrittenPrediction w = writePrediction(model, classes, data.files[t].name, pair.epoch2(), result.tiles.back(), change,
                                          outputs[t], record, writeStep);
    result.statsSeconds += w.statsSeconds;
    result.stats.push_back(std::move(w.stats));
  }
  return result;
}

namespace {

// Values of a part of a tile's points put at their places `at` in the tile's.
template <class T>
void placeValues(std::vector<T>& tile, const std::vector<T>& part, const std::vector<std::uint32_t>& at) {
  for (std::size_t k = 0; k < at.size(); ++k) tile[at[k]] = part[k];
}

// A tile's cells written as they come: each cell's points to their places in the tile's file
// (LasPartsWriter), a DC3DCD model's statistics added (ClusterStatsAccumulator), a supervised
// model's change map tallied (ClassMapParts). What stays of the tile is each point's cluster (a
// class index: supervised), 4 bytes a point, for the text column and --truth.
struct StreamedCells {
  const ChangeSegmentationModel& model;
  const std::optional<ClassSchema>& classes;
  const PredictOutputs& out;
  const nlohmann::json& record;
  LasContent planned;  // the tile's file, for the LAS writer's plan
  std::optional<LasPartsWriter> cloud;
  std::optional<ClassMapParts> map;
  ClusterStatsAccumulator stats;
  RawPrediction prediction;  // the clusters alone, and the uncovered count
  double statsSeconds = 0;

  void add(EpochPair& pair, const RawPrediction& part, const std::vector<std::uint32_t>& at, std::size_t n) {
    if (prediction.cluster.empty()) prediction.cluster.assign(n, 0);
    placeValues(prediction.cluster, part.cluster, at);
    prediction.uncoveredPoints += part.uncoveredPoints;
    PointCloud& e2 = pair.epoch2();
    if (classes) {  // the change map itself
      addCoveredClassChannel(e2, part.covered);
      if (!map) map.emplace(*classes, predictMapOptions(out, record), planned);
      map->add(std::move(e2), classCodes(*classes, part.cluster), {{}, part.confidence}, at);
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    stats.add(e2, part.cluster, pointChangeFor(pair, false));
    statsSeconds += secondsSince(t0);
    if (out.cloudPath.empty()) return;
    addPredictionChannels(e2, part, record);
    if (!cloud) cloud.emplace(e2, planned, out.cloudPath);
    cloud->write(e2, at);
  }

  // The files that come once every cell is in; the statistics (the map's report: supervised).
  nlohmann::json commit(const std::string& name, Progress& progress) {
    warnUncovered(name, prediction.uncoveredPoints, classes.has_value());
    if (classes) {
      const std::vector<int> code = classCodes(*classes, prediction.cluster);
      if (!map) map.emplace(*classes, predictMapOptions(out, record), planned);
      const nlohmann::json report = map->commit({{"uncovered_points", prediction.uncoveredPoints}}, progress).report;
      if (!out.textPath.empty()) writePerPointValues(out.textPath, std::vector<std::int32_t>(code.begin(), code.end()));
      return report;
    }
    if (cloud) cloud->commit(progress);
    if (!out.textPath.empty()) writePerPointValues(out.textPath, prediction.cluster);
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json table = predictionStats(model, stats.table(), prediction.uncoveredPoints);
    statsSeconds += secondsSince(t0);
    writePredictionStats(out.statsPath, table, record);
    return table;
  }
};

// A cell's window and its prediction data; `at`: its core points' places in the file.
TrainingData cellData(const StreamedPair& mosaic, std::size_t file, const StreamedPair::FileCell& cell, double buffer,
                      const ModelConfig& config, const PairFiles& files, std::vector<std::uint32_t>& at, Progress& read,
                      Progress& index) {
  try {
    std::vector<std::uint32_t> core2;
    EpochPair window = mosaic.fileCellWindow(file, cell, buffer, core2, at, read);
    return windowPredictionData(std::move(window), std::move(core2), config, files, index);
  } catch (const Cancelled&) {
    throw;
  } catch (const Error& e) {
    throw CellUnreadable(e.what());
  }
}

}  // namespace

PredictJobResult predictFileInCells(ChangeSegmentationModel& model, const StreamedPair& mosaic, std::size_t file,
                                    const PairFiles& files, double cellSize, const PredictOutputs& out,
                                    const nlohmann::json& record, Progress& progress) {
  const ModelConfig& config = model.config();
  const std::optional<ClassSchema> classes = classesOf(model);
  if (!out.cloudPath.empty() && formatFromExtension(out.cloudPath) != FileFormat::Las &&
      formatFromExtension(out.cloudPath) != FileFormat::Laz)
    throw UsageError(out.cloudPath + ": a tile predicted cell by cell is written as LAS or LAZ");
  const double buffer = predictionBuffer(config);
  SubProgress plan(progress, 0.0, 0.05), cellsStep(progress, 0.05, 0.95), writeStep(progress, 0.95, 1.0);
  StreamedCells streamed{model, classes, out, record, {}, {}, {}, {}, {}, 0};
  const std::vector<StreamedPair::FileCell> cells =
      mosaic.fileCells(file, cellSize, plan, [&](const PointCloud& block) { streamed.planned.merge(LasContent::of(block)); });
  const std::size_t n = mosaic.filePoints2(file);
  PredictJobResult result;
  std::size_t placed = 0;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    SubProgress step(cellsStep, double(c) / double(cells.size()), double(c + 1) / double(cells.size()));
    SubProgress read(step, 0.0, 0.2), index(step, 0.2, 0.3), predict(step, 0.3, 0.95);
    std::vector<std::uint32_t> at;
    TrainingData data = cellData(mosaic, file, cells[c], buffer, config, files, at, read, index);
    const auto t0 = std::chrono::steady_clock::now();
    const RawPrediction part = predictCorePoints(model, data, 0, predict);
    result.predictSeconds += secondsSince(t0);
    EpochPair& pair = data.pairs[0];
    removeChangeContextChannels(pair.epoch2());  // the network's input only: not kept, not written
    streamed.add(pair, part, at, n);
    placed += at.size();
  }
  if (placed != n)
    throw Error(files.epoch2 + ": " + std::to_string(placed) + " of its " + std::to_string(n) +
                " points predicted cell by cell (the file changed?)");
  result.stats.push_back(streamed.commit(files.name, writeStep));
  result.statsSeconds = streamed.statsSeconds;
  result.tiles.push_back(std::move(streamed.prediction));
  return result;
}

PredictJobResult runPredictJob(ChangeSegmentationModel& model, TrainingData& data, const PredictOutputs& outputs,
                               const nlohmann::json& record, Progress& progress) {
  if (data.pairs.size() != 1)
    throw Error("prediction: one set of outputs for " + std::to_string(data.pairs.size()) + " tiles");
  return runPredictJob(model, data, std::vector<PredictOutputs>{outputs}, record, progress);
}

double predictionBuffer(const ModelConfig& config) {
  const double r = config.data.cylinderRadius, d = config.data.firstGridSize;
  const double s = config.data.gridSpacing > 0 ? config.data.gridSpacing : r / 2;
  return std::ceil(std::max(2 * r, r + s * std::sqrt(2.0)) + d * std::sqrt(2.0));
}

TrainingData tilePredictionData(const EpochPair& whole, const PlanTile& tile, const ModelConfig& config,
                                const PairFiles& files, Progress& progress, std::vector<std::uint32_t>* coreSource2) {
  if (config.network.inputFeatures && (!whole.epoch1().has("f0") || !whole.epoch2().has("f0")))
    throw Error("tiles: the input features must be computed on the whole pair before it is cut (internal)");
  const ChangeContextOptions context = config.network.changeContextOptions();
  if (config.network.takesChangeContext() &&
      (!hasChangeContextChannels(whole.epoch1(), context) || !hasChangeContextChannels(whole.epoch2(), context)))
    throw Error("tiles: the change context must be computed on the whole pair before it is cut (internal)");
  CutTile cut = cutTile(whole, tile, predictionBuffer(config));
  if (coreSource2) {
    coreSource2->clear();
    for (const std::uint32_t i : cut.core2) coreSource2->push_back(cut.source2[i]);
  }
  return windowPredictionData(std::move(cut.pair), std::move(cut.core2), config, files, progress);
}

TrainingData windowPredictionData(EpochPair window, std::vector<std::uint32_t> core2, const ModelConfig& config,
                                  const PairFiles& files, Progress& progress) {
  std::vector<EpochPair> pairs;
  pairs.push_back(std::move(window));
  TrainingData data = trainingDataFromPairs(std::move(pairs), {files}, config, {}, progress);
  data.core2 = {std::move(core2)};
  return data;
}

ChangeMapExportOptions predictMapOptions(const PredictOutputs& out, const nlohmann::json& config) {
  ChangeMapExportOptions x;
  x.lasPath = out.cloudPath;
  x.reportPath = out.statsPath;
  x.command = "predict";
  x.config = config;
  return x;
}

PredictOutputs tileOutputs(const PredictOutputs& dirs, const std::string& tile) {
  const auto in = [&](const std::string& dir, const char* suffix) {
    return dir.empty() ? std::string() : tileOutputPath(dir, tile, suffix);
  };
  return {in(dirs.cloudPath, ".las"), in(dirs.textPath, ".txt"), in(dirs.statsPath, "_stats.json")};
}

}  // namespace dc3dcd
