// The seed paper's random-forest baseline (after Tran et al. 2018): a forest on the 10 hand-crafted
// features f0..f9 of epoch 2 (features/hand_crafted.h), trained on labelled epoch-2 points
// (labelled tiles, or the points of the analyst's named clusters), one class per point.
//
// The trees are grown by a packaged library, OpenCV's cv::ml::RTrees (Debian's libopencv-ml-dev;
// mlpack is not in Debian 12), in a module loaded on first use (lib/dc3dcd/dc3dcd-forest.so,
// beside the network module): OpenCV's core costs every command that links it tens of ms at
// start-up, which `dc3dcd info` should not pay. A build without libopencv-ml-dev has no module;
// every use of a forest then fails with one message saying so.
//
// Training rows: at most `maxSamples` labelled points, drawn per class (the same number from
// every class that has that many, all of the rarer ones) with the seed, so that the forest does
// not learn "unchanged" alone from a tile that is 90 % unchanged; the vote share of the winning
// class is the per-point confidence.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/progress.h"
#include "common/rng.h"

namespace dc3dcd {

namespace forest {
class Forest;
}

struct ForestOptions {
  int trees = 100;
  int maxDepth = 20;
  int minSamplesLeaf = 10;
  int featuresPerSplit = 0;          // 0: √(features), Breiman's default for classification
  std::int64_t maxSamples = 60000;   // training rows, drawn class-balanced (see above)
  std::uint64_t seed = kDefaultSeed;
  // At prediction (workflow/forest_job.h): each point's class is the trees' vote over the epoch-2
  // points within `voteRadius` m (0: its own vote alone), each class's votes weighed by its share
  // of the training labels to the power `priorWeight` (0: the balanced forest's vote; 1: Bayes'
  // rule under the training priors). Measured in docs/benchmarks.md (bench_supervised).
  float voteRadius = 1.0f;
  double priorWeight = 0.25;
  // The forest's inputs: the 10 hand-crafted features alone (the paper's RF, `hand-crafted`), or
  // with the cross-epoch context of features/change_context.h over `contextRadius` m, the own
  // epoch's top over `contextOwnTop` m in place of the stability (`hand-crafted+change`, the
  // default: measured in docs/benchmarks.md).
  bool changeContext = true;
  float contextRadius = 0.75f;  // = kContextRadius (features/change_context.h), the cpu preset's
  float contextOwnTop = 3.0f;   // = kContextOwnTop
  nlohmann::json toJson() const;
};

class RandomForest {
 public:
  RandomForest();
  ~RandomForest();
  RandomForest(RandomForest&&) noexcept;
  RandomForest& operator=(RandomForest&&) noexcept;

  // Whether forests can be grown here (the module loads); `why` receives the reason when not.
  static bool available(std::string* why = nullptr);
  // "OpenCV 4.6.0 cv::ml::RTrees" (throws Error when unavailable).
  static std::string library();

  // Grows the forest on the rows of `features` (n × dims, row-major) whose `label` (a class index
  // in [0, classes), −1 = none) is set. Throws Error when there is no labelled row or the library
  // fails, and when forests are unavailable.
  static RandomForest train(const std::vector<float>& features, int dims, const std::vector<std::int32_t>& label,
                            int classes, const ForestOptions& options, Progress& progress = noProgress());

  int classes() const;
  int dims() const;
  std::int64_t trainingRows() const { return trainingRows_; }

  // Per row: each class's share of the trees' votes, rows × classes() (class index order).
  std::vector<float> voteShares(const std::vector<float>& features, Progress& progress = noProgress()) const;

  // One file: "DC3DCDRF" + a JSON header (the caller's `header`, e.g. the schema and the feature
  // options, plus classes, dims and the library) + the forest; written atomically.
  void save(const std::string& path, const nlohmann::json& header) const;
  // Throws Error naming the file when it is not a forest file, is truncated or corrupt.
  static RandomForest load(const std::string& path, nlohmann::json* header = nullptr);
  // True when the file starts as a forest file does (what `predict MODEL` dispatches on).
  static bool isForestFile(const std::string& path);

 private:
  std::unique_ptr<forest::Forest> forest_;
  std::int64_t trainingRows_ = 0;
};

// Per row of `shares` (rows × classes): the class of the largest share (ties to the smallest
// index) and that share.
void winningClasses(const std::vector<float>& shares, int classes, std::vector<std::int32_t>& cls,
                    std::vector<float>& share);

// The class-balanced training rows (see above): indices of labelled rows, at most `maxSamples`,
// sorted. Deterministic in `seed`.
std::vector<std::size_t> balancedTrainingRows(const std::vector<std::int32_t>& label, int classes,
                                              std::int64_t maxSamples, std::uint64_t seed);

}  // namespace dc3dcd
