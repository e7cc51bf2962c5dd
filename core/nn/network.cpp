#include "nn/network.h"

#include <ATen/CPUGeneratorImpl.h>

#include <atomic>
#include <cmath>
#include <string>

#include "common/error.h"
#include "nn/kernel_points.h"

namespace dc3dcd::nn {
namespace {

std::atomic<KPConvImpl> gImpl{KPConvImpl::Auto};

torch::Tensor normalTensor(torch::IntArrayRef shape, double stddev, Rng& rng) {
  torch::Tensor t = torch::empty(shape, torch::kFloat);
  float* p = t.data_ptr<float>();
  for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = float(stddev * standardNormal(rng));
  return t;
}

torch::Tensor uniformTensor(torch::IntArrayRef shape, double bound, Rng& rng) {
  torch::Tensor t = torch::empty(shape, torch::kFloat);
  float* p = t.data_ptr<float>();
  for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = float(bound * (2 * uniform01(rng) - 1));
  return t;
}

torch::nn::BatchNorm1d batchNorm(int channels, const NetworkConfig& c) {
  return torch::nn::BatchNorm1d(torch::nn::BatchNorm1dOptions(channels).momentum(c.bnMomentum).eps(c.bnEps));
}

double sigmaOf(const NetworkConfig& c, float firstGridSize, int level) {
  return double(c.kpExtentFactor) * double(firstGridSize) * std::ldexp(1.0, level);
}

}  // namespace

void setKPConvImpl(KPConvImpl impl) { gImpl = impl; }
KPConvImpl kpconvImpl() { return gImpl; }

// ---------------------------------------------------------------------------------------------

KPConvLayerImpl::KPConvLayerImpl(int cin, int cout, const std::vector<double>& unitKernel,
                                 double sigmaIn, double kernelRadius, Initialiser& init)
    : sigma(sigmaIn) {
  Rng rng = init.next();
  const int k = int(unitKernel.size() / 3);
  const std::vector<float> kp = placeKernelPoints(unitKernel, kernelRadius, rng);
  kernelPoints = register_buffer("kernel_points", torch::from_blob(const_cast<float*>(kp.data()), {k, 3}, torch::kFloat).clone());
  // Xavier-normal with Torch's fan convention for a 3-D [K, Cin, Cout] tensor (§2.2):
  // fan_in = Cin·Cout, fan_out = K·Cout.
  const double stddev = std::sqrt(2.0 / (double(cin) * cout + double(k) * cout));
  weight = register_parameter("weight", normalTensor({k, cin, cout}, stddev, rng));
}

torch::Tensor KPConvLayerImpl::forward(const ConvSite& site, const torch::Tensor& x) {
  return kpconv(site.query, site.support, site.neighbours, x, weight, kernelPoints, sigma, kpconvImpl());
}

UnaryBlockImpl::UnaryBlockImpl(int cin, int cout, const NetworkConfig& c, float slopeIn, bool activationIn,
                               Initialiser& init)
    : slope(slopeIn), activation(activationIn) {
  Rng rng = init.next();
  linear = register_module("linear", torch::nn::Linear(torch::nn::LinearOptions(cin, cout).bias(false)));
  // PyTorch's default Linear init (Kaiming-uniform, a = √5): U(±1/√fan_in).
  torch::NoGradGuard noGrad;
  linear->weight.copy_(uniformTensor({cout, cin}, 1.0 / std::sqrt(double(cin)), rng));
  norm = register_module("norm", batchNorm(cout, c));
}

torch::Tensor UnaryBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = norm(linear(x));
  return activation ? torch::leaky_relu(y, slope) : y;
}

SimpleBlockImpl::SimpleBlockImpl(int cin, int cout, const NetworkConfig& c,
                                 const std::vector<double>& unitKernel, double sigma, Initialiser& init)
    : slope(c.encoderSlope) {
  conv = register_module("conv", KPConvLayer(cin, cout, unitKernel, sigma, c.kernelRadiusFactor * sigma, init));
  bn = register_module("bn", batchNorm(cout, c));
}

