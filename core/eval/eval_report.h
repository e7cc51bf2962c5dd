// Scoring a clustering against ground truth the way the reference evaluates DC3DCD (reference-
// method.md §6): majority mapping cluster → class (on the evaluated data by default), confusion
// matrix and IoU / mIoU_ch / mAcc / OA, NMI on a class-balanced subsample, cluster sizes and
// entropies. The report prints as a human table and as JSON.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "common/rng.h"
#include "eval/class_schema.h"
#include "eval/clustering_metrics.h"
#include "eval/confusion_matrix.h"

namespace dc3dcd {

struct EvalOptions {
  int clusters = 0;               // K; 0 = 1 + the largest cluster id present
  bool classBalancedNmi = true;   // §6.3 rd_eq_sampling; false = NMI on every point
  std::uint64_t seed = kDefaultSeed;  // for the class-balanced subsample
  // A cluster → class-id mapping to apply instead of the majority mapping on this data (the
  // reference's optional plabel_map.txt, computed on the training set). Empty = majority here.
  std::vector<int> mapping;
};

struct EvalReport {
  ClassSchema schema;
  std::int64_t points = 0;
  std::vector<int> mapping;         // cluster → class index (schema order)
  bool majorityMapping = true;      // mapping computed on this data (§6.1 default)
  ConfusionMatrix confusion;        // rows truth, columns mapped prediction (class indices)
  ClassMetrics metrics;
  double nmi = 0;
  bool nmiClassBalanced = true;
  std::int64_t nmiPoints = 0;       // points the NMI was computed on
  ClusterStatistics clusters;

  // Per class: name, IoU, recall, support; then mIoU_ch, mAcc, OA, NMI and cluster statistics.
  std::string table() const;
  nlohmann::json toJson() const;
};

// clusters[i]: cluster id of point i (>= 0); truthIds[i]: its ground-truth label id (a schema id).
// Throws Error on length mismatch, an unknown truth id, a cluster id outside [0, K), or a bad
// mapping.
EvalReport evaluateClustering(const std::vector<std::int32_t>& clusters,
                              const std::vector<std::int32_t>& truthIds, const ClassSchema& schema,
                              const EvalOptions& options = {});

// {"rows": "truth", "columns": "prediction", "counts": [[...], ...]} (the reports' form).
nlohmann::json confusionToJson(const ConfusionMatrix& confusion);

// Label ids → class indices of `schema`; throws Error naming `what`, the point and the known ids.
std::vector<std::int32_t> toClassIndices(const std::vector<std::int32_t>& ids, const ClassSchema& schema,
                                         const char* what);

}  // namespace dc3dcd
