// The DC3DCD commands as jobs the CLI and the studio share: `train` (pairs → model, checkpoint
// and per-epoch log), `predict` (model + pair → a cluster per epoch-2 point, its confidence and
// the per-cluster statistics) and `run` (both on the same data in memory). Inputs are one pair of
// files or a directory of pairs (tiles).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "cloud/pair_tiles.h"
#include "common/progress.h"
#include "data/cylinder_dataset.h"
#include "features/hand_crafted.h"
#include "nn/model_config.h"
#include "predict/cloud_prediction.h"
#include "review/cluster_statistics.h"
#include "train/deep_cluster_trainer.h"
#include "workflow/tile_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd {

// Pairs loaded (with the 10 features when the preset uses them) and indexed as cylinders.
struct TrainingData {
  std::vector<EpochPair> pairs;
  std::vector<PairFiles> files;
  std::unique_ptr<CylinderDataset> dataset;
  std::vector<nlohmann::json> preparations;  // per pair: what the preparation did ({} when none)
  // Per pair, when it is a tile cut out of a larger pair (cloud/pair_tiles.h): the epoch-2 points
  // inside the tile (its core), the only ones prediction writes; none or empty = every point.
  std::vector<std::vector<std::uint32_t>> core2;
  double loadSeconds = 0, featureSeconds = 0, indexSeconds = 0;
};
struct PairPreparation;
// `preparation` (optional): outlier removal / registration of each pair (--register), or the
// ground-offset warning (workflow/epoch_files.h).
TrainingData prepareTrainingData(const std::vector<PairFiles>& files, const ModelConfig& config,
                                 const FeatureOptions& features = {}, Progress& progress = noProgress(),
                                 const PairPreparation* preparation = nullptr);
// The pairs as streamed tiles (CylinderDataset::addStreamedTile under `limits`): each is read,
// prepared and given its features once to be indexed, and again whenever training needs it while
// it is released. `pairs` stays empty: only the dataset holds points. The preparations are those
// of the first read.
TrainingData streamedTrainingData(const std::vector<PairFiles>& files, const ModelConfig& config, ResidencyLimits limits,
                                  const FeatureOptions& features = {}, Progress& progress = noProgress(),
                                  const PairPreparation* preparation = nullptr);
// The same for pairs already in memory (the demo, the studio); `files` names them.
TrainingData trainingDataFromPairs(std::vector<EpochPair> pairs, const std::vector<PairFiles>& files,
                                   const ModelConfig& config, const FeatureOptions& features = {},
                                   Progress& progress = noProgress());

// How far a point's prediction reaches in plan (m): the grid cylinders that hold it (radius r)
// reach 2r, their centres are means over a grid cell (spacing s) within r of it, and dl0 voxels
// (d) must be whole: max(2r, r + s√2) + d√2, rounded up. A tile with this buffer predicts its core
// points exactly as the whole pair does (the 10 input features computed on the whole pair).
double predictionBuffer(const ModelConfig& config);

// The per-point inputs the network takes, where the pair lacks them: f0..f9 (with `features`'
// options) and, with network.changeContext, the change context of each epoch against the other.
// On a whole pair (or a streamed window) before any tile is cut from it: both read neighbours.
void ensureNetworkInputs(EpochPair& pair, const NetworkConfig& network, const FeatureOptions& features = {},
                         Progress& progress = noProgress());

// Tile `tile` of `whole` (whose features the model needs are already there) with its prediction
// buffer, indexed for prediction; core2 set. `files` names it (files.name = the tile's name).
// `coreSource2` (optional) receives, per core point, its index in `whole`'s epoch 2.
TrainingData tilePredictionData(const EpochPair& whole, const PlanTile& tile, const ModelConfig& config,
                                const PairFiles& files, Progress& progress = noProgress(),
                                std::vector<std::uint32_t>* coreSource2 = nullptr);
