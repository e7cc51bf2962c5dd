// Benchmark (label bench): DC3DCD against our k-means baseline at the same K on simulated pairs.
// Per pair, preset and variant, one JSON line:
//   {"bench":"dc3dcd_quality","pair_seed":..,"preset":..,"variant":"efs+features","train_seed":..,
//    "k":1000,"miou_ch":..,"macc":..,"kmeans_miou_ch":..,"delta_miou_ch":..,
//    "ward50_miou_ch":.. (the K prototypes merged into 50 groups),"kmeans50_miou_ch":..,
//    "train_s":..,"predict_s":..,"feature_pass_s":..,"kmeans_s":..,"labels_s":..,"steps_s":..,
//    "pair":{the drawn simulation parameters}}
// then one summary line per preset and variant: mean and worst delta over the pairs.
// With DC3DCD_BENCH_TRANSFER="1,2,3,4:5,6,7,8" it runs the paper's protocol instead: one model
// trained on the first tiles (a directory of pairs, as `dc3dcd train DIR`), used unchanged on the
// unseen ones; scored per tile and as one cumulative confusion matrix (majority mapping over all
// test tiles, as `dc3dcd eval --pred DIR --truth DIR`), against k-means fitted on each test tile.
//
// Chosen by environment variables (the harness reads argv as a case filter):
//   DC3DCD_BENCH_PAIRS (1,2,3)   pair seeds; with DC3DCD_BENCH_VARY=1 (the default) each seed also
//                                draws every survey and city parameter (dc3dcd simulate --vary SEED)
//   DC3DCD_BENCH_TARGET (125000) epoch-2 points per varied pair (the tile size follows)
//   DC3DCD_BENCH_VARY=0          the default city instead, DC3DCD_BENCH_SIZE m (150), with
//                                DC3DCD_BENCH_DENSITY1/2, DC3DCD_BENCH_NOISE1/2 if given
//   DC3DCD_BENCH_PRESETS (cpu)   presets (names or JSON files), e.g. cpu,/tmp/wide.json
//   DC3DCD_BENCH_VARIANTS (efs+features; also siam+features, efs, siam)
//   DC3DCD_BENCH_TRAIN_SEEDS (1), DC3DCD_BENCH_K (1000), DC3DCD_BENCH_EPOCHS (the preset's)
//   DC3DCD_BENCH_THREADS (every core; the thread policy of the CLI, compute/compute_threads.h)
// About 4-5 minutes per training on 2 quiet cores.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench_env.h"
#include "cluster/ward_merge.h"
#include "compute/compute_threads.h"
#include "nn/torch_threads.h"
#include "eval/eval_report.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "dl_workflow/dc3dcd_job.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using test::commaList;

