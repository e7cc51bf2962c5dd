// Block wiring (reference-method.md §2.5): ResnetB output = main + shortcut with NO activation
// after the sum (checked where the sum is negative, which a final LeakyReLU would scale by 0.1),
// identity vs Linear+BN shortcut, the strided shortcut's max-pool (padded slots count as a zero
// vector), BN momentum/eps, and which parameters carry the 1e-6·Σw² penalty.
#include <torch/torch.h>

#include <cmath>
#include <map>
#include <set>

#include "nn/kernel_points.h"
#include "nn/network.h"
#undef CHECK
#undef CHECK_EQ
#undef CHECK_NEAR
#include "testing.h"

using namespace dc3dcd;
using namespace dc3dcd::nn;

namespace {

// Points on a 6 × 6 × 2 grid (spacing 1), neighbours = all points within 2.5 (max 20), padded.
ConvSite gridSite(torch::Tensor& points) {
  std::vector<float> p;
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 6; ++y)
      for (int z = 0; z < 2; ++z) p.insert(p.end(), {float(x), float(y), float(z)});
  const std::int64_t n = std::int64_t(p.size() / 3);
  points = torch::from_blob(p.data(), {n, 3}, torch::kFloat).clone();
  const int h = 20;
  std::vector<std::int64_t> nb(std::size_t(n) * h, n);
  for (std::int64_t i = 0; i < n; ++i) {
    int c = 0;
    for (std::int64_t j = 0; j < n && c < h; ++j) {
      const double d2 = std::pow(p[3 * i] - p[3 * j], 2) + std::pow(p[3 * i + 1] - p[3 * j + 1], 2) +
                        std::pow(p[3 * i + 2] - p[3 * j + 2], 2);
      if (d2 <= 2.5 * 2.5) nb[std::size_t(i) * h + c++] = j;
    }
  }
  return {points, points, torch::from_blob(nb.data(), {n, h}, torch::kLong).clone()};
}

bool close(const torch::Tensor& a, const torch::Tensor& b) { return torch::allclose(a, b, 1e-5, 1e-6); }

}  // namespace

TEST_CASE("ResnetB: output = main + shortcut, no activation after the sum") {
  NetworkConfig c;
  const std::vector<double> unit = unitKernelDisposition(15);
  torch::Tensor points;
  const ConvSite site = gridSite(points);
  for (bool training : {true, false}) {
    Initialiser init(3);
    ResnetBBlock identity(16, 16, false, c, unit, 1.0, init);
    identity->train(training);
    const torch::Tensor x = torch::randn({points.size(0), 16});
    torch::NoGradGuard g;
    const torch::Tensor out = identity(site, x);
    const torch::Tensor sum = identity->mainBranch(site, x) + x;
    CHECK(close(out, sum));
    // Many outputs are negative; a final LeakyReLU(0.1) would have divided them by 10.
    const torch::Tensor negative = sum < -0.1;
    CHECK(negative.sum().item<std::int64_t>() > 50);
    CHECK(close(out.masked_select(negative), sum.masked_select(negative)));
    CHECK(!identity->shortcut);
    // Cin ≠ Cout: the shortcut is Linear + BN (no activation either).
    ResnetBBlock projected(16, 32, false, c, unit, 1.0, init);
    projected->train(training);
    CHECK(!projected->shortcut.is_empty());
    CHECK(!projected->shortcut->activation);
    const torch::Tensor out2 = projected(site, x);
    CHECK(close(out2, projected->mainBranch(site, x) + projected->shortcut(x)));
    CHECK(out2.sizes() == torch::IntArrayRef({points.size(0), 32}));
    CHECK((projected->shortcut(x) < -0.5).any().item<bool>());
  }
}