// A window already cut (a tile with its buffer, its inputs there) indexed for prediction, its
// core the epoch-2 points `core2` (ascending): a given tile of a mosaic among its neighbours'.
TrainingData windowPredictionData(EpochPair window, std::vector<std::uint32_t> core2, const ModelConfig& config,
                                  const PairFiles& files, Progress& progress = noProgress());

// A preset with the command-line overrides applied.
struct TrainSettings {
  std::string preset = "cpu";
  std::optional<Backbone> backbone;
  std::optional<bool> inputFeatures;
  std::optional<int> clusters, epochs;
  std::optional<int> clusterCylinders;  // training.clusterCylinders (0 = every grid cylinder)
  std::uint64_t seed = kDefaultSeed;
  FeatureOptions features;
  // The preset with the overrides; `supervised`: training.epochs becomes the preset's
  // training.supervisedEpochs unless `epochs` is given. Throws UsageError on a bad override.
  ModelConfig resolve(bool supervised = false) const;
};

struct TrainJobOptions {
  TrainSettings settings;
  std::string modelPath;          // the trained model (written at the end, atomically)
  bool resume = false;            // continue from modelPath + ".checkpoint"
  // Ground truth for monitoring: a file of per-point labels (one pair), a directory of per-tile
  // truth (truthFilesByTile, matched by tile name) or an attribute name of every epoch-2 file
  // (e.g. label_ch); empty = none. Never used for training.
  std::string truth;
  std::string truthSchema = "urb3dcd";
  // DC3DCD-V2's y_sim (efskpconv only): "" off, "c2c-otsu" (C2C distance below its Otsu
  // threshold = unchanged), "m3c2" (M3C2 change not significant = unchanged), "truth" (the
  // --truth labels' unchanged class: supervision, for experiments only).
  std::string contrastive;
  // Supervised training (`train --supervised LABELS`, workflow/training_labels.h): the network
  // gets a classifier head over the labels' schema (--classes, or the session's) and learns the
  // labelled points' classes (weighted NLL, cylinders balanced over the classes). Empty labels =
  // DC3DCD. The only truth training ever sees: --truth stays monitoring.
  LabelOptions supervised;
  int batchWorkers = 1;
  // Free the raw clouds once the labels, the truth and the similarity are read (the trainer needs
  // only the dataset's dl0 clouds): `train`, where no prediction follows on the same data.
  bool releaseClouds = false;
  // Data-parallel training (TrainerOptions::ranks, sharedTiles): `data` holds this rank's tiles
  // (or, shared, every tile). Only rank 0 writes the model, checkpoint, log and record.
  Collectives* ranks = nullptr;
  bool sharedTiles = false;
  // train --tile-size: the pair the tiles were cut from and the size, recorded as "cut_from"
  // (the tiles' own files are temporary). Null: the inputs are the files given.
  nlohmann::json cutFrom;
};

struct TrainJobResult {
  ModelConfig config;
  std::optional<TrainingLabels> labels;  // supervised training: what it learnt from
  TrainingResult training;
  nlohmann::json record;          // run record (version, command, seed, configuration)
  std::string checkpointPath, logCsvPath, logJsonPath;
  double trainSeconds = 0;
};

// Trains on `data` (prepared with the same config), writes the model, its checkpoint after every
// epoch, the log (MODEL.log.csv, MODEL.log.jsonl) rewritten after every epoch and the run record
// (MODEL.json).
TrainJobResult runTrainJob(TrainingData& data, const TrainJobOptions& options, Progress& progress = noProgress(),
                           const std::function<void(const std::vector<EpochRecord>&)>& onEpoch = {});

struct PredictOutputs {
  std::string cloudPath, textPath, statsPath;
};

struct PredictJobResult {
  std::vector<RawPrediction> tiles;   // per tile of the data, per raw epoch-2 point (a class index: supervised)
  std::vector<nlohmann::json> stats;  // per tile: its per-cluster statistics (what --stats writes)
  double predictSeconds = 0, statsSeconds = 0;
};