namespace {

struct Args {
  std::vector<std::uint64_t> pairs{1, 2, 3}, trainSeeds{1}, transferTrain, transferTest;
  std::vector<std::string> variants{"efs+features"}, presets{"cpu"};
  bool vary = true;
  double size = 150, target = 125000;
  int k = 1000, epochs = 0;
  CitySimOptions sim;  // the fixed city's densities and noise (DC3DCD_BENCH_DENSITY1, ...)
};

Args& args() {
  static Args a;
  return a;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

EvalReport scored(const std::vector<std::int32_t>& clusters, const std::vector<std::int32_t>& truth, int k) {
  return evaluateClustering(clusters, truth, ClassSchema::urb3dcd(), {k, true, 1, {}});
}

// mIoU_ch (%), with mAcc and the per-class IoU (%) when asked.
double miouOf(const std::vector<std::int32_t>& clusters, const std::vector<std::int32_t>& truth, int k,
              double* macc = nullptr, std::vector<double>* iou = nullptr) {
  const EvalReport r = scored(clusters, truth, k);
  if (macc) *macc = 100 * r.metrics.mAcc;
  if (iou)
    for (double x : r.metrics.iou) iou->push_back(100 * x);
  return 100 * r.metrics.mIoUChange;
}

std::vector<std::int32_t> kmeansClusters(const EpochPair& pair, int k, std::uint64_t seed) {
  BaselineOptions o;
  o.k = k;
  o.seed = seed;
  EpochPair copy = pair;
  return runKMeansBaseline(copy, o).clusterOfPoint;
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

TrainSettings settingsOf(const std::string& preset, const std::string& variant, std::uint64_t seed) {
  const Args& a = args();
  TrainSettings s;
  s.preset = preset;
  s.backbone = variant.rfind("siam", 0) == 0 ? Backbone::Siamese : Backbone::EncoderFusion;
  s.inputFeatures = variant.find("+features") != std::string::npos;
  s.clusters = a.k;
  if (a.epochs) s.epochs = a.epochs;
  s.seed = seed;
  return s;
}

// A simulated pair with its truth and the 10 features of both epochs.
struct BenchPair {
  std::uint64_t seed = 0;
  EpochPair pair;
  std::vector<std::int32_t> truth;
  nlohmann::json parameters;
};

nlohmann::json parametersOf(const CitySimOptions& o) {
  nlohmann::json j{{"size_m", o.size}};
  for (const CitySimParameter& p : citySimParameters()) j[p.jsonKey] = o.*(p.field);
  return j;
}

BenchPair simulatedPair(std::uint64_t seed) {
  const Args& a = args();
  CitySimOptions sim = a.sim;
  sim.seed = seed;
  sim.size = a.size;
  if (a.vary) {
    sim.targetPoints2 = a.target;
    sim = variedCitySimOptions(seed, sim);
  }
  SimulatedPair s = simulateCityPair(sim);
  std::vector<std::int32_t> truth = integerValues(s.epoch2, attr::ChangeLabel);
  BenchPair b{seed, EpochPair(std::move(s.epoch1), std::move(s.epoch2)), std::move(truth), parametersOf(s.options)};
  ensureFeatureChannels(b.pair, {});
  return b;
}

struct Trained {
  TrainJobResult result;
  ModelConfig config;
  std::string modelPath;
};

Trained train(std::vector<EpochPair> pairs, const std::string& preset, const std::string& variant,
              std::uint64_t trainSeed, const std::string& name) {
  TrainJobOptions job;
  job.settings = settingsOf(preset, variant, trainSeed);
  job.modelPath = test::tempDir() + "/m" + name;
  Trained t;
  t.config = job.settings.resolve();
  std::vector<PairFiles> files;
  for (std::size_t i = 0; i < pairs.size(); ++i) files.push_back(PairFiles{"e1", "e2", "sim" + std::to_string(i)});
  TrainingData data = trainingDataFromPairs(std::move(pairs), files, t.config);
  t.result = runTrainJob(data, job);
  t.modelPath = job.modelPath;
  return t;
}

// Clusters of every raw epoch-2 point of `pair` by a trained model.
std::vector<std::int32_t> predictClusters(ChangeSegmentationModel& model, const EpochPair& pair) {
  std::vector<EpochPair> one{pair};
  TrainingData data = trainingDataFromPairs(std::move(one), {PairFiles{"e1", "e2", "sim"}}, model.config());
  const std::vector<CloudPrediction> dl0 = predictDl0Clusters(model, *data.dataset);
  return toRawPoints(dl0[0], data.dataset->tile(0), data.pairs[0].epoch2()).cluster;
}

nlohmann::json phaseSeconds(const TrainJobResult& trained) {
  double phase[4] = {0, 0, 0, 0};
  for (const EpochRecord& r : trained.training.log) {
    phase[0] += r.featureSeconds;
    phase[1] += r.kmeansSeconds;
    phase[2] += r.assignSeconds;
    phase[3] += r.trainSeconds;
  }
  return {{"train_s", trained.trainSeconds}, {"feature_pass_s", phase[0]}, {"kmeans_s", phase[1]},
          {"labels_s", phase[2]}, {"steps_s", phase[3]}};
}

void printSummary(const std::string& bench, const std::map<std::string, std::vector<double>>& deltas,
                  const std::map<std::string, std::vector<double>>& scores,
                  const std::map<std::string, std::vector<double>>& ward50Deltas, int k) {
  for (const auto& [key, d] : deltas) {
    double mean = 0, lo = 1e9, w = 0, score = 0;
    for (double x : d) mean += x / double(d.size()), lo = std::min(lo, x);
    for (double x : scores.at(key)) score += x / double(d.size());
    for (double x : ward50Deltas.at(key)) w += x / double(d.size());
    std::printf("%s\n", nlohmann::json{{"bench", bench}, {"variant", key}, {"k", k}, {"runs", d.size()},
                                       {"mean_miou_ch", score}, {"mean_delta_miou_ch", mean},
                                       {"min_delta_miou_ch", lo}, {"mean_ward50_delta_miou_ch", w}}
                            .dump()
                            .c_str());
  }
}

}  // namespace

TEST_CASE("DC3DCD vs k-means at the same K on simulated pairs") {
  const Args& a = args();
  if (!a.transferTrain.empty()) return;
  std::map<std::string, std::vector<double>> deltas, scores, ward50Deltas;
  for (std::uint64_t pairSeed : a.pairs) {
    const BenchPair b = simulatedPair(pairSeed);
    std::vector<double> kmIou;
    const double km = miouOf(kmeansClusters(b.pair, a.k, pairSeed), b.truth, a.k, nullptr, &kmIou);
    const double km50 = miouOf(kmeansClusters(b.pair, 50, pairSeed), b.truth, 50);
    for (const std::string& preset : a.presets)
      for (const std::string& variant : a.variants)
        for (std::uint64_t trainSeed : a.trainSeeds) {
          const std::string key = preset + " " + variant;
          const Trained t = train({b.pair}, preset, variant, trainSeed,
                                  std::to_string(pairSeed) + "-" + std::to_string(trainSeed));
          ChangeSegmentationModel model = ChangeSegmentationModel::load(t.modelPath);
          const auto t0 = std::chrono::steady_clock::now();
          const std::vector<std::int32_t> cluster = predictClusters(model, b.pair);
          const double predictSeconds = seconds(t0);
          double macc = 0;
          std::vector<double> iou;
          const double miou = miouOf(cluster, b.truth, a.k, &macc, &iou);
          const double ward50 =
              miouOf(wardGroups(model.prototypes(), cluster, a.k, t.config.network.headWidth, 50), b.truth, 50);
          nlohmann::json line{{"bench", "dc3dcd_quality"}, {"pair_seed", pairSeed}, {"points_epoch2", b.truth.size()},
                              {"preset", preset}, {"variant", variant}, {"train_seed", trainSeed}, {"k", a.k},
                              {"epochs", t.config.training.epochs}, {"parameters", model.parameterCount()},
                              {"miou_ch", miou}, {"macc", macc}, {"kmeans_miou_ch", km}, {"delta_miou_ch", miou - km},
                              {"ward50_miou_ch", ward50}, {"kmeans50_miou_ch", km50},
                              {"monitor_last_epoch_miou_ch", 100 * t.result.training.log.back().miouChange},
                              {"predict_s", predictSeconds}};
          line.update(phaseSeconds(t.result));
          line["iou"] = iou;  // per class, schema order (urb3dcd: unchanged first)
          line["kmeans_iou"] = kmIou;
          line["pair"] = b.parameters;
          std::printf("%s\n", line.dump().c_str());
          std::fflush(stdout);
          deltas[key].push_back(miou - km);
          scores[key].push_back(miou);
          ward50Deltas[key].push_back(ward50 - km50);
          CHECK(std::isfinite(miou));
        }
  }
  printSummary("dc3dcd_quality_summary", deltas, scores, ward50Deltas, a.k);
}

TEST_CASE("DC3DCD trained on some tiles, used on unseen ones (the paper's protocol)") {
  const Args& a = args();
  if (a.transferTrain.empty()) return;
  std::vector<EpochPair> trainPairs;
  for (std::uint64_t s : a.transferTrain) trainPairs.push_back(simulatedPair(s).pair);
  std::vector<BenchPair> test;
  for (std::uint64_t s : a.transferTest) test.push_back(simulatedPair(s));
  std::map<std::string, std::vector<double>> deltas, scores, ward50Deltas;
  for (const std::string& preset : a.presets)
    for (const std::string& variant : a.variants)
      for (std::uint64_t trainSeed : a.trainSeeds) {
        const std::string key = preset + " " + variant;
        const Trained t = train(trainPairs, preset, variant, trainSeed, "transfer-" + std::to_string(trainSeed));
        ChangeSegmentationModel model = ChangeSegmentationModel::load(t.modelPath);
        std::vector<std::int32_t> all, allTruth;
        double kmMean = 0;
        for (const BenchPair& b : test) {
          const std::vector<std::int32_t> cluster = predictClusters(model, b.pair);
          const double km = miouOf(kmeansClusters(b.pair, a.k, b.seed), b.truth, a.k);
          const double miou = miouOf(cluster, b.truth, a.k);
          kmMean += km / double(test.size());
          nlohmann::json line{{"bench", "dc3dcd_transfer_tile"}, {"pair_seed", b.seed}, {"preset", preset},
                              {"variant", variant}, {"train_seed", trainSeed}, {"miou_ch", miou},
                              {"kmeans_miou_ch", km}, {"delta_miou_ch", miou - km}, {"pair", b.parameters}};
          std::printf("%s\n", line.dump().c_str());
          std::fflush(stdout);
          deltas[key].push_back(miou - km);
          scores[key].push_back(miou);
          ward50Deltas[key].push_back(0);
          all.insert(all.end(), cluster.begin(), cluster.end());
          allTruth.insert(allTruth.end(), b.truth.begin(), b.truth.end());
        }
        // One confusion matrix over the unseen tiles, one mapping (a cluster id means the same
        // on every tile of the campaign).
        const double cumulative = miouOf(all, allTruth, a.k);
        nlohmann::json line{{"bench", "dc3dcd_transfer"}, {"preset", preset}, {"variant", variant},
                            {"train_seed", trainSeed}, {"train_pairs", a.transferTrain}, {"test_pairs", a.transferTest},
                            {"cumulative_miou_ch", cumulative}, {"mean_tile_kmeans_miou_ch", kmMean}};
        line.update(phaseSeconds(t.result));
        std::printf("%s\n", line.dump().c_str());
        CHECK(std::isfinite(cumulative));
      }
  printSummary("dc3dcd_transfer_summary", deltas, scores, ward50Deltas, a.k);
}

// Options before the harness sees argv (it treats a positional word as a case filter).
struct ArgsFromEnvironment {
  ArgsFromEnvironment() {
    auto env = [](const char* n) -> std::string { const char* v = std::getenv(n); return v ? v : ""; };
    Args& a = args();
    setComputeThreads(env("DC3DCD_BENCH_THREADS").empty() ? 0 : std::stoi(env("DC3DCD_BENCH_THREADS")));
    followComputeThreads();  // LibTorch's pool too, as the CLI's network module does
    if (!env("DC3DCD_BENCH_PAIRS").empty()) a.pairs = commaList<std::uint64_t>(env("DC3DCD_BENCH_PAIRS"));
    if (!env("DC3DCD_BENCH_TRAIN_SEEDS").empty()) a.trainSeeds = commaList<std::uint64_t>(env("DC3DCD_BENCH_TRAIN_SEEDS"));
    if (!env("DC3DCD_BENCH_VARIANTS").empty()) a.variants = commaList<std::string>(env("DC3DCD_BENCH_VARIANTS"));
    if (!env("DC3DCD_BENCH_PRESETS").empty()) a.presets = commaList<std::string>(env("DC3DCD_BENCH_PRESETS"));
    if (!env("DC3DCD_BENCH_VARY").empty()) a.vary = env("DC3DCD_BENCH_VARY") != "0";
    if (!env("DC3DCD_BENCH_TARGET").empty()) a.target = std::stod(env("DC3DCD_BENCH_TARGET"));
    if (!env("DC3DCD_BENCH_SIZE").empty()) a.size = std::stod(env("DC3DCD_BENCH_SIZE"));
    if (!env("DC3DCD_BENCH_K").empty()) a.k = std::stoi(env("DC3DCD_BENCH_K"));
    if (!env("DC3DCD_BENCH_EPOCHS").empty()) a.epochs = std::stoi(env("DC3DCD_BENCH_EPOCHS"));
    if (!env("DC3DCD_BENCH_DENSITY1").empty()) a.sim.density1 = std::stod(env("DC3DCD_BENCH_DENSITY1"));
    if (!env("DC3DCD_BENCH_DENSITY2").empty()) a.sim.density2 = std::stod(env("DC3DCD_BENCH_DENSITY2"));
    if (!env("DC3DCD_BENCH_NOISE1").empty()) a.sim.noise1 = std::stod(env("DC3DCD_BENCH_NOISE1"));
    if (!env("DC3DCD_BENCH_NOISE2").empty()) a.sim.noise2 = std::stod(env("DC3DCD_BENCH_NOISE2"));
    const std::string transfer = env("DC3DCD_BENCH_TRANSFER");
    if (const std::size_t colon = transfer.find(':'); colon != std::string::npos) {
      a.transferTrain = commaList<std::uint64_t>(transfer.substr(0, colon));
      a.transferTest = commaList<std::uint64_t>(transfer.substr(colon + 1));
    }
  }
} argsFromEnvironment;