torch::Tensor SimpleBlockImpl::forward(const ConvSite& site, const torch::Tensor& x) {
  return torch::leaky_relu(bn(conv(site, x)), slope);
}

ResnetBBlockImpl::ResnetBBlockImpl(int cin, int cout, bool stridedIn, const NetworkConfig& c,
                                   const std::vector<double>& unitKernel, double sigma, Initialiser& init)
    : strided(stridedIn) {
  const int d2 = cout / 4;
  unary1 = register_module("unary1", UnaryBlock(cin, d2, c, c.encoderSlope, true, init));
  simple = register_module("simple", SimpleBlock(d2, d2, c, unitKernel, sigma, init));
  unary2 = register_module("unary2", UnaryBlock(d2, cout, c, c.encoderSlope, true, init));
  if (cin != cout) shortcut = register_module("shortcut", UnaryBlock(cin, cout, c, 0.f, false, init));
}

torch::Tensor ResnetBBlockImpl::mainBranch(const ConvSite& site, const torch::Tensor& x) {
  return unary2(simple(site, unary1(x)));
}

torch::Tensor ResnetBBlockImpl::shortcutBranch(const ConvSite& site, const torch::Tensor& x) {
  torch::Tensor s = strided ? maxPoolNeighbours(x, site.neighbours) : x;
  return shortcut ? shortcut(s) : s;
}

torch::Tensor ResnetBBlockImpl::forward(const ConvSite& site, const torch::Tensor& x) {
  return mainBranch(site, x) + shortcutBranch(site, x);  // no activation after the sum (§2.5)
}

// ---------------------------------------------------------------------------------------------

EncoderImpl::EncoderImpl(const NetworkConfig& c, float firstGridSize, const std::vector<int>& inputWidths,
                         const std::vector<double>& unitKernel, Initialiser& init) {
  const std::vector<int>& w = c.encoderWidths;
  const bool plain = c.blocks == EncoderBlocks::Plain;
  // One block of the configured kind; `strided` blocks work at the finer level's σ (table 2.6).
  auto block = [&](const std::string& name, int cin, int cout, bool strided, int sigmaLevel) -> EncoderBlock {
    const double sigma = sigmaOf(c, firstGridSize, sigmaLevel);
    if (plain) return register_module(name, std::make_shared<SimpleBlockImpl>(cin, cout, c, unitKernel, sigma, init));
    return register_module(name, std::make_shared<ResnetBBlockImpl>(cin, cout, strided, c, unitKernel, sigma, init));
  };
  first = register_module("first", SimpleBlock(inputWidths[0], c.simpleWidth, c, unitKernel,
                                               sigmaOf(c, firstGridSize, 0), init));
  blockA.push_back(nullptr);
  blockB.push_back(block("block0b", c.simpleWidth, w[0], false, 0));
  for (int l = 1; l < c.levels; ++l) {
    const std::string name = "block" + std::to_string(l);
    // A bottleneck strided block keeps the width (KPConv-FCNN's layout); a plain one widens at once.
    const int strideOut = plain ? w[l] : w[l - 1];
    blockA.push_back(block(name + "a", inputWidths[l], strideOut, true, l - 1));
    blockB.push_back(block(name + "b", strideOut, w[l], false, l));
  }
}

torch::Tensor EncoderImpl::level(int l, const EpochTensors& e, const torch::Tensor& x) {
  const LevelTensors& lv = e.levels[l];
  const ConvSite same{lv.points, lv.points, lv.neighbours};
  if (l == 0) return blockB[0]->forward(same, first(same, x));
  const ConvSite strided{lv.points, e.levels[l - 1].points, lv.pooling};
  return blockB[l]->forward(same, blockA[l]->forward(strided, x));
}

std::vector<torch::Tensor> EncoderImpl::forward(const EpochTensors& e) {
  std::vector<torch::Tensor> out;
  torch::Tensor x = e.features;
  for (std::size_t l = 0; l < blockB.size(); ++l) {
    x = level(int(l), e, x);
    out.push_back(x);
  }
  return out;
}

