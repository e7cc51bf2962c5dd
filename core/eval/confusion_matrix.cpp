#include "eval/confusion_matrix.h"

#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"

namespace dc3dcd {

ConfusionMatrix::ConfusionMatrix(int classes) : classes_(classes) {
  if (classes < 0) throw Error("confusion matrix: negative number of classes");
  counts_.assign(std::size_t(classes) * classes, 0);
}

void ConfusionMatrix::add(int truth, int predicted, std::int64_t count) {
  if (truth < 0 || truth >= classes_ || predicted < 0 || predicted >= classes_)
    throw Error("confusion matrix: pair (truth " + std::to_string(truth) + ", prediction " +
                std::to_string(predicted) + ") outside the " + std::to_string(classes_) + " classes");
  counts_[std::size_t(truth) * classes_ + predicted] += count;
}

void ConfusionMatrix::addLabels(const std::int32_t* truth, const std::int32_t* predicted, std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int32_t t = truth[i], p = predicted[i];
    if (t < 0 || t >= classes_)
      throw Error("confusion matrix: truth class index " + std::to_string(t) + " at point " +
                  std::to_string(i) + " outside 0.." + std::to_string(classes_ - 1));
    if (p < 0 || p >= classes_)
      throw Error("confusion matrix: predicted class index " + std::to_string(p) + " at point " +
                  std::to_string(i) + " outside 0.." + std::to_string(classes_ - 1));
    ++counts_[std::size_t(t) * classes_ + p];
  }
}

void ConfusionMatrix::merge(const ConfusionMatrix& other) {
  if (other.classes_ != classes_)
    throw Error("confusion matrix: cannot merge " + std::to_string(other.classes_) + " classes into " +
                std::to_string(classes_));
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
}

std::int64_t ConfusionMatrix::truthCount(int c) const {
  std::int64_t s = 0;
  for (int p = 0; p < classes_; ++p) s += at(c, p);
  return s;
}

std::int64_t ConfusionMatrix::predictedCount(int c) const {
  std::int64_t s = 0;
  for (int t = 0; t < classes_; ++t) s += at(t, c);
  return s;
}

std::int64_t ConfusionMatrix::total() const {
  std::int64_t s = 0;
  for (std::int64_t v : counts_) s += v;
  return s;
}

ClassMetrics computeMetrics(const ConfusionMatrix& m) {
  const int C = m.classes();
  const std::int64_t total = m.total();
  if (total == 0) throw Error("metrics: the confusion matrix holds no point");
  ClassMetrics r;
  r.iou.resize(C);
  r.recall.resize(C);
  r.support.resize(C);
  r.predicted.resize(C);
  double iouPresent = 0, recallSum = 0, changeSum = 0;
  int unionCount = 0, truthClasses = 0;
  std::int64_t trace = 0;
  for (int c = 0; c < C; ++c) {
    const std::int64_t tp = m.at(c, c), support = m.truthCount(c), predicted = m.predictedCount(c);
    const std::int64_t uni = support + predicted - tp;
    trace += tp;
    r.support[c] = support;
    r.predicted[c] = predicted;
    r.iou[c] = uni > 0 ? double(tp) / double(uni) : 0.0;
    r.recall[c] = support > 0 ? double(tp) / double(support) : std::numeric_limits<double>::quiet_NaN();
    if (uni > 0) {
      iouPresent += r.iou[c];
      ++unionCount;
    }
    if (support > 0) {
      recallSum += r.recall[c];
      ++truthClasses;
    }
    if (c >= 1) changeSum += r.iou[c];
  }
  r.mIoUChange = C > 1 ? changeSum / (C - 1) : std::numeric_limits<double>::quiet_NaN();
  r.mIoU = iouPresent / unionCount;
  r.mAcc = recallSum / truthClasses;
  r.overallAccuracy = double(trace) / double(total);
  return r;
}

}  // namespace dc3dcd
