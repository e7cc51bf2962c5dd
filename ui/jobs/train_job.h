// DC3DCD training from the studio: the CLI's `run` (train → checkpoint after every epoch → model →
// predict the whole epoch 2) on a private copy of the loaded pair, in a worker thread, with the
// same files as `dc3dcd run -o DIR`: DIR/model.dc3dcd (+ .checkpoint, .log.csv, .log.jsonl, .json)
// and DIR/clusters.las (cluster_id, cluster_margin, covered), so a run started in the studio can be
// resumed by the CLI and the other way round. No Torch header here (plain structs only).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/progress.h"
#include "eval/class_schema.h"
#include "jobs/studio_jobs.h"
#include "train/epoch_record.h"

namespace dc3dcd::ui {

struct TrainRequest {
  std::string preset = "cpu";       // "cpu", "paper" or a preset file
  std::string backbone;             // "efskpconv" / "siamkpconv"; empty: the preset's
  int clusters = 0, epochs = 0;     // 0: the preset's
  int inputFeatures = -1;           // -1: the preset's, 0 off, 1 on
  std::uint64_t seed = 1;
  bool resume = false;              // continue from DIR/model.dc3dcd.checkpoint (`--resume`)
  // "" DC3DCD (clusters to name); else an epoch-2 attribute of class ids (label_ch) the network
  // learns (`train --supervised ATTR`, the schema's classes), predicted as a class map.
  std::string supervised;
  std::string schema = "urb3dcd";   // the class ids' schema (supervised)
  std::string outDir;               // the run folder (created)
};

// The run folder the studio proposes for a pair: beside epoch 2, named after it.
std::string defaultTrainDir(const std::string& epoch2Path);
// DIR/model.dc3dcd, DIR/clusters.las (a supervised model's change map: DIR/change_map.las), and
// whether DIR holds a checkpoint to resume from.
std::string trainModelPath(const std::string& outDir);
std::string trainClustersPath(const std::string& outDir);
std::string trainChangeMapPath(const std::string& outDir);
bool hasTrainCheckpoint(const std::string& outDir);

struct TrainedClusters {
  // DC3DCD: the predicted clusters (source = DIR/clusters.las). Supervised: the class map as
  // clusters (review/class_map_clusters.h; source = DIR/change_map.clusters.txt), `classOf` naming
  // each, `networkClass` the class code per epoch-2 point.
  LoadedClusters clusters;
  std::vector<std::int32_t> networkClass;
  std::map<std::int32_t, int> classOf;
  std::optional<ClassSchema> schema;  // supervised: the model's classes (the session's schema)
  std::vector<EpochRecord> log;      // every epoch, resumed ones included
  int resumedFromEpoch = 0;
  double trainSeconds = 0;
};

// Throws UsageError on a bad request (unknown preset or backbone, K out of range), Cancelled when
// asked (the checkpoint of the last finished epoch stays: resume continues there). `onEpoch` is
// called on the worker thread after every epoch with the whole log so far.
TrainedClusters trainJob(const LoadedPair& pair, const TrainRequest& request, Progress& progress,
                         const std::function<void(const std::vector<EpochRecord>&)>& onEpoch = {});

}  // namespace dc3dcd::ui
