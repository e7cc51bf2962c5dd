// Refine from the analyst's names (`dc3dcd refine SESSION -o refined.las`, or headless from a
// mapping JSON and its clusters file): a named cluster gives all of its points one class, so a
// cluster that mixes classes stays mixed. Refine fine-tunes the DC3DCD network that made the
// clusters on the analyst's classes instead — the same trainer in supervised mode
// (train/deep_cluster_trainer.h), its prototype layer replaced by a classifier that starts as
// the mapping (each class's row the normalised, size-weighted mean of the prototypes of the
// clusters named with it) — and predicts a class per point, so that mixed clusters split along
// what the network learnt.
//   - Points of unnamed clusters are left out; each labelled point weighs its cluster_margin
//     (the clusters file's; divided by the mean, so the loss keeps its scale), so that the points
//     DC3DCD itself was unsure of count less; `holdout` leaves out the least confident share of
//     the labelled points altogether (their class is then the network's alone).
//   - The truth is the session's (or the mapping's) and nothing else; --truth only scores.
//   - Outputs: the change map as `apply-mapping` writes it (change_class, cluster_id, plus
//     change_confidence), the class column, the report: per class the points of the mapping and
//     of the refined map, their agreement (on all named points and on the held-out ones), the
//     clusters the refined map splits, and with a truth the scores of both maps.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/point_cloud.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/rng.h"
#include "eval/class_schema.h"
#include "review/class_map_clusters.h"
#include "train/epoch_record.h"
#include "workflow/epoch_files.h"

namespace dc3dcd {

// The clusters' model is known neither from the session, the run record nor --model (the studio
// words this its own way: it has no --model).
class RefineModelMissing : public UsageError {
 public:
  using UsageError::UsageError;
};

struct RefineOptions {
  std::string mapping;        // a session file, or a mapping JSON
  std::string clusters;       // the clusters file (a session names its own)
  std::string model;          // the DC3DCD model; default: the session's (ReviewInputs::model), else the
                              // one the clusters file's run record names
  std::string epoch1, epoch2; // default: the session's, else the clusters file's run record's
  std::string outPath;        // the refined change map (.las)
  std::string textPath, reportPath;
  std::string modelOut;       // the refined model (+ .checkpoint, .log.csv/.jsonl); empty: not kept
  std::string reviewClustersPath;  // the clusters file of a session over the refined map (writeRefinedClusters);
                                  // empty: not written
  bool resume = false;        // continue from modelOut + ".checkpoint"
  std::string truth;          // per-point truth of epoch 2 (a file, or an epoch-2 attribute): scores only
  double holdout = 0;         // share of the labelled points, least confident first, left out [0, 0.95]
  bool marginWeights = true;  // weigh the points by cluster_margin
  int epochs = 5;             // fine-tuning epochs (the preset's schedule otherwise)
  double learningRate = 0;    // the fine-tuning's initial learning rate; 0: the preset's
  // Agreement filter (0: off): after the first half of the epochs, a named point the network gives
  // another class with at least this confidence loses its name for the second half (the names of
  // mixed clusters are their majority's; the minority is what refine should split off).
  double filterConfidence = 0;
  // Prior correction (0: off; an engine option, not on the CLI): the classifier's bias gains
  // tau · log(share of the class among the named points) after training (post-hoc logit
  // adjustment: tau > 0 gives back the names' prior that the balanced draw and class weights take
  // away, tau < 0 favours the classes the names under-state). Measured on simulated pairs, every
  // tau tried in [-1, 1] lowered mIoU_ch (docs/benchmarks.md): the balanced training is the better prior.
  double priorCorrection = 0;
  std::uint64_t seed = kDefaultSeed;
  int batchWorkers = 1;
  PairPreparation preparation;  // a session's registration is added to it
};

struct RefineResult {
  std::vector<int> code;          // refined class code per epoch-2 point
  std::vector<int> mappedCode;    // the mapping's (kUnassigned for unnamed clusters)
  std::vector<float> confidence;
  std::vector<float> margin;      // per point: the refined network's log-probability margin (NaN: uncovered)
  std::vector<std::uint8_t> covered, heldOut;  // per point: in a prediction cylinder; left out by --holdout
  std::vector<std::int32_t> cluster;           // the clusters file's ids (splits applied)
  std::vector<EpochRecord> log;
  nlohmann::json report;          // what reportPath receives
  double agreement = 0;           // share of the named points whose refined class is the mapping's
  double trainSeconds = 0, predictSeconds = 0;
  std::int64_t filteredPoints = 0;  // dl0 points the agreement filter took the name from
  std::string model;              // the DC3DCD model refine started from (runRefineJob)
  ClassMapClusters reviewClusters;  // the refined map as clusters to review (runRefineJob)
};

RefineResult runRefineJob(const RefineOptions& options, Progress& progress = noProgress(),
                          const std::function<void(const std::vector<EpochRecord>&)>& onEpoch = {});

// The step itself on data in memory (runRefineJob's core; the benchmark's): fine-tunes `model` on
// `labels` (one tile, from named clusters: classes, cluster ids and margins) over `data` (the one
// pair, prepared with the model's preset), predicts every point and compares with the mapping
// (RefineResult::report = {"refine": ...}). Writes only options.modelOut's files (model,
// checkpoint, logs). `truth` (raw epoch-2 ids, or empty) is monitoring and scores only.
struct TrainingData;
struct TrainingLabels;
class ChangeSegmentationModel;
RefineResult refineModel(const ChangeSegmentationModel& model, TrainingData& data, TrainingLabels labels,
                         const RefineOptions& options, const std::vector<std::int32_t>& truth,
                         Progress& progress = noProgress(),
                         const std::function<void(const std::vector<EpochRecord>&)>& onEpoch = {});

// refine's prior correction: per class, tau · log(its share among the points with a class index
// >= 0 of `classIndex`), a share of 0 taken as 1e-4.
std::vector<float> namePriorShift(const std::vector<std::int32_t>& classIndex, int classes, double tau);

// The clusters file of a review session over a refined map (the studio's "second session"):
// `epoch2` with `clusters` (clustersOfClassMap's) as cluster_id and the refined network's margin
// as cluster_margin, so that a refine of that session weighs its points and can --holdout as the
// first one could. Written atomically (writeCloud).
void writeRefinedClusters(const std::string& path, PointCloud epoch2, const std::vector<std::int32_t>& clusters,
                          const std::vector<float>& margin);

// The comparison of a refined map with the mapping it came from (the report's "refine" part):
// per class the points of each, their confusion matrix (rows: the mapping, "unnamed" last;
// columns: the refined classes), the agreement on the named points (and on `heldOut`'s points
// when given), and the clusters whose points the refined map splits (a second class on at least
// 10 % of the cluster's points), biggest first.
nlohmann::json compareWithMapping(const std::vector<int>& refinedCode, const std::vector<int>& mappedCode,
                                  const std::vector<std::int32_t>& cluster, const ClassSchema& schema,
                                  const std::vector<std::uint8_t>& heldOut = {});

}  // namespace dc3dcd
