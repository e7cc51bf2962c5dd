// The change segmentation network as the rest of the engine sees it (no Torch types): build it
// from a preset, run it on a NetworkBatch (64-d clustering features and K log-probabilities per
// epoch-2 dl0 point), set the frozen prototype layer from k-means centroids, take one weighted-NLL
// SGD step (reference-method.md §4.7, §4.9), save and load the whole model in one file.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/process_group.h"
#include "common/rng.h"
#include "data/network_batch.h"
#include "nn/model_config.h"

namespace dc3dcd {

enum class ComputeDevice { Cpu, Cuda };
// "cpu" / "cuda" (the CLI's --device); throws UsageError otherwise.
ComputeDevice parseComputeDevice(const std::string& word);
bool cudaAvailable();

struct ModelOutput {
  std::int64_t points = 0;      // n2 = epoch-2 dl0 points of the batch
  int featureDim = 0;           // headWidth (64)
  int clusters = 0;             // K
  std::vector<float> features;  // n2 × featureDim, row-major (post-dropout when training)
  std::vector<float> logProbs;  // n2 × K, row-major
};

struct SgdSettings {
  double learningRate = 1e-3, momentum = 0.98, weightDecay = 1e-3;
  double gradClipValue = 100;   // element-wise clip before the step
  double l2Penalty = 1e-6;      // λ of the extra λ·Σw² loss term (§2.8)
  // Data-parallel training (optional): every member takes its step on its own part of the
  // batch, the gradients are averaged over them (weighted by each part's Σ W_y, so that the NLL is
  // the whole batch's) and the batch-norm running statistics too, in one buffer per step, before
  // the clip and the step: all members keep the same weights. Null or alone: no exchange.
  Collectives* ranks = nullptr;
  static SgdSettings from(const TrainingConfig& t);
};

struct TrainStepResult {
  // With SgdSettings::ranks: loss, nll and contrastive are the whole batch's (the Σ W_y-weighted
  // mean of the members'), labelled and correct this member's.
  double loss = 0;  // nll + λ·Σw² (V2: 0.5·nll + 0.5·contrastive)
  double nll = 0;   // Σ W_y (−log p_y) / Σ W_y
  double contrastive = 0;  // V2 only: mean(0.5 · y_sim · ‖F‖²)
  // Classifier head: the labelled points of the batch and those whose argmax is their label
  // (training accuracy, after dropout). 0 for the prototype head.
  std::int64_t labelled = 0, correct = 0;
};

class ChangeSegmentationModel {
 public:
  // Weights, kernel rotations and dropout masks all derive from `seed`.
  explicit ChangeSegmentationModel(const ModelConfig& config, std::uint64_t seed = kDefaultSeed,
                                   ComputeDevice device = ComputeDevice::Cpu);
  ~ChangeSegmentationModel();
  ChangeSegmentationModel(ChangeSegmentationModel&&) noexcept;
  ChangeSegmentationModel& operator=(ChangeSegmentationModel&&) noexcept;

  const ModelConfig& config() const;
  std::uint64_t seed() const;
  ComputeDevice device() const;
  std::int64_t parameterCount() const;
  // A hash of every weight and buffer (BN statistics, prototypes): data-parallel ranks compare
  // theirs after each epoch.
  std::uint64_t stateChecksum() const;

  // training = true: batch-norm batch statistics (and running-stat updates) and dropout;
  // false: eval mode (the clustering features). No gradients are kept either way.
  // withLogProbs = false skips the prototype layer (the k-means pass wants only the features;
  // n2 × K floats per batch is the larger output at K = 1000): logProbs stays empty.
  ModelOutput forward(const NetworkBatch& batch, bool training = false, bool withLogProbs = true);

  // K × dim centroids (dim = headWidth); rows are L2-normalised into the frozen prototype layer.
  void setPrototypes(const float* centroids, int clusters, int dim);
  std::vector<float> prototypes() const;  // K × headWidth as stored (normalised); empty for a classifier

  // A classifier model that starts from this (DC3DCD) model: the same weights everywhere but in
  // the last layer, which becomes a trainable linear classifier over `classes` (the class schema
  // as JSON, ModelConfig::classes) with rows `initialWeights` (classes × headWidth) and bias 0.
  // The refine step's starting point.
  ChangeSegmentationModel withClassifier(int classes, const std::string& classesJson,
                                         const std::vector<float>& initialWeights) const;

  // Adds `delta` (one value per class) to the classifier's bias (refine's prior correction).
  void addToClassifierBias(const std::vector<float>& delta);

  // One SGD step on L = Σ W_y (−log p_y) / Σ W_y + λ Σ w² with y = pseudoLabels (one per epoch-2
  // dl0 point; empty → batch.labels2; −1 = no label, left out of the loss) and W = classWeights
  // (K entries). Momentum buffers persist across calls; the prototype layer never changes.
  //
  // DC3DCD-V2 (reference-method.md §4.7, EFS only): with `similarity` (one y_sim in [0, 1] per
  // epoch-2 dl0 point, 1 = unchanged) the loss is 0.5 · NLL_W + 0.5 · mean(0.5 · y_sim · ‖F‖²),
  // F the head features, and — as in the reference — without the L2 penalty.
  //
  // Classifier head (supervised training, refine): `pointWeights` (one w_i ≥ 0 per epoch-2 dl0 point, e.g. a cluster margin) multiplies its
  // class weight: L = Σ W_y w_i (−log p_y) / Σ W_y w_i + λ Σ w².
  TrainStepResult trainStep(const NetworkBatch& batch, const std::vector<std::int32_t>& pseudoLabels,
                            const std::vector<float>& classWeights, const SgdSettings& sgd,
                            const std::vector<float>* similarity = nullptr,
                            const std::vector<float>* pointWeights = nullptr);

  // One file (weights, BN statistics, kernel points, prototypes, the preset, the seed), written
  // atomically. load() throws Error naming the file when it is not a dc3dcd model, is truncated or
  // corrupt, or — with `expected` — was built from a different architecture.
  void save(const std::string& path) const;
  static ChangeSegmentationModel load(const std::string& path, ComputeDevice device = ComputeDevice::Cpu,
                                      const ModelConfig* expected = nullptr);

  struct Impl;
  Impl& impl() { return *impl_; }  // for core/nn/model_internal.h users (train, predict)
  static ChangeSegmentationModel fromImpl(std::unique_ptr<Impl> impl);

 private:
  explicit ChangeSegmentationModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dc3dcd