DecoderImpl::DecoderImpl(const NetworkConfig& c, const std::vector<int>& skipWidths, Initialiser& init) {
  const int levels = c.levels;
  unaries.resize(std::max(0, levels - 1), UnaryBlock(nullptr));
  // Deepest first, so initialisation draws follow the data flow.
  for (int l = levels - 2; l >= 0; --l) {
    const int up = l == levels - 2 ? skipWidths[levels - 1] : c.decoderWidths[l + 1];
    unaries[l] = register_module("up" + std::to_string(l),
                                 UnaryBlock(up + skipWidths[l], c.decoderWidths[l], c, c.decoderSlope, true, init));
  }
}

torch::Tensor DecoderImpl::forward(const std::vector<torch::Tensor>& skips, const EpochTensors& e2) {
  torch::Tensor x = skips.back();
  for (int l = int(skips.size()) - 2; l >= 0; --l) {
    const torch::Tensor up = gatherRows(x, e2.levels[l + 1].upsampling);
    x = unaries[l](torch::cat({up, skips[l]}, 1));  // [upsampled ‖ skip] (§2.7)
  }
  return x;
}

HeadImpl::HeadImpl(int cin, const NetworkConfig& c, Initialiser& init) : dropout(c.dropout) {
  fc = register_module("fc", UnaryBlock(cin, c.headWidth, c, c.decoderSlope, true, init));
  Rng rng = init.next();
  const double bound = 1.0 / std::sqrt(double(c.headWidth));  // PyTorch's Linear default
  if (c.head == HeadKind::Classifier) {
    classifier = register_module("classifier", torch::nn::Linear(torch::nn::LinearOptions(c.headWidth, c.clusters)));
    torch::NoGradGuard noGrad;
    classifier->weight.copy_(uniformTensor({c.clusters, c.headWidth}, bound, rng));
    classifier->bias.copy_(uniformTensor({c.clusters}, bound, rng));
    return;
  }
  // Overwritten by setPrototypes after each clustering.
  prototypes = register_buffer("prototypes", uniformTensor({c.clusters, c.headWidth}, bound, rng));
}

torch::Tensor HeadImpl::logits(const torch::Tensor& f) {
  // Prototype layer: logits = f · c_k/‖c_k‖, no bias, no temperature; frozen (a buffer).
  return classifier ? classifier(f) : f.mm(prototypes.t());
}

HeadOutput HeadImpl::forward(const torch::Tensor& x, Rng* dropoutRng, bool withLogProbs) {
  torch::Tensor f = fc(x);
  if (is_training() && dropout > 0 && dropoutRng) {
    // The mask comes from our Rng (through a seeded CPU generator), not Torch's global one.
    at::Generator gen = at::detail::createCPUGenerator((*dropoutRng)());
    torch::Tensor keep = torch::empty(f.sizes(), torch::kFloat).bernoulli_(1.0 - dropout, gen);
    f = f * keep.to(f.device()) / (1.0 - dropout);
  }
  if (!withLogProbs) return {f, torch::Tensor()};
  return {f, torch::log_softmax(logits(f), 1)};
}

void HeadImpl::setPrototypes(const torch::Tensor& centroids) {
  if (classifier) throw Error("setPrototypes: this model has a classifier head, not prototypes");
  if (centroids.sizes() != prototypes.sizes())
    throw Error("setPrototypes: expected " + std::to_string(prototypes.size(0)) + " × " +
                std::to_string(prototypes.size(1)) + " centroids, got " + std::to_string(centroids.size(0)) +
                " × " + std::to_string(centroids.size(1)));
  torch::NoGradGuard noGrad;
  const torch::Tensor c = centroids.to(prototypes.device(), torch::kFloat);
  const torch::Tensor norms = c.norm(2, 1, true);
  // An all-zero centroid stays zero (logit 0) instead of dividing by zero.
  prototypes.copy_(torch::where(norms > 0, c / norms.clamp_min(1e-30), torch::zeros_like(c)));
}

