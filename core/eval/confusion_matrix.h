// The C × C confusion matrix and the scores the paper reports from it (reference-method.md §6.2):
// rows = ground truth, columns = prediction, over class indices 0..C−1 (ClassSchema order; index
// 0 is "no change"). Cumulative over everything added (the reference's "cumulative" metrics,
// not a per-tile average).
#pragma once

#include <cstdint>
#include <vector>

namespace dc3dcd {

class ConfusionMatrix {
 public:
  explicit ConfusionMatrix(int classes = 0);

  int classes() const { return classes_; }
  void add(int truth, int predicted, std::int64_t count = 1);
  // Adds n (truth, prediction) pairs of class indices; throws Error naming the first position
  // whose value is outside [0, C).
  void addLabels(const std::int32_t* truth, const std::int32_t* predicted, std::int64_t n);
  void merge(const ConfusionMatrix& other);

  std::int64_t at(int truth, int predicted) const { return counts_[std::size_t(truth) * classes_ + predicted]; }
  std::int64_t truthCount(int c) const;      // row sum: support
  std::int64_t predictedCount(int c) const;  // column sum
  std::int64_t total() const;
  const std::vector<std::int64_t>& counts() const { return counts_; }  // row-major C × C

 private:
  int classes_;
  std::vector<std::int64_t> counts_;
};

struct ClassMetrics {
  // Per class: IoU = TP / (TP + FP + FN), 0 when the union is empty. (The reference computes
  // 1e-8 + TP / (union + 1e-8): the same to within 1e-8, and ≈ 0 for a class absent from both
  // truth and prediction — the convention kept here, exactly 0.)
  std::vector<double> iou;
  // Per class: recall = TP / (TP + FN); NaN for a class absent from the truth (no support).
  std::vector<double> recall;
  std::vector<std::int64_t> support;    // truth points per class
  std::vector<std::int64_t> predicted;  // predicted points per class
  double mIoUChange = 0;  // mIoU_ch: mean IoU over classes 1..C−1, absent ones count 0 (NaN if C = 1)
  double mIoU = 0;        // mean IoU over classes with a non-empty union
  double mAcc = 0;        // mean recall over classes present in the truth, class 0 included
  double overallAccuracy = 0;  // trace / total
};

// Throws Error when the matrix holds no point.
ClassMetrics computeMetrics(const ConfusionMatrix& confusion);

}  // namespace dc3dcd
