// INTERNAL (Torch-typed; core/nn, core/train, core/predict only). The modules of the change
// segmentation network (reference-method.md §2.5–§3.3): KPConv layer, SimpleBlock, ResnetBBlock,
// unary blocks, the encoder levels, the 1-NN decoder, the head with its frozen prototype layer,
// and the two backbones (Siamese KPConv: one shared encoder, decoder on signed differences;
// Encoder-Fusion SiamKPConv: two encoders, S_l = [B_l ‖ B_l − A_l[NN_l]]).
// Weights are initialised from dc3dcd::Rng (not Torch's generator): the same seed gives the same
// network on every platform. Naming mirrors the reference's L2 rule (§2.8): a parameter gets the
// 1e-6·Σw² penalty when its name ends in "weight" and does not contain "bn" — SimpleBlock's batch
// norm is called "bn", every other batch norm "norm".
#pragma once

#include <torch/torch.h>

#include <vector>

#include "common/rng.h"
#include "nn/batch_tensors.h"
#include "nn/kpconv_op.h"
#include "nn/model_config.h"

namespace dc3dcd::nn {

// Process-wide choice of the KPConv implementation for CPU tensors (tests and benchmarks switch
// to the reference; CUDA tensors always use the reference).
void setKPConvImpl(KPConvImpl impl);
KPConvImpl kpconvImpl();

// Where a KPConv runs: query points, support points, neighbour table (into support), σ.
struct ConvSite {
  torch::Tensor query, support, neighbours;
};

// Draws the initial values of every layer and the per-layer kernel rotations.
struct Initialiser {
  explicit Initialiser(std::uint64_t seed) : seed(seed) {}
  Rng next() { return Rng(deriveSeed(seed, counter++)); }
  std::uint64_t seed;
  std::uint64_t counter = 0;
};

class KPConvLayerImpl : public torch::nn::Module {
 public:
  KPConvLayerImpl(int cin, int cout, const std::vector<double>& unitKernel, double sigma,
                  double kernelRadius, Initialiser& init);
  torch::Tensor forward(const ConvSite& site, const torch::Tensor& x);
  double sigma;
  torch::Tensor weight, kernelPoints;
};
TORCH_MODULE(KPConvLayer);

// Linear (no bias) → BatchNorm → LeakyReLU (optional).
class UnaryBlockImpl : public torch::nn::Module {
 public:
  UnaryBlockImpl(int cin, int cout, const NetworkConfig& c, float slope, bool activation, Initialiser& init);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Linear linear{nullptr};
  torch::nn::BatchNorm1d norm{nullptr};
  float slope;
  bool activation;
};
TORCH_MODULE(UnaryBlock);

// An encoder block: a KPConv site (same-level or strided) and the features of its support points
// in, the features of its query points out. SimpleBlock and ResnetBBlock are the two kinds.
class EncoderBlockImpl : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const ConvSite& site, const torch::Tensor& x) = 0;
};
using EncoderBlock = std::shared_ptr<EncoderBlockImpl>;

// KPConv → BatchNorm → LeakyReLU(encoder slope).
class SimpleBlockImpl : public EncoderBlockImpl {
 public:
  SimpleBlockImpl(int cin, int cout, const NetworkConfig& c, const std::vector<double>& unitKernel,
                  double sigma, Initialiser& init);
  torch::Tensor forward(const ConvSite& site, const torch::Tensor& x) override;
  KPConvLayer conv{nullptr};
  torch::nn::BatchNorm1d bn{nullptr};
  float slope;
};
TORCH_MODULE(SimpleBlock);

// Bottleneck ResNet block: unary(Cin→Cout/4) → SimpleBlock → unary(→Cout), plus the shortcut
// (max-pool over the strided conv's neighbours when strided, Linear+BN when Cin ≠ Cout); no
// activation after the sum.
class ResnetBBlockImpl : public EncoderBlockImpl {
 public:
  ResnetBBlockImpl(int cin, int cout, bool strided, const NetworkConfig& c,
                   const std::vector<double>& unitKernel, double sigma, Initialiser& init);
  torch::Tensor forward(const ConvSite& site, const torch::Tensor& x) override;
  torch::Tensor mainBranch(const ConvSite& site, const torch::Tensor& x);
  torch::Tensor shortcutBranch(const ConvSite& site, const torch::Tensor& x);
  UnaryBlock unary1{nullptr}, unary2{nullptr}, shortcut{nullptr};
  SimpleBlock simple{nullptr};
  bool strided;
};
TORCH_MODULE(ResnetBBlock);

