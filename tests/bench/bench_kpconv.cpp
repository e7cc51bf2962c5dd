// KPConv benchmarks (JSON lines on stdout):
//  {"bench":"kpconv_layer",...}: one layer, 3,500 query points, 32 neighbours, 15 kernel points,
//    64 → 64, forward + backward, fused vs reference, median of repeated runs, 2 threads.
//  {"bench":"backbone",...}: whole backbone forward + backward on cylinder pairs of the cpu and
//    paper presets (see below).
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "common/rng.h"
#include "geometry/kd_tree.h"
#include "nn/kernel_points.h"
#include "nn/kpconv_op.h"

using namespace dc3dcd;
using Clock = std::chrono::steady_clock;

namespace {

double millisSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

template <class F>
double medianMillis(int repeats, F&& f) {
  f();  // warm-up
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    f();
    t.push_back(millisSince(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

void benchLayer(bool profileFused) {
  const int n = 3500, h = 32, k = 15, cin = 64, cout = 64;
  const double sigma = 1.0;
  Rng rng(1);
  // Uniform in a cube at a density giving ~32 neighbours within 2.5σ away from the borders.
  const double side = std::cbrt(n / 0.55);
  std::vector<float> xyz(3 * n);
  for (float& v : xyz) v = float(side * uniform01(rng));
  KdTree tree(xyz.data(), n);
  const NeighbourTable table = tree.radiusBatch(xyz.data(), n, float(2.5 * sigma), h);
  std::vector<std::int64_t> nb(table.index.size());
  double filled = 0;
  for (std::size_t i = 0; i < nb.size(); ++i) {
    nb[i] = table.index[i] == kNoNeighbour ? n : std::int64_t(table.index[i]);
    filled += nb[i] < n;
  }
  torch::Tensor points = torch::from_blob(xyz.data(), {n, 3}, torch::kFloat).clone();
  torch::Tensor neighbours = torch::from_blob(nb.data(), {n, h}, torch::kLong).clone();
  torch::Tensor features = torch::randn({n, cin});
  torch::Tensor weights = (torch::randn({k, cin, cout}) * 0.05).requires_grad_(true);
  const std::vector<float> kp = placeKernelPoints(unitKernelDisposition(k), 1.5 * sigma, rng);
  torch::Tensor kernel = torch::from_blob(const_cast<float*>(kp.data()), {k, 3}, torch::kFloat).clone();
  torch::Tensor gradOut = torch::randn({n, cout});
  auto run = [&](nn::KPConvImpl impl) {
    torch::Tensor f = features.detach().requires_grad_(true);
    weights.mutable_grad() = torch::Tensor();
    torch::Tensor out = nn::kpconv(points, points, neighbours, f, weights, kernel, sigma, impl);
    out.backward(gradOut);
  };
  if (profileFused) {  // `bench_kpconv profile`: only the fused op, for perf
    const double t = medianMillis(100, [&] { run(nn::KPConvImpl::Fused); });
    std::printf("{\"bench\":\"kpconv_layer_profile\",\"fused_ms\":%.2f}\n", t);
    return;
  }
  const double fused = medianMillis(15, [&] { run(nn::KPConvImpl::Fused); });
  // Breakdown: forward alone, and the three dense GEMMs alone (the floor of the fused op).
  const double fusedForward = medianMillis(15, [&] {
    torch::NoGradGuard g;
    nn::kpconv(points, points, neighbours, features, weights, kernel, sigma, nn::KPConvImpl::Fused);
  });
  torch::Tensor a = torch::randn({n, k * cin}), wf = weights.detach().reshape({k * cin, cout});
  const double gemms = medianMillis(15, [&] {
    torch::Tensor o = a.mm(wf);
    torch::Tensor dw = a.t().mm(gradOut);
    torch::Tensor da = gradOut.mm(wf.t());
  });
  const double reference = medianMillis(7, [&] { run(nn::KPConvImpl::Reference); });
  // Dense arithmetic of forward + backward: 3 GEMMs of 2·N·K·Cin·Cout and 3 passes of weighted
  // sums (forward, backward rebuild, scatter) of 2·N·H·K·Cin.
  const double flops = 3.0 * 2 * n * k * cin * cout + 3.0 * 2 * n * h * k * cin;
  std::printf("{\"bench\":\"kpconv_layer\",\"threads\":%d,\"points\":%d,\"neighbours\":%d,"
              "\"mean_filled_neighbours\":%.1f,\"kernel_points\":%d,\"cin\":%d,\"cout\":%d,"
              "\"fused_ms\":%.2f,\"fused_forward_ms\":%.2f,\"gemm_only_ms\":%.2f,\"reference_ms\":%.2f,\"speedup\":%.2f,\"gflops\":%.1f}\n",
              at::get_num_threads(), n, h, filled / n, k, cin, cout, fused, fusedForward, gemms, reference,
              reference / fused, flops / (fused * 1e6));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  // `bench_kpconv [profile] [--threads N]` (default 2 threads).
  bool profile = false;
  int threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "profile") profile = true;
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
  }
  at::set_num_threads(threads);
  benchLayer(profile);
  if (profile) return 0;
  return 0;
}
