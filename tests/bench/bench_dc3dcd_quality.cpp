// Benchmark (label bench): DC3DCD against our k-means baseline at the same K on simulated pairs
// (issue 7's acceptance). Per pair and variant, one JSON line:
//   {"bench":"dc3dcd_quality","pair_seed":..,"variant":"efs+features","train_seed":..,"k":1000,
//    "miou_ch":..,"macc":..,"kmeans_miou_ch":..,"delta_miou_ch":..,
//    "ward50_miou_ch":.. (the K prototypes merged into 50 groups),"kmeans50_miou_ch":..,
//    "train_s":..,"predict_s":..,"feature_pass_s":..,"kmeans_s":..,"labels_s":..,"steps_s":..}
// then one summary line per variant (mean / min delta over the pairs, spread over train seeds).
// Chosen by environment variables (the harness reads argv as a case filter): DC3DCD_BENCH_PAIRS
// (1,2,3), DC3DCD_BENCH_SIZE (150 m: ~140 k epoch-2 points), DC3DCD_BENCH_K (1000),
// DC3DCD_BENCH_VARIANTS (efs+features; also siam+features, efs, siam), DC3DCD_BENCH_TRAIN_SEEDS
// (1; e.g. 1,2,3 for repeatability), DC3DCD_BENCH_EPOCHS (the preset's). About 5 minutes per
// training on 2 cores.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cluster/ward_merge.h"
#include "eval/eval_report.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "dl_workflow/dc3dcd_job.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

namespace {

struct Args {
  std::vector<std::uint64_t> pairs{1, 2, 3}, trainSeeds{1};
  std::vector<std::string> variants{"efs+features"};
  double size = 150;
  int k = 1000, epochs = 0;
  std::string preset = "cpu";
  CitySimOptions sim;  // densities and noise of every pair (DC3DCD_BENCH_DENSITY1, ...)
};

Args& args() {
  static Args a;
  return a;
}

template <class T>
std::vector<T> list(const std::string& s) {
  std::vector<T> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) {
    std::stringstream v(item);
    T x;
    v >> x;
    out.push_back(x);
  }
  return out;
}

double miouOf(const std::vector<std::int32_t>& clusters, const std::vector<std::int32_t>& truth, int k,
              double* macc = nullptr) {
  const EvalReport r = evaluateClustering(clusters, truth, ClassSchema::urb3dcd(), {k, true, 1, {}});
  if (macc) *macc = 100 * r.metrics.mAcc;
  return 100 * r.metrics.mIoUChange;
}

double kmeansMiou(const EpochPair& pair, const std::vector<std::int32_t>& truth, int k, std::uint64_t seed) {
  BaselineOptions o;
  o.k = k;
  o.seed = seed;
  EpochPair copy = pair;
  return miouOf(runKMeansBaseline(copy, o).clusterOfPoint, truth, k);
}

// The K prototypes merged into `groups` by Ward (weighted by predicted sizes); every point takes
// its cluster's group.
std::vector<std::int32_t> wardGroups(const std::vector<float>& prototypes, const std::vector<std::int32_t>& cluster, int k,
                                     int dim, int groups) {
  std::vector<std::int64_t> sizes(std::size_t(k), 0);
  for (std::int32_t c : cluster) ++sizes[std::size_t(c)];
  const WardMerge m = wardMerge(prototypes.data(), sizes, k, dim, groups);
  std::vector<std::int32_t> out(cluster.size());
  for (std::size_t i = 0; i < cluster.size(); ++i) out[i] = m.group[std::size_t(cluster[i])];
  return out;
}

TrainSettings settingsOf(const std::string& variant, int k, int epochs, std::uint64_t seed) {
  TrainSettings s;
  s.preset = args().preset;
  s.backbone = variant.rfind("siam", 0) == 0 ? Backbone::Siamese : Backbone::EncoderFusion;
  s.inputFeatures = variant.find("+features") != std::string::npos;
  s.clusters = k;
  if (epochs) s.epochs = epochs;
  s.seed = seed;
  return s;
}

}  // namespace