TEST_CASE("strided shortcut: max-pool over the strided neighbours, padded slot = zero vector") {
  // Support features (2 channels) all negative except one entry; query 0 sees support 0 and a
  // padded slot, query 1 sees supports 1 and 2.
  const torch::Tensor f = torch::tensor({-1.0f, -2.0f, -3.0f, 4.0f, -5.0f, -0.5f}).view({3, 2});
  const torch::Tensor nb = torch::tensor({0, 3, 1, 2}, torch::kLong).view({2, 2});
  const torch::Tensor pooled = maxPoolNeighbours(f, nb);
  CHECK(close(pooled, torch::tensor({0.0f, 0.0f, -3.0f, 4.0f}).view({2, 2})));
  // The strided block uses it on its input: with Cin = Cout the shortcut is exactly the pool.
  NetworkConfig c;
  Initialiser init(1);
  torch::Tensor points;
  const ConvSite fine = gridSite(points);
  const torch::Tensor coarsePoints = points.slice(0, 0, points.size(0), 4);  // every 4th point
  const torch::Tensor coarseNb = fine.neighbours.slice(0, 0, points.size(0), 4);
  const ConvSite strided{coarsePoints, points, coarseNb};
  ResnetBBlock block(8, 8, true, c, unitKernelDisposition(15), 1.0, init);
  const torch::Tensor x = torch::randn({points.size(0), 8});
  torch::NoGradGuard g;
  const torch::Tensor out = block(strided, x);
  CHECK(out.size(0) == coarsePoints.size(0));
  CHECK(close(out, block->mainBranch(strided, x) + maxPoolNeighbours(x, coarseNb)));
}

TEST_CASE("SimpleBlock: KPConv → BN → LeakyReLU(0.1); BN momentum 0.02, eps 1e-5") {
  NetworkConfig c;
  Initialiser init(2);
  torch::Tensor points;
  const ConvSite site = gridSite(points);
  SimpleBlock block(4, 8, c, unitKernelDisposition(15), 1.0, init);
  CHECK_NEAR(block->bn->options.momentum().value(), 0.02, 1e-12);
  CHECK_NEAR(block->bn->options.eps(), 1e-5, 1e-12);
  const torch::Tensor x = torch::randn({points.size(0), 4});
  torch::NoGradGuard g;
  const torch::Tensor conv = block->conv(site, x);
  CHECK(close(block(site, x), torch::leaky_relu(block->bn(conv), 0.1)));
  // One training-mode pass moved the running mean by 2 % of the batch mean.
  block->bn->running_mean.zero_();
  block->bn(conv);
  CHECK(close(block->bn->running_mean, 0.02 * conv.mean(0)));
}

TEST_CASE("KPConv weights: Xavier-normal with Torch's 3-D fan convention; rotated kernels") {
  NetworkConfig c;
  Initialiser init(4);
  const std::vector<double> unit = unitKernelDisposition(15);
  KPConvLayer layer(64, 32, unit, 2.0, 3.0, init);
  const double expected = std::sqrt(2.0 / (32.0 * (64 + 15)));
  CHECK_NEAR(layer->weight.std().item<double>(), expected, 0.03 * expected);
  CHECK_NEAR(layer->weight.mean().item<double>(), 0.0, 0.05 * expected);
  // Mean kernel radius 3 (the kernel radius), centre near the origin (1 % jitter).
  CHECK_NEAR(layer->kernelPoints.slice(0, 1).norm(2, 1).mean().item<double>(), 3.0, 0.05);
  CHECK(layer->kernelPoints[0].norm().item<double>() < 0.2);
  KPConvLayer other(64, 32, unit, 2.0, 3.0, init);
  CHECK(!torch::allclose(layer->kernelPoints, other->kernelPoints));  // a fresh rotation per layer
}

