// The seed paper's 2-D baselines (its "DSM-Siamese" and "DSM-FC-EF", after Zhang et al. 2019):
// the fully convolutional change-detection networks of Daudt, Le Saux & Boulch (ICIP 2018) on the
// DSMs of the two epochs (raster/dsm.h), one channel each, trained supervised per pixel.
// - FC-EF (early fusion): one U-Net on the two DSMs stacked as channels.
// - FC-Siam-conc (the paper's DSM-Siamese): the encoder applied to each DSM with shared weights,
//   the decoder fed the upsampled features and both epochs' skip features, concatenated.
// As Daudt et al.: 4 levels of 3×3 convolutions, 16/32/64/128 wide (2, 2, 3, 3 per level), batch
// norm, ReLU, dropout 0.2, max pooling, transposed-convolution upsampling, log-softmax over the
// classes. Inputs: heights minus a reference height of the pair (the median of epoch 1's DSM),
// divided by `heightScale` (so that a 10 m building is ~1). Heights and sizes whose rows and
// columns are not multiples of 16 are padded (edge values) and cropped back.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dc3dcd {

enum class DsmArchitecture { Siamese, EarlyFusion };
// "dsm-siamese" / "dsm-fc-ef" (the CLI's --method words); throws UsageError otherwise.
DsmArchitecture parseDsmArchitecture(const std::string& word);
std::string dsmArchitectureName(DsmArchitecture a);

// A batch of equally sized rasters: n × rows × cols heights per epoch (already normalised).
struct DsmBatch {
  int n = 0, rows = 0, cols = 0;
  std::vector<float> epoch1, epoch2;
  std::vector<std::int64_t> label;  // n × rows × cols class indices, -1 = no label (training only)
};

class DsmChangeNetwork {
 public:
  DsmChangeNetwork(DsmArchitecture architecture, int classes, std::uint64_t seed);
  ~DsmChangeNetwork();
  DsmChangeNetwork(DsmChangeNetwork&&) noexcept;
  DsmChangeNetwork& operator=(DsmChangeNetwork&&) noexcept;

  DsmArchitecture architecture() const;
  int classes() const;
  std::int64_t parameterCount() const;

  // One Adam step on the class-weighted NLL of the labelled pixels (`classWeights`: one per
  // class). Returns the loss; NaN when the batch has no labelled pixel (no step then).
  double trainStep(const DsmBatch& batch, const std::vector<float>& classWeights, double learningRate);

  // Eval mode: per pixel of each raster the most probable class and its probability.
  void predict(const DsmBatch& batch, std::vector<std::int32_t>& cls, std::vector<float>& probability);

  // Weights, BN statistics and `header` (what the caller needs to apply the network: schema,
  // resolution, normalisation) in one Torch archive, written atomically; load() throws Error
  // naming the file when it is not a DSM network.
  void save(const std::string& path, const nlohmann::json& header) const;
  static DsmChangeNetwork load(const std::string& path, nlohmann::json* header);
  // Whether `path` is a file save() wrote (reads its header only).
  static bool isDsmNetworkFile(const std::string& path);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dc3dcd
