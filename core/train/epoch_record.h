// What the trainer logs for every epoch (CSV and JSON lines, the studio's live curves): the
// training loss, the stability of the clustering (NMI between this epoch's and the previous
// epoch's pseudo-labels, cluster-size entropy, empty clusters), the time of each phase and, when
// ground truth was given for monitoring, the majority-mapping scores of the pseudo-labels (never
// used for training).
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dc3dcd {

struct EpochRecord {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

  int epoch = 0;                   // 1-based
  double learningRate = 0;
  double loss = kNone, nll = kNone;  // means over the epoch's training steps
  double contrastive = kNone;      // DC3DCD-V2's mean(0.5 · y_sim · ‖F‖²); none without it
  int steps = 0;
  double nmiPrevious = kNone;      // NMI(pseudo-labels of epoch e, of epoch e − 1); none at epoch 1
  double sizeEntropy = 0;          // Shannon entropy (natural log) of the pseudo-label sizes
  double sizeEntropyRatio = 0;     // sizeEntropy / ln K (1 = equal sizes)
  int emptyClusters = 0;           // clusters no dl0 point was assigned to (weight 0)
  std::int64_t largestCluster = 0; // dl0 points of the largest pseudo-cluster
  std::int64_t featureRows = 0;    // clustered feature vectors (point occurrences in grid cylinders)
  std::int64_t kmeansInitRows = 0; // rows of the full k-means on the first chunk
  std::int64_t kmeansFitRows = 0;  // rows the k-means fitted (all, or the change-balanced share)
  std::int64_t unvotedPoints = 0;  // dl0 points no grid cylinder covered (nearest voted label)
  std::int64_t clusterCylinders = 0;  // grid cylinders of the clustering pass (training.clusterCylinders)
  std::int64_t unlabelledPoints = 0;  // dl0 points outside that sample: no pseudo-label this epoch
  bool secondPass = false;         // features recomputed for the assignment (cache over its cap)
  double featureSeconds = 0, kmeansSeconds = 0, assignSeconds = 0, trainSeconds = 0, totalSeconds = 0;
  // Monitoring against ground truth (raw epoch-2 points, majority mapping); NaN without truth.
  double miouChange = kNone, meanAccuracy = kNone, overallAccuracy = kNone, nmiTruth = kNone;
  // Supervised training: the share of the training batches' labelled points whose argmax is
  // their class (after dropout); NaN for DC3DCD.
  double trainAccuracy = kNone;

  nlohmann::json toJson() const;
  static EpochRecord fromJson(const nlohmann::json& j);
  static std::string csvHeader();
  std::string csvLine() const;
};

// The whole log as CSV (header + one line per epoch) and as JSON lines.
std::string epochLogCsv(const std::vector<EpochRecord>& records);
std::string epochLogJsonLines(const std::vector<EpochRecord>& records);

}  // namespace dc3dcd