TEST_CASE("DC3DCD vs k-means at the same K on simulated pairs") {
  const Args& a = args();
  std::map<std::string, std::vector<double>> deltas, ward50Deltas;
  for (std::uint64_t pairSeed : a.pairs) {
    CitySimOptions sim = a.sim;
    sim.seed = pairSeed;
    sim.size = a.size;
    SimulatedPair s = simulateCityPair(sim);
    const std::vector<std::int32_t> truth = integerValues(s.epoch2, attr::ChangeLabel);
    EpochPair pair(std::move(s.epoch1), std::move(s.epoch2));
    ensureFeatureChannels(pair, {});
    const double km = kmeansMiou(pair, truth, a.k, pairSeed), km50 = kmeansMiou(pair, truth, 50, pairSeed);
    for (const std::string& variant : a.variants)
      for (std::uint64_t trainSeed : a.trainSeeds) {
        TrainJobOptions job;
        job.settings = settingsOf(variant, a.k, a.epochs, trainSeed);
        job.modelPath = test::tempDir() + "/m" + std::to_string(pairSeed) + variant + std::to_string(trainSeed);
        const ModelConfig config = job.settings.resolve();
        std::vector<EpochPair> pairs{pair};
        TrainingData data = trainingDataFromPairs(std::move(pairs), {PairFiles{"e1", "e2", "sim"}}, config);
        const TrainJobResult trained = runTrainJob(data, job);
        ChangeSegmentationModel model = ChangeSegmentationModel::load(job.modelPath);
        const auto t0 = std::chrono::steady_clock::now();
        const std::vector<CloudPrediction> dl0 = predictDl0Clusters(model, *data.dataset);
        const RawPrediction p = toRawPoints(dl0[0], data.dataset->tile(0), data.pairs[0].epoch2());
        const double predictSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        double macc = 0;
        const double miou = miouOf(p.cluster, truth, a.k, &macc);
        const double ward50 =
            miouOf(wardGroups(model.prototypes(), p.cluster, a.k, config.network.headWidth, 50), truth, 50);
        nlohmann::json line{{"bench", "dc3dcd_quality"}, {"pair_seed", pairSeed}, {"points_epoch2", truth.size()},
                            {"variant", variant}, {"train_seed", trainSeed}, {"k", a.k}, {"epochs", config.training.epochs},
                            {"miou_ch", miou}, {"macc", macc}, {"kmeans_miou_ch", km}, {"delta_miou_ch", miou - km},
                            {"ward50_miou_ch", ward50}, {"kmeans50_miou_ch", km50},
                            {"monitor_last_epoch_miou_ch", 100 * trained.training.log.back().miouChange},
                            {"train_s", trained.trainSeconds}, {"predict_s", predictSeconds}};
        double phase[4] = {0, 0, 0, 0};
        for (const EpochRecord& r : trained.training.log) {
          phase[0] += r.featureSeconds;
          phase[1] += r.kmeansSeconds;
          phase[2] += r.assignSeconds;
          phase[3] += r.trainSeconds;
        }
        line["feature_pass_s"] = phase[0];
        line["kmeans_s"] = phase[1];
        line["labels_s"] = phase[2];
        line["steps_s"] = phase[3];
        std::printf("%s\n", line.dump().c_str());
        std::fflush(stdout);
        deltas[variant].push_back(miou - km);
        ward50Deltas[variant].push_back(ward50 - km50);
        CHECK(std::isfinite(miou));
      }
  }
  for (const auto& [variant, d] : deltas) {
    double mean = 0, lo = 1e9, w = 0;
    for (double x : d) mean += x / double(d.size()), lo = std::min(lo, x);
    for (double x : ward50Deltas[variant]) w += x / double(d.size());
    std::printf("%s\n", nlohmann::json{{"bench", "dc3dcd_quality_summary"}, {"variant", variant}, {"k", a.k},
                                       {"runs", d.size()}, {"mean_delta_miou_ch", mean}, {"min_delta_miou_ch", lo},
                                       {"mean_ward50_delta_miou_ch", w}}
                            .dump()
                            .c_str());
  }
}

// Options before the harness sees argv (it treats a positional word as a case filter).
struct ArgsFromEnvironment {
  ArgsFromEnvironment() {
    auto env = [](const char* n) -> std::string { const char* v = std::getenv(n); return v ? v : ""; };
    Args& a = args();
    if (!env("DC3DCD_BENCH_PAIRS").empty()) a.pairs = list<std::uint64_t>(env("DC3DCD_BENCH_PAIRS"));
    if (!env("DC3DCD_BENCH_TRAIN_SEEDS").empty()) a.trainSeeds = list<std::uint64_t>(env("DC3DCD_BENCH_TRAIN_SEEDS"));
    if (!env("DC3DCD_BENCH_VARIANTS").empty()) a.variants = list<std::string>(env("DC3DCD_BENCH_VARIANTS"));
    if (!env("DC3DCD_BENCH_SIZE").empty()) a.size = std::stod(env("DC3DCD_BENCH_SIZE"));
    if (!env("DC3DCD_BENCH_K").empty()) a.k = std::stoi(env("DC3DCD_BENCH_K"));
    if (!env("DC3DCD_BENCH_EPOCHS").empty()) a.epochs = std::stoi(env("DC3DCD_BENCH_EPOCHS"));
    if (!env("DC3DCD_BENCH_PRESET").empty()) a.preset = env("DC3DCD_BENCH_PRESET");
    if (!env("DC3DCD_BENCH_DENSITY1").empty()) a.sim.density1 = std::stod(env("DC3DCD_BENCH_DENSITY1"));
    if (!env("DC3DCD_BENCH_DENSITY2").empty()) a.sim.density2 = std::stod(env("DC3DCD_BENCH_DENSITY2"));
    if (!env("DC3DCD_BENCH_NOISE1").empty()) a.sim.noise1 = std::stod(env("DC3DCD_BENCH_NOISE1"));
    if (!env("DC3DCD_BENCH_NOISE2").empty()) a.sim.noise2 = std::stod(env("DC3DCD_BENCH_NOISE2"));
  }
} argsFromEnvironment;
