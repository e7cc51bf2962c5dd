// KPConv benchmarks (JSON lines on stdout):
//  {"bench":"kpconv_layer",...}: one layer, 3,500 query points, 32 neighbours, 15 kernel points,
//    64 → 64, forward + backward, fused vs reference, median of repeated runs, 2 threads.
//  {"bench":"backbone",...}: whole backbone forward + backward on cylinder pairs of the cpu and
//    paper presets (see below).
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "cloud/epoch_pair.h"
#include "common/rng.h"
#include "data/cylinder_dataset.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"
#include "nn/change_segmentation_model.h"
#include "compute/compute_threads.h"
#include "nn/kernel_points.h"
#include "nn/kpconv_op.h"
#include "nn/network.h"
#include "sim/city_simulator.h"

using namespace dc3dcd;
using Clock = std::chrono::steady_clock;

namespace {

// Process CPU time (all threads), ms: on a shared machine the step's cost apart from waiting.
double cpuMillis() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

double millisSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

template <class F>
double medianMillis(int repeats, F&& f) {
  for (int i = 0; i < 3; ++i) f();  // warm-up (first calls fault in scratch and BLAS buffers)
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
    useSingleThreadedBlas();
    const double t = medianMillis(100, [&] { run(nn::KPConvImpl::Fused); });
    std::printf("{\"bench\":\"kpconv_layer_profile\",\"fused_ms\":%.2f}\n", t);
    return;
  }
  // Each side in its best configuration: the fused op runs its GEMMs on LibTorch's threads with a
  // single-threaded BLAS; the reference is plain LibTorch, whose big GEMMs want the BLAS threads.
  useSingleThreadedBlas();
  const double fused = medianMillis(15, [&] { run(nn::KPConvImpl::Fused); });
  // Breakdown: forward alone, and the three dense GEMMs alone (the floor of the fused op).
  const double fusedForward = medianMillis(15, [&] {
    torch::NoGradGuard g;
    nn::kpconv(points, points, neighbours, features, weights, kernel, sigma, nn::KPConvImpl::Fused);
  });
  const bool openBlas = setBlasThreads(at::get_num_threads());
  torch::Tensor a = torch::randn({n, k * cin}), wf = weights.detach().reshape({k * cin, cout});
  const double gemms = medianMillis(15, [&] {
    torch::Tensor o = a.mm(wf);
    torch::Tensor dw = a.t().mm(gradOut);
    torch::Tensor da = gradOut.mm(wf.t());
  });
  const double reference = medianMillis(7, [&] { run(nn::KPConvImpl::Reference); });
  useSingleThreadedBlas();
  const double referenceSingleBlas = medianMillis(7, [&] { run(nn::KPConvImpl::Reference); });
  // Dense arithmetic of forward + backward: 3 GEMMs of 2·N·K·Cin·Cout and 3 passes of weighted
  // sums (forward, backward rebuild, scatter) of 2·N·H·K·Cin.
  const double flops = 3.0 * 2 * n * k * cin * cout + 3.0 * 2 * n * h * k * cin;
  std::printf("{\"bench\":\"kpconv_layer\",\"threads\":%d,\"points\":%d,\"neighbours\":%d,"
              "\"mean_filled_neighbours\":%.1f,\"kernel_points\":%d,\"cin\":%d,\"cout\":%d,"
              "\"fused_ms\":%.2f,\"fused_forward_ms\":%.2f,\"gemm_only_ms\":%.2f,\"reference_ms\":%.2f,\"reference_single_thread_blas_ms\":%.2f,\"openblas\":%s,\"speedup\":%.2f,\"gflops\":%.1f}\n",
              at::get_num_threads(), n, h, filled / n, k, cin, cout, fused, fusedForward, gemms, reference, referenceSingleBlas, openBlas ? "true" : "false",
              reference / fused, flops / (fused * 1e6));
  std::fflush(stdout);
}

double peakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

// The simulated city (the embedded default data) with the 10 hand-crafted features on both epochs.
EpochPair simulatedTile(double size) {
  CitySimOptions o;
  o.size = size;
  SimulatedPair sim = simulateCityPair(o);
  EpochPair pair(std::move(sim.epoch1), std::move(sim.epoch2));
  const FeatureSet f1 = computeHandCraftedFeatures(pair, WhichEpoch::Epoch1);
  const FeatureSet f2 = computeHandCraftedFeatures(pair, WhichEpoch::Epoch2);
  addFeatureChannels(pair.epoch1(), f1);
  addFeatureChannels(pair.epoch2(), f2);
  return pair;
}