// Predicts every epoch-2 point of every tile, one tile after the other (predictTileDl0Clusters:
// each tile as it would be alone), and writes tile t's outputs[t] (a copy of epoch 2 with
// cluster_id, cluster_margin and covered; the text column; the statistics JSON; an empty path is
// not written). One entry of `outputs` per tile.
// A supervised model (classifier head) writes the change map instead: change_class (its class
// codes), change_confidence and covered; the text column holds the class codes, and statsPath
// receives the change map's report (per-class points and plan areas).
PredictJobResult runPredictJob(ChangeSegmentationModel& model, TrainingData& data, const std::vector<PredictOutputs>& outputs,
                               const nlohmann::json& record, Progress& progress = noProgress());
// A pair with core2 writes, and returns in `tiles`, its core points only.
// The same for data of exactly one tile.
PredictJobResult runPredictJob(ChangeSegmentationModel& model, TrainingData& data, const PredictOutputs& outputs,
                               const nlohmann::json& record, Progress& progress = noProgress());

class StreamedPair;
// A cell of a given tile that cannot be read as a window (an epoch with no point in it).
class CellUnreadable : public Error {
 public:
  using Error::Error;
};
// A mosaic's given tile `file` (workflow/streamed_pair.h) predicted cell by cell and written to
// `out`, as runPredictJob writes a tile: squares of `cellSize` m over its points, each read with its
// prediction buffer of the campaign around it and predicted alone. What the tile predicted in one
// window writes, but for float rounding: a cell's cylinders go through the network in other
// batches (the margins' last bits, a cluster where two nearly tie), and the statistics are summed
// cell after cell. Each cell's points go to their places in the tile's LAS/LAZ file as they are
// predicted, its statistics (a supervised model: its change map's tallies) added cell by cell, so
// memory is bounded by one cell's window and 4 bytes per point of the tile (its clusters, returned
// in `tiles`). `files` names the tile. Throws
// CellUnreadable when a cell cannot be read (an epoch with no point in its window); nothing is
// written then.
PredictJobResult predictFileInCells(ChangeSegmentationModel& model, const StreamedPair& mosaic, std::size_t file,
                                    const PairFiles& files, double cellSize, const PredictOutputs& out,
                                    const nlohmann::json& record, Progress& progress = noProgress());

struct ChangeMapExportOptions;
// How predict writes a per-point classifier's change map (a supervised model, a forest): the
// cloud to out.cloudPath, the report to out.statsPath, `config` in the run record.
ChangeMapExportOptions predictMapOptions(const PredictOutputs& out, const nlohmann::json& config);

// The outputs of one tile when each path of `dirs` names a directory (empty: none), under the
// tile's name: <cloud dir>/<tile>.las, <text dir>/<tile>.txt, <stats dir>/<tile>_stats.json.
PredictOutputs tileOutputs(const PredictOutputs& dirs, const std::string& tile);

// DC3DCD-V2's y_sim per tile and epoch-2 dl0 point: the share of the voxel's raw points that the
// source calls unchanged (the reference averages inside the voxels too). `truthPerTile` is needed
// for "truth" only.
std::vector<std::vector<float>> similarityPerTile(TrainingData& data, const std::string& source,
                                                  const std::vector<std::vector<std::int32_t>>& truthPerTile,
                                                  const ClassSchema& schema, Progress& progress = noProgress());

// The class schema of a supervised model (its classifier head's classes); throws Error naming the
// model for a DC3DCD model.
ClassSchema classSchemaOf(const ChangeSegmentationModel& model, const std::string& modelPath);

// `base` with a classifier head over `schema` (supervised training, refine).
ModelConfig withClassifierHead(ModelConfig base, const ClassSchema& schema);

// Ground-truth label ids per tile and raw epoch-2 point (see TrainJobOptions::truth).
std::vector<std::vector<std::int32_t>> readTruthPerTile(const TrainingData& data, const std::string& truth);

}  // namespace dc3dcd