// ---------------------------------------------------------------------------------------------

namespace {

std::vector<int> encoderInputWidths(const NetworkConfig& c, int widthFactor) {
  std::vector<int> in{c.inputChannels()};
  for (int l = 1; l < c.levels; ++l) in.push_back(widthFactor * c.encoderWidths[l - 1]);
  return in;
}

std::vector<int> scaled(const std::vector<int>& v, int factor) {
  std::vector<int> out;
  for (int x : v) out.push_back(factor * x);
  return out;
}

int decoderOutputWidth(const NetworkConfig& c, const std::vector<int>& skipWidths) {
  return c.levels > 1 ? c.decoderWidths[0] : skipWidths[0];
}

}  // namespace

SiamKPConvImpl::SiamKPConvImpl(const ModelConfig& c, Initialiser& init) {
  const std::vector<double> unit = unitKernelDisposition(c.network.kernelPoints);
  encoder = register_module("encoder", Encoder(c.network, c.data.firstGridSize, encoderInputWidths(c.network, 1), unit, init));
  decoder = register_module("decoder", Decoder(c.network, c.network.encoderWidths, init));
  head = register_module("head", Head(decoderOutputWidth(c.network, c.network.encoderWidths), c.network, init));
}

torch::Tensor SiamKPConvImpl::trunk(const BatchTensors& b) {
  const std::vector<torch::Tensor> a = encoder(b.epoch1), e2 = encoder(b.epoch2);
  std::vector<torch::Tensor> diff;
  for (std::size_t l = 0; l < a.size(); ++l) diff.push_back(e2[l] - gatherRows(a[l], b.crossNearest[l]));  // t2 − t1
  return decoder(diff, b.epoch2);
}

EFSiamKPConvImpl::EFSiamKPConvImpl(const ModelConfig& c, Initialiser& init) {
  const std::vector<double> unit = unitKernelDisposition(c.network.kernelPoints);
  encoderA = register_module("encoderA", Encoder(c.network, c.data.firstGridSize, encoderInputWidths(c.network, 1), unit, init));
  encoderB = register_module("encoderB", Encoder(c.network, c.data.firstGridSize, encoderInputWidths(c.network, 2), unit, init));
  const std::vector<int> skips = scaled(c.network.encoderWidths, 2);
  decoder = register_module("decoder", Decoder(c.network, skips, init));
  head = register_module("head", Head(decoderOutputWidth(c.network, skips), c.network, init));
}

torch::Tensor EFSiamKPConvImpl::trunk(const BatchTensors& b) {
  std::vector<torch::Tensor> fused;
  torch::Tensor a = b.epoch1.features, s = b.epoch2.features;
  for (std::size_t l = 0; l < b.crossNearest.size(); ++l) {
    a = encoderA->level(int(l), b.epoch1, a);               // encoder A never sees epoch 2
    const torch::Tensor bl = encoderB->level(int(l), b.epoch2, s);  // takes S_{l−1}
    s = torch::cat({bl, bl - gatherRows(a, b.crossNearest[l])}, 1);  // S_l = [B_l ‖ B_l − A_l[NN_l]]
    fused.push_back(s);
  }
  return decoder(fused, b.epoch2);
}

std::shared_ptr<BackboneImpl> makeBackbone(const ModelConfig& c, std::uint64_t seed) {
  Initialiser init(seed);
  if (c.network.backbone == Backbone::Siamese) return std::make_shared<SiamKPConvImpl>(c, init);
  return std::make_shared<EFSiamKPConvImpl>(c, init);
}

std::vector<torch::Tensor> l2PenaltyParameters(torch::nn::Module& m) {
  std::vector<torch::Tensor> out;
  for (const auto& p : m.named_parameters(true)) {
    const std::string& name = p.key();
    const bool endsInWeight = name.size() >= 6 && name.compare(name.size() - 6, 6, "weight") == 0;
    if (endsInWeight && name.find("bn") == std::string::npos) out.push_back(p.value());
  }
  return out;
}

}  // namespace dc3dcd::nn