// Whole backbone: data preparation (cut, augmentation, pyramid, tables) and one training step
// (forward + weighted NLL + backward + SGD) per batch of `cylinders` pairs, medians over `repeats`.
void benchBackbone(const EpochPair& tile, const std::string& presetName, int cylinders, int repeats) {
  const ModelConfig config = ModelConfig::preset(presetName);
  DatasetOptions options;
  options.firstGridSize = config.data.firstGridSize;
  options.cylinderRadius = config.data.cylinderRadius;
  options.handCraftedFeatures = config.network.inputFeatures;
  CylinderDataset data(options, config.pyramidSpec());
  data.addTile(tile, "sim");
  ChangeSegmentationModel model(config, 1);
  const int k = config.network.clusters;
  std::vector<float> centroids(std::size_t(k) * config.network.headWidth);
  Rng rng(3);
  for (float& v : centroids) v = float(standardNormal(rng));
  model.setPrototypes(centroids.data(), k, config.network.headWidth);
  const std::vector<float> weights(std::size_t(k), 1.0f / float(k));
  const SgdSettings sgd = SgdSettings::from(config.training);
  std::vector<double> dataMs, netMs, evalMs, netCpuMs;
  double points1 = 0, points2 = 0;
  for (int r = 0; r < repeats + 1; ++r) {  // the first round warms up
    auto t0 = Clock::now();
    const NetworkBatch batch = data.trainingBatch(7, std::uint64_t(r), cylinders);
    const double d = millisSince(t0);
    std::vector<std::int32_t> labels(batch.labels2.size());
    for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = std::int32_t((i * 7919) % std::size_t(k));
    t0 = Clock::now();
    const double c0 = cpuMillis();
    if (const char* trace = std::getenv("DC3DCD_BENCH_TRACE"); trace && r == repeats) {
      // The last step as a Chrome trace of Torch's operators (where the step's time goes).
      torch::autograd::profiler::RecordProfile profile(std::string(trace));
      model.trainStep(batch, labels, weights, sgd);
    } else {
      model.trainStep(batch, labels, weights, sgd);
    }
    const double n = millisSince(t0), nc = cpuMillis() - c0;
    t0 = Clock::now();
    model.forward(batch, false);
    const double e = millisSince(t0);
    if (r == 0) continue;
    dataMs.push_back(d);
    netMs.push_back(n);
    netCpuMs.push_back(nc);
    evalMs.push_back(e);
    points1 += double(batch.epoch1.levels[0].size());
    points2 += double(batch.epoch2.levels[0].size());
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double dm = median(dataMs), nm = median(netMs);
  std::printf("{\"bench\":\"backbone\",\"preset\":\"%s\",\"backbone\":\"%s\",\"threads\":%d,"
              "\"cylinders_per_batch\":%d,\"parameters\":%lld,\"points_epoch1\":%.0f,\"points_epoch2\":%.0f,"
              "\"data_ms\":%.1f,\"train_step_ms\":%.1f,\"train_step_cpu_ms\":%.1f,\"eval_forward_ms\":%.1f,\"data_share\":%.3f,"
              "\"peak_rss_mb\":%.0f}\n",
              presetName.c_str(), backboneName(config.network.backbone).c_str(), at::get_num_threads(), cylinders,
              static_cast<long long>(model.parameterCount()), points1 / repeats, points2 / repeats, dm, nm, median(netCpuMs),
              median(evalMs), dm / (dm + nm), peakRssMb());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  // `bench_kpconv [profile] [--threads N] [--layer-only | --backbone-only]` (default 2 threads).
  bool profile = false, layerOnly = false, backboneOnly = false, quick = false;
  int threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "profile") profile = true;
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--layer-only") layerOnly = true;
    else if (a == "--backbone-only") backboneOnly = true;
    else if (a == "--quick") quick = true;
  }
  at::set_num_threads(threads);
  // As the CLI and the studio run (compute/compute_threads.h); DC3DCD_BENCH_DEFAULT_MALLOC=1 keeps
  // glibc's default mmap policy, for the comparison.
  if (!std::getenv("DC3DCD_BENCH_DEFAULT_MALLOC")) keepFreedMemory();
  if (!backboneOnly) benchLayer(profile);
  if (profile || layerOnly) return 0;
  // Backbones on the simulated city (200 m tile): one pair, then the preset's batch.
  const EpochPair tile = simulatedTile(200);
  if (std::getenv("DC3DCD_BENCH_ONLY_CPU4")) {  // profiling aid
    benchBackbone(tile, "cpu", 4, 10);
    return 0;
  }
  if (const char* presets = std::getenv("DC3DCD_BENCH_PRESETS")) {  // e.g. "cpu,/tmp/wide.json": 4 pairs each
    std::string list = presets;
    for (std::size_t at = 0; at <= list.size();) {
      const std::size_t comma = std::min(list.find(',', at), list.size());
      benchBackbone(tile, list.substr(at, comma - at), 4, 10);
      at = comma + 1;
    }
    return 0;
  }
  benchBackbone(tile, "cpu", 1, 5);
  if (quick) return 0;  // --quick: the cpu preset's single pair only
  benchBackbone(tile, "cpu", 4, 5);
  benchBackbone(tile, "paper", 1, 3);
  return 0;
}