// One encoder. Bottleneck blocks: level 0 = [Simple, ResnetB], level l ≥ 1 = [ResnetB strided
// (keeps the width W_{l−1}), ResnetB (→ W_l)]. Plain blocks: level 0 = [Simple → simpleWidth,
// Simple → W_0], level l ≥ 1 = [Simple strided → W_l, Simple W_l → W_l].
// `inputWidths[l]` is the width entering level l (EFS's fusion encoder takes 2·W at l ≥ 1).
class EncoderImpl : public torch::nn::Module {
 public:
  EncoderImpl(const NetworkConfig& c, float firstGridSize, const std::vector<int>& inputWidths,
              const std::vector<double>& unitKernel, Initialiser& init);
  torch::Tensor level(int l, const EpochTensors& e, const torch::Tensor& x);
  std::vector<torch::Tensor> forward(const EpochTensors& e);
  SimpleBlock first{nullptr};
  std::vector<EncoderBlock> blockA, blockB;  // blockA[0] unused (level 0 starts with `first`)
};
TORCH_MODULE(Encoder);

// 1-NN upsampling and [up ‖ skip] → unary(decoder slope), deepest level first.
class DecoderImpl : public torch::nn::Module {
 public:
  DecoderImpl(const NetworkConfig& c, const std::vector<int>& skipWidths, Initialiser& init);
  torch::Tensor forward(const std::vector<torch::Tensor>& skips, const EpochTensors& e2);
  std::vector<UnaryBlock> unaries;  // index l = output at level l
};
TORCH_MODULE(Decoder);

struct HeadOutput {
  torch::Tensor features;  // [n2, headWidth], after dropout in training
  torch::Tensor logProbs;  // [n2, K]
};

// FC(no bias) → BN → LeakyReLU(decoder slope) → Dropout → features; then either the prototype
// layer (frozen buffer, rows L2-normalised; DC3DCD) or a trainable linear classifier with bias
// (supervised, refine) → log-softmax.
class HeadImpl : public torch::nn::Module {
 public:
  HeadImpl(int cin, const NetworkConfig& c, Initialiser& init);
  // `withLogProbs` false: features only (the training loss computes its own, tile by tile).
  HeadOutput forward(const torch::Tensor& x, Rng* dropoutRng, bool withLogProbs = true);
  // The logits of head features (prototype or classifier layer).
  torch::Tensor logits(const torch::Tensor& features);
  void setPrototypes(const torch::Tensor& centroids);
  UnaryBlock fc{nullptr};
  torch::Tensor prototypes;                // prototype head only
  torch::nn::Linear classifier{nullptr};   // classifier head only
  float dropout;
};
TORCH_MODULE(Head);

class BackboneImpl : public torch::nn::Module {
 public:
  // The decoder's output at the epoch-2 dl0 points (the head's input).
  virtual torch::Tensor trunk(const BatchTensors& b) = 0;
  HeadOutput forward(const BatchTensors& b, Rng* dropoutRng, bool withLogProbs = true) {
    return head->forward(trunk(b), dropoutRng, withLogProbs);
  }
  Head head{nullptr};
};

class SiamKPConvImpl : public BackboneImpl {
 public:
  SiamKPConvImpl(const ModelConfig& c, Initialiser& init);
  torch::Tensor trunk(const BatchTensors& b) override;
  Encoder encoder{nullptr};
  Decoder decoder{nullptr};
};

class EFSiamKPConvImpl : public BackboneImpl {
 public:
  EFSiamKPConvImpl(const ModelConfig& c, Initialiser& init);
  torch::Tensor trunk(const BatchTensors& b) override;
  Encoder encoderA{nullptr}, encoderB{nullptr};
  Decoder decoder{nullptr};
};

// The backbone the config names, initialised from `seed`.
std::shared_ptr<BackboneImpl> makeBackbone(const ModelConfig& c, std::uint64_t seed);

// Parameters under the 1e-6·Σw² penalty (§2.8; see the header comment).
std::vector<torch::Tensor> l2PenaltyParameters(torch::nn::Module& m);

}  // namespace dc3dcd::nn