TEST_CASE("L2 penalty set: KPConv, Linear and unary-BN weights; not SimpleBlock BN, biases, prototypes") {
  ModelConfig c = ModelConfig::preset("cpu");
  c.network.blocks = EncoderBlocks::Bottleneck;  // the reference's blocks, whose unary BNs are penalised
  c.network.clusters = 4;
  auto net = makeBackbone(c, 1);
  std::set<std::string> inL2;
  std::vector<torch::Tensor> l2 = l2PenaltyParameters(*net);
  for (const auto& p : net->named_parameters(true))
    for (const torch::Tensor& t : l2)
      if (t.is_same(p.value())) inL2.insert(p.key());
  CHECK(inL2.count("encoderA.first.conv.weight") == 1);
  CHECK(inL2.count("encoderB.block1a.unary1.linear.weight") == 1);
  CHECK(inL2.count("encoderB.block1a.unary1.norm.weight") == 1);
  CHECK(inL2.count("decoder.up0.norm.weight") == 1);
  CHECK(inL2.count("head.fc.linear.weight") == 1);
  CHECK(inL2.count("encoderA.first.bn.weight") == 0);
  CHECK(inL2.count("encoderA.block0b.simple.bn.weight") == 0);
  CHECK(inL2.count("encoderA.block0b.unary1.norm.bias") == 0);
  // The prototypes are a buffer: not trainable, not penalised.
  for (const auto& p : net->named_parameters(true)) CHECK(p.key().find("prototypes") == std::string::npos);
}

TEST_CASE("plain blocks: two KPConvs per level at full width, the strided one widening; 1.16 M parameters at 32/64/128") {
  ModelConfig c = ModelConfig::preset("cpu");
  c.network.blocks = EncoderBlocks::Plain;
  c.network.encoderWidths = {32, 64, 128};
  c.network.simpleWidth = 32;
  c.network.decoderWidths = {64, 64};
  c.network.clusters = 4;
  auto net = makeBackbone(c, 1);
  std::map<std::string, std::vector<std::int64_t>> shapes;
  std::int64_t kpconv = 0, total = 0;
  for (const auto& p : net->named_parameters(true)) {
    shapes[p.key()] = p.value().sizes().vec();
    total += p.value().numel();
    if (p.key().find("conv.weight") != std::string::npos) kpconv += p.value().numel();
  }
  using V = std::vector<std::int64_t>;
  const std::int64_t in = c.network.inputChannels();  // 1 + f0..f9 + the change context: 16
  CHECK_EQ(in, 16);
  CHECK(shapes["encoderA.first.conv.weight"] == V({15, in, 32}));
  CHECK(shapes["encoderA.block0b.conv.weight"] == V({15, 32, 32}));
  CHECK(shapes["encoderA.block1a.conv.weight"] == V({15, 32, 64}));   // strided, widens at once
  CHECK(shapes["encoderA.block1b.conv.weight"] == V({15, 64, 64}));
  CHECK(shapes["encoderB.block1a.conv.weight"] == V({15, 64, 64}));   // takes S_0 = [B_0 ‖ B_0 − A_0]
  CHECK(shapes["encoderB.block2a.conv.weight"] == V({15, 128, 128}));
  CHECK(shapes["encoderB.block2b.conv.weight"] == V({15, 128, 128}));
  CHECK(shapes["decoder.up1.linear.weight"] == V({64, 256 + 128}));  // [up(S_2) ‖ S_1]
  CHECK(shapes["decoder.up0.linear.weight"] == V({64, 64 + 64}));
  CHECK(shapes.count("encoderA.block1a.unary1.linear.weight") == 0);  // no bottleneck inside
  // KPConv weights by hand: encoder A 15·(in·32 + 32·32 + 32·64 + 64·64 + 64·128 + 128·128),
  // encoder B the same with 2·W entering levels 1 and 2.
  const std::int64_t a = 15 * (in * 32 + 32 * 32 + 32 * 64 + 64 * 64 + 64 * 128 + 128 * 128);
  const std::int64_t b = 15 * (in * 32 + 32 * 32 + 64 * 64 + 64 * 64 + 128 * 128 + 128 * 128);
  CHECK_EQ(kpconv, a + b);
  CHECK(total > 1150000);
  CHECK(total < 1170000);
}
