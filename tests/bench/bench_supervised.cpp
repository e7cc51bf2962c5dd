// Benchmark (label bench): the whole table of issue 17 — learning from labels and from the
// analyst's names against DC3DCD and the paper's baselines — on randomised simulated pairs
// (dc3dcd simulate --vary SEED, ~125 k epoch-2 points each): the first half of the pairs are the
// labelled training tiles, the others the test tiles. Methods:
//   kmeans                   k-means at K on each test tile, majority mapping on that tile (the
//                            weakly supervised baseline, an oracle mapping)
//   rf                       random forest on the 10 hand-crafted features, trained on the
//                            training tiles' label_ch, applied to the test tiles
//   dsm-siamese, dsm-fc-ef   the 2-D baselines: FC-Siam-conc / FC-EF on the DSMs at 0.5 m, trained
//                            on the training tiles' label_ch (per-pixel majority), projected back
//   sup-siamkpconv           train --supervised label_ch, Siamese KPConv (the preset's network)
//   sup-efskpconv            the same, Encoder-Fusion SiamKPConv
//   dc3dcd                   DC3DCD (EFS + features, K) trained on the training tiles, used on the
//                            test tiles; scored by the K-cluster majority mapping on each tile
//                            (the oracle the review loop reaches)
//   dc3dcd+analyst           the same clusters named by the simulated analyst (simulated_analyst.h)
//                            with DC3DCD_SUP_DECISIONS decisions
//   dc3dcd+analyst+refine    refine on each test tile from those names (refine_job.h)
//   dc3dcd+analyst+rf        (asked for only) a forest grown on those names on each test tile, as
//                            baseline --method rf --labels MAPPING --clusters CLUSTERS does
//   dc3dcd-binary, dcva      binary change (the paper's binary table; miou_ch is then the IoU of
//                            "changed", macc the binary mAcc): DC3DCD's clusters mapped onto
//                            unchanged / changed by majority, and DCVA on the DC3DCD model's
//                            features (dcva_job.h, Otsu, no mapping)
// Per method and test tile one JSON line {"bench":"supervised","method":..,"pair_seed":..,
// "miou_ch":..,"macc":..,"train_s":..,"predict_s":..}, then one summary line per method:
// {"bench":"supervised_summary","method":..,"tiles":..,"mean_miou_ch":..,"worst_miou_ch":..,
// "mean_macc":..,"worst_macc":..,"train_s":..,"mean_predict_s":..}, and one line with the
// issue's targets (refine - oracle, supervised EFS, the order supervised > RF > k-means).
// Truth: the training tiles' label_ch trains rf and sup-*; the analyst reads the test tile's
// truth as an analyst's eyes would; no monitoring score feeds a loss.
//
// Environment (the harness reads argv as a case filter):
//   DC3DCD_SUP_PAIRS (1,2,3,4,5,6,7,8)  pair seeds; DC3DCD_SUP_TRAIN: how many train (half)
//   DC3DCD_SUP_TARGET (125000)  epoch-2 points per pair
//   DC3DCD_SUP_PRESET (cpu), DC3DCD_SUP_EPOCHS (the preset's: supervisedEpochs for sup-*), DC3DCD_SUP_K (1000)
//   DC3DCD_SUP_DECISIONS (50), DC3DCD_SUP_REFINE_EPOCHS (5), DC3DCD_SUP_RF_TREES (100)
//   DC3DCD_SUP_DSM_STEPS (600), DC3DCD_SUP_RF_SAMPLES (60000: the forest's class-balanced training rows)
//   DC3DCD_SUP_RF_VOTES (e.g. 0:0,1:0,0:0.5): the forest also scored with these vote settings,
//                            vote radius m : prior weight (ForestOptions)
//   DC3DCD_SUP_RF_INPUTS (hand-crafted+change; a list scores each), DC3DCD_SUP_RF_CONTEXT_RADIUS (0.75)
//   DC3DCD_SUP_METHODS (all of the above), DC3DCD_SUP_THREADS (every core)
//   DC3DCD_SUP_REFINE_VARIANTS: refine settings side by side (refineVariants below)
//   DC3DCD_SUP_REFINE_PRIORS: prior corrections scored on each refined network (0.5,1: two more lines)
//   DC3DCD_SUP_SMOOTH: radii (m) at which the oracle, the analyst's and refine's maps are scored again
//                            after a mode filter over each point's epoch-2 neighbours (smoothedCodes)
//   DC3DCD_SUP_MODEL_DIR: keep the trained networks there and reuse them (cachedModelPath below);
//                            a training interrupted there resumes from its checkpoint
//   DC3DCD_SUP_EPOCHS_CURVE (e.g. 18,36,54): the supervised networks trained once, each count
//                            resumed from the previous count's checkpoint, the test tiles scored at
//                            every count (method "sup-efskpconv[epochs=18]" ...; train_s the total)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "bench_env.h"
#include "common/atomic_file.h"
#include "common/stopwatch.h"
#include "compute/compute_threads.h"
#include "dl_workflow/dc3dcd_job.h"
#include "dl_workflow/dcva_job.h"
#include "dl_workflow/dsm_network_job.h"
#include "dl_workflow/refine_job.h"
#include "eval/binary_change.h"
#include "eval/eval_report.h"
#include "nn/torch_threads.h"
#include "review/cluster_statistics.h"
#include "sim/city_simulator.h"
#include "simulated_analyst.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/forest_job.h"

using namespace dc3dcd;
using test::commaList;
using test::envText;

namespace {

struct Tile {
  std::uint64_t seed = 0;
  EpochPair pair;
  std::vector<std::int32_t> truth;
  PairFiles files;
};

Tile simulatedTile(std::uint64_t seed, double target) {
  CitySimOptions sim;
  sim.seed = seed;
  sim.targetPoints2 = target;
  SimulatedPair s = simulateCityPair(variedCitySimOptions(seed, sim));
  Tile t{seed, EpochPair(std::move(s.epoch1), std::move(s.epoch2)), {}, {"e1", "e2", "vary" + std::to_string(seed)}};
  t.truth = integerValues(t.pair.epoch2(), attr::ChangeLabel);
  ensureFeatureChannels(t.pair, {});
  return t;
}

struct Score {
  double miou = 0, macc = 0;
  std::vector<double> iou;  // per class, %
};

Score scoreOf(const EvalReport& r) {
  Score s{100 * r.metrics.mIoUChange, 100 * r.metrics.mAcc, {}};
  for (double v : r.metrics.iou) s.iou.push_back(100 * v);
  return s;
}

// Class codes per point (urb3dcd) against the truth, as given (no mapping).
Score scoreCodes(const std::vector<int>& code, const std::vector<std::int32_t>& truth) {
  const ClassSchema schema = ClassSchema::urb3dcd();
  std::vector<std::int32_t> cls(code.size());
  for (std::size_t i = 0; i < code.size(); ++i) cls[i] = schema.indexOf(code[i]);
  EvalOptions eo;
  eo.clusters = schema.size();
  eo.mapping = schema.ids;
  return scoreOf(evaluateClustering(cls, truth, schema, eo));
}

// Clusters against the truth under their majority mapping on this tile (the oracle).
Score scoreClusters(const std::vector<std::int32_t>& cluster, const std::vector<std::int32_t>& truth, int k) {
  EvalOptions eo;
  eo.clusters = k;
  return scoreOf(evaluateClustering(cluster, truth, ClassSchema::urb3dcd(), eo));
}

// Binary change: `cluster` mapped by majority onto binary truth (`mapping` empty) or taken as it is
// (0 unchanged, 1 changed).
Score scoreBinary(const std::vector<std::int32_t>& cluster, const std::vector<std::int32_t>& truth, int k, bool asIs) {
  EvalOptions eo;
  eo.clusters = k;
  if (asIs) eo.mapping = {0, 1};
  return scoreOf(evaluateClustering(cluster, binaryIds(truth, ClassSchema::urb3dcd(), "truth"), binarySchema(), eo));
}

// Class codes voted over each point's epoch-2 neighbours within `radius` m (a mode filter,
// neighbourhoodVotes on one-hot shares): DC3DCD_SUP_SMOOTH's probe of spatial smoothing.
std::vector<int> smoothedCodes(const PointCloud& epoch2, const std::vector<int>& code, float radius) {
  const ClassSchema schema = ClassSchema::urb3dcd();
  const int c = schema.size();
  std::vector<float> shares(code.size() * std::size_t(c), 0.0f);
  for (std::size_t i = 0; i < code.size(); ++i) {
    const int k = schema.indexOf(code[i]);
    if (k >= 0) shares[i * std::size_t(c) + std::size_t(k)] = 1.0f;
  }
  shares = neighbourhoodVotes(epoch2, shares, c, radius);
  std::vector<int> out(code.size());
  for (std::size_t i = 0; i < code.size(); ++i) {
    const float* row = shares.data() + i * std::size_t(c);
    out[i] = schema.ids[std::size_t(std::max_element(row, row + c) - row)];
  }
  return out;
}

struct Results {
  std::map<std::string, std::vector<Score>> scores;
  std::map<std::string, double> trainSeconds;
  std::map<std::string, std::vector<double>> predictSeconds;
  void add(const std::string& method, const Tile& t, Score s, double predictS) {
    scores[method].push_back(s);
    predictSeconds[method].push_back(predictS);
    std::printf("%s\n", nlohmann::json{{"bench", "supervised"}, {"method", method}, {"pair_seed", t.seed},
                                       {"points_epoch2", t.truth.size()}, {"miou_ch", s.miou}, {"macc", s.macc}, {"iou", s.iou},
                                       {"train_s", trainSeconds[method]}, {"predict_s", predictS}}
                            .dump()
                            .c_str());
    std::fflush(stdout);
    CHECK(std::isfinite(s.miou));
  }
  double mean(const std::string& m) const {
    double x = 0;
    for (const Score& s : scores.at(m)) x += s.miou / double(scores.at(m).size());
    return x;
  }
};

TrainingData dataOf(std::vector<const Tile*> tiles, const ModelConfig& config) {
  std::vector<EpochPair> pairs;
  std::vector<PairFiles> files;
  for (const Tile* t : tiles) {
    pairs.push_back(t->pair);
    files.push_back(t->files);
  }
  return trainingDataFromPairs(std::move(pairs), files, config);
}

RawPrediction predictRaw(ChangeSegmentationModel& model, const Tile& t) {
  TrainingData data = dataOf({&t}, model.config());
  return toRawPoints(predictTileDl0Clusters(model, *data.dataset, 0), data.dataset->tile(0), data.pairs[0].epoch2());
}

// A network trained on the training tiles (DC3DCD, or supervised by their label_ch).
struct Trained {
  ChangeSegmentationModel model;
  double seconds = 0;
  std::string path;  // the model; its checkpoint beside it (path + ".checkpoint")
};
// With DC3DCD_SUP_MODEL_DIR, a network trained once is kept there under a name made of what it was
// trained from (method, training pairs, points per pair, preset and its augmentation, epochs, K,
// seed) and loaded on the next run instead of trained again (its train_s is the recorded one): a
// sweep over refine's settings then pays DC3DCD's training once.
std::string cachedModelPath(const std::vector<const Tile*>& train, const TrainSettings& s, const std::string& name,
                            double target) {
  const std::string dir = envText("DC3DCD_SUP_MODEL_DIR");
  if (dir.empty()) return {};
  std::ostringstream key;
  key << name << "-pairs";
  for (const Tile* t : train) key << "_" << t->seed;
  key << "-n" << std::llround(target) << "-" << s.preset;
  // A preset's density augmentation (supervised training's own since data.supervisedAugmentMinKeep).
  if (const float keep = s.resolve(name.rfind("sup-", 0) == 0).data.augmentMinKeep; keep < 1) key << "-aug" << keep;
  key << "-e" << (s.epochs ? std::to_string(*s.epochs) : "preset") << "-k"
      << (s.clusters ? std::to_string(*s.clusters) : "none") << "-s" << s.seed << ".dc3dcd";
  std::filesystem::create_directories(dir);
  return (std::filesystem::path(dir) / key.str()).string();
}

// Resumed (only the further epochs trained; the lr schedule depends on the epoch alone, so the
// result is the uninterrupted run): an interrupted run of the same name's checkpoint in
// DC3DCD_SUP_MODEL_DIR, else `grownFrom`'s (a network of fewer epochs, same settings otherwise).
// The seconds are then this run's plus the resumed epochs' own (from the log).
Trained trainNetwork(const std::vector<const Tile*>& train, TrainSettings settings, bool supervised, const std::string& name,
                     double target, const Trained* grownFrom = nullptr) {
  TrainJobOptions job;
  job.settings = settings;
  if (supervised) {
    job.settings.clusters.reset();
    job.supervised.labels = attr::ChangeLabel;
    if (!job.settings.epochs) job.settings.epochs = job.settings.resolve(true).training.epochs;  // named by its count
  }
  const std::string cached = cachedModelPath(train, job.settings, name, target);
  if (!cached.empty() && std::filesystem::exists(cached) && std::filesystem::exists(cached + ".seconds")) {
    std::ifstream in(cached + ".seconds");
    double seconds = 0;
    in >> seconds;
    std::fprintf(stderr, "bench_supervised: %s from %s\n", name.c_str(), cached.c_str());
    return {ChangeSegmentationModel::load(cached), seconds, cached};
  }
  job.modelPath = cached.empty() ? test::tempDir() + "/" + name + "-e" +
                                     (job.settings.epochs ? std::to_string(*job.settings.epochs) : "preset") + ".dc3dcd"
                                 : cached;
  const std::string checkpoint = job.modelPath + ".checkpoint";
  job.resume = !cached.empty() && std::filesystem::exists(checkpoint);
  if (!job.resume && grownFrom) {
    std::filesystem::copy_file(grownFrom->path + ".checkpoint", checkpoint, std::filesystem::copy_options::overwrite_existing);
    job.resume = true;
  }
  if (job.resume) std::fprintf(stderr, "bench_supervised: %s resumes %s\n", name.c_str(), checkpoint.c_str());
  TrainingData data = dataOf(train, job.settings.resolve(supervised));
  const auto t0 = std::chrono::steady_clock::now();
  const TrainJobResult r = runTrainJob(data, job);
  double seconds = secondsSince(t0);
  for (int e = 0; e < r.training.resumedFromEpoch; ++e) seconds += r.training.log[std::size_t(e)].totalSeconds;
  if (!cached.empty()) writeTextFileAtomically(cached + ".seconds", std::to_string(seconds) + "\n");
  return {ChangeSegmentationModel::load(job.modelPath), seconds, job.modelPath};
}

std::vector<std::int32_t> withoutHeldOut(std::vector<std::int32_t> classIndex, const std::vector<std::uint8_t>& heldOut) {
  for (std::size_t i = 0; i < classIndex.size(); ++i)
    if (heldOut[i]) classIndex[i] = -1;
  return classIndex;
}

// DC3DCD_SUP_REFINE_VARIANTS: refine settings measured side by side on the same clusters and names,
// ';'-separated, each ','-separated key=value (epochs, holdout, lr, margin 0/1, filter); the method is
// then "dc3dcd+analyst+refine[<variant>]". Unset: the one default refine.
struct RefineVariant {
  std::string method;
  RefineOptions options;
};
std::vector<RefineVariant> refineVariants() {
  RefineOptions base;
  base.epochs = std::stoi(envText("DC3DCD_SUP_REFINE_EPOCHS", std::to_string(base.epochs)));
  const std::string text = envText("DC3DCD_SUP_REFINE_VARIANTS");
  if (text.empty()) return {{"dc3dcd+analyst+refine", base}};
  std::vector<RefineVariant> out;
  std::stringstream variants(text);
  for (std::string v; std::getline(variants, v, ';');) {
    RefineVariant r{"dc3dcd+analyst+refine[" + v + "]", base};
    std::stringstream items(v);
    for (std::string item; std::getline(items, item, ',');) {
      const std::size_t eq = item.find('=');
      REQUIRE(eq != std::string::npos);
      const std::string key = item.substr(0, eq);
      const double value = std::stod(item.substr(eq + 1));
      if (key == "epochs") r.options.epochs = int(value);
      else if (key == "holdout") r.options.holdout = value;
      else if (key == "lr") r.options.learningRate = value;
      else if (key == "margin") r.options.marginWeights = value != 0;
      else if (key == "filter") r.options.filterConfidence = value;
      else if (key == "prior") r.options.priorCorrection = value;
      else throw std::runtime_error("DC3DCD_SUP_REFINE_VARIANTS: unknown key " + key);
    }
    out.push_back(r);
  }
  return out;
}

bool wanted(const std::vector<std::string>& methods, const std::string& m) {
  return std::find(methods.begin(), methods.end(), m) != methods.end();
}

}  // namespace

TEST_CASE("supervised, refine, RF, k-means and DC3DCD on unseen simulated tiles") {
  setComputeThreads(envText("DC3DCD_SUP_THREADS").empty() ? 0 : std::stoi(envText("DC3DCD_SUP_THREADS")));
  followComputeThreads();
  const std::vector<std::uint64_t> seeds = commaList<std::uint64_t>(envText("DC3DCD_SUP_PAIRS", "1,2,3,4,5,6,7,8"));
  const std::size_t trainCount = envText("DC3DCD_SUP_TRAIN").empty() ? seeds.size() / 2 : std::stoul(envText("DC3DCD_SUP_TRAIN"));
  REQUIRE(trainCount >= 1 && trainCount < seeds.size());
  const double target = std::stod(envText("DC3DCD_SUP_TARGET", "125000"));
  const int k = std::stoi(envText("DC3DCD_SUP_K", "1000")), decisions = std::stoi(envText("DC3DCD_SUP_DECISIONS", "50"));
  const std::vector<std::string> methods = commaList<std::string>(envText(
      "DC3DCD_SUP_METHODS", "kmeans,rf,dsm-siamese,dsm-fc-ef,sup-siamkpconv,sup-efskpconv,dc3dcd,dc3dcd+analyst,dc3dcd+analyst+refine,dc3dcd-binary,dcva"));
  TrainSettings settings;
  settings.preset = envText("DC3DCD_SUP_PRESET", "cpu");
  settings.clusters = k;
  settings.inputFeatures = true;
  if (!envText("DC3DCD_SUP_EPOCHS").empty()) settings.epochs = std::stoi(envText("DC3DCD_SUP_EPOCHS"));
  settings.seed = 1;

  std::vector<Tile> tiles;
  for (std::uint64_t s : seeds) tiles.push_back(simulatedTile(s, target));
  std::vector<const Tile*> train, test;
  for (std::size_t i = 0; i < tiles.size(); ++i) (i < trainCount ? train : test).push_back(&tiles[i]);
  Results results;

  if (wanted(methods, "kmeans"))
    for (const Tile* t : test) {
      const auto t0 = std::chrono::steady_clock::now();
      BaselineOptions o;
      o.k = k;
      o.seed = t->seed;
      EpochPair copy = t->pair;
      const std::vector<std::int32_t> cluster = runKMeansBaseline(copy, o).clusterOfPoint;
      results.add("kmeans", *t, scoreClusters(cluster, t->truth, k), secondsSince(t0));
    }

  // DC3DCD_SUP_RF_INPUTS (hand-crafted+change): the forest's inputs, ForestOptions; a list scores
  // each ("rf" for the default, "rf hand-crafted" for the paper's 10 features alone).
  for (const std::string& inputs : test::envList<std::string>("DC3DCD_SUP_RF_INPUTS", {"hand-crafted+change"})) {
    if (!wanted(methods, "rf")) break;
    if (inputs != "hand-crafted" && inputs != "hand-crafted+change")
      throw std::runtime_error("DC3DCD_SUP_RF_INPUTS: hand-crafted or hand-crafted+change, not " + inputs);
    const std::string rf = inputs == "hand-crafted+change" ? "rf" : "rf " + inputs;
    std::vector<EpochPair> copies;
    std::vector<EpochPair*> pairs;
    std::vector<PairFiles> files;
    for (const Tile* t : train) copies.push_back(t->pair), files.push_back(t->files);
    for (EpochPair& p : copies) pairs.push_back(&p);
    LabelOptions labels;
    labels.labels = attr::ChangeLabel;
    ForestOptions fo;
    fo.trees = std::stoi(envText("DC3DCD_SUP_RF_TREES", "100"));
    fo.maxSamples = std::stoll(envText("DC3DCD_SUP_RF_SAMPLES", std::to_string(fo.maxSamples)));
    fo.changeContext = inputs == "hand-crafted+change";
    fo.contextRadius = std::stof(envText("DC3DCD_SUP_RF_CONTEXT_RADIUS", std::to_string(fo.contextRadius)));
    const auto t0 = std::chrono::steady_clock::now();
    ForestTrainResult forest = trainForestBaseline(pairs, files, labels, fo, {});
    results.trainSeconds[rf] = secondsSince(t0);
    for (const Tile* t : test) {
      EpochPair copy = t->pair;
      const ForestPrediction p = predictForest(forest.model, copy);
      results.add(rf, *t, scoreCodes(p.code, t->truth), p.predictSeconds);
    }
    // DC3DCD_SUP_RF_VOTES: the same forest scored with other vote settings ("rf r=1 w=0.5" lines)
    for (const std::string& setting : test::envList<std::string>("DC3DCD_SUP_RF_VOTES", {})) {
      const std::size_t colon = setting.find(':');
      if (colon == std::string::npos) throw std::runtime_error("DC3DCD_SUP_RF_VOTES: give radius:weight, not " + setting);
      forest.model.voteRadius = std::stof(setting.substr(0, colon));
      forest.model.priorWeight = std::stod(setting.substr(colon + 1));
      const std::string name = rf + " r=" + setting.substr(0, colon) + " w=" + setting.substr(colon + 1);
      for (const Tile* t : test) {
        EpochPair copy = t->pair;
        const ForestPrediction p = predictForest(forest.model, copy);
        results.add(name, *t, scoreCodes(p.code, t->truth), p.predictSeconds);
      }
    }
  }

  for (const DsmArchitecture a : {DsmArchitecture::Siamese, DsmArchitecture::EarlyFusion}) {
    const std::string method = dsmArchitectureName(a);
    if (!wanted(methods, method)) continue;
    std::vector<const EpochPair*> pairs;
    std::vector<PairFiles> files;
    for (const Tile* t : train) pairs.push_back(&t->pair), files.push_back(t->files);
    LabelOptions labels;
    labels.labels = attr::ChangeLabel;
    DsmNetworkOptions o;
    o.architecture = a;
    o.steps = std::stoi(envText("DC3DCD_SUP_DSM_STEPS", "600"));
    DsmTrainResult net = trainDsmNetwork(pairs, files, labels, o);
    results.trainSeconds[method] = net.seconds;
    for (const Tile* t : test) {
      const DsmPrediction p = predictDsmNetwork(net.model, t->pair);
      results.add(method, *t, scoreCodes(p.code, t->truth), p.seconds);
    }
  }

  const std::vector<int> curve = test::envList<int>("DC3DCD_SUP_EPOCHS_CURVE", {});
  REQUIRE(std::is_sorted(curve.begin(), curve.end()) && (curve.empty() || curve.front() >= 1));
  for (const Backbone b : {Backbone::Siamese, Backbone::EncoderFusion}) {
    const std::string method = "sup-" + backboneName(b);
    if (!wanted(methods, method)) continue;
    std::vector<std::optional<int>> counts{settings.epochs};
    if (!curve.empty()) counts.assign(curve.begin(), curve.end());
    std::optional<Trained> previous;
    for (const std::optional<int>& epochs : counts) {
      TrainSettings s = settings;
      s.backbone = b;
      s.epochs = epochs;
      previous = trainNetwork(train, s, true, method, target, previous ? &*previous : nullptr);
      const std::string label = curve.empty() ? method : method + "[epochs=" + std::to_string(*epochs) + "]";
      results.trainSeconds[label] = previous->seconds;
      for (const Tile* t : test) {
        const auto t0 = std::chrono::steady_clock::now();
        const RawPrediction p = predictRaw(previous->model, *t);
        std::vector<int> code(p.cluster.begin(), p.cluster.end());  // urb3dcd: code = index
        results.add(label, *t, scoreCodes(code, t->truth), secondsSince(t0));
      }
    }
  }

  const bool analyst = wanted(methods, "dc3dcd+analyst"), refine = wanted(methods, "dc3dcd+analyst+refine");
  const bool namesForest = wanted(methods, "dc3dcd+analyst+rf");
  const bool binary = wanted(methods, "dc3dcd-binary"), dcva = wanted(methods, "dcva");
  if (wanted(methods, "dc3dcd") || analyst || refine || namesForest || binary || dcva) {
    TrainSettings s = settings;
    s.backbone = Backbone::EncoderFusion;
    Trained net = trainNetwork(train, s, false, "dc3dcd", target);
    for (const char* m : {"dc3dcd", "dc3dcd+analyst"}) results.trainSeconds[m] = net.seconds;
    const std::vector<RefineVariant> variants = refineVariants();
    // DC3DCD_SUP_REFINE_PRIORS: each refined network scored again under these prior corrections
    // (RefineOptions::priorCorrection, added to the variant's), by a prediction pass alone.
    const std::vector<double> priors = test::envList<double>("DC3DCD_SUP_REFINE_PRIORS", {});
    const ClassSchema schema = ClassSchema::urb3dcd();
    for (const Tile* t : test) {
      auto t0 = std::chrono::steady_clock::now();
      const RawPrediction p = predictRaw(net.model, *t);
      const double predictS = secondsSince(t0);
      if (wanted(methods, "dc3dcd")) results.add("dc3dcd", *t, scoreClusters(p.cluster, t->truth, k), predictS);
      if (binary) results.add("dc3dcd-binary", *t, scoreBinary(p.cluster, t->truth, k, false), predictS);
      if (dcva) {
        const DcvaResult d = runDcva(net.model, t->pair);
        results.add("dcva", *t, scoreBinary(std::vector<std::int32_t>(d.changed.begin(), d.changed.end()), t->truth, 2, true),
                    d.seconds);
      }
      if (!analyst && !refine && !namesForest) continue;
      // The analyst on this tile's clusters (groups from the data, the studio's default).
      t0 = std::chrono::steady_clock::now();
      const ClusterStatsTable table = computeClusterStatistics(t->pair, p.cluster);
      test::Truth truth;
      truth.classes = schema.size();
      for (std::size_t i = 0; i < p.cluster.size(); ++i) {
        auto& row = truth.counts[p.cluster[i]];
        row.resize(std::size_t(truth.classes), 0);
        ++row[std::size_t(t->truth[i])];
      }
      int accepted = 0, groups = 0;
      std::map<int, int> looks;
      std::map<std::int32_t, int> mapping;
      test::simulateAnalyst(false, table, truth, 0, {decisions}, accepted, groups, looks, &mapping);
      std::vector<int> code(p.cluster.size());
      for (std::size_t i = 0; i < code.size(); ++i) {
        const auto it = mapping.find(p.cluster[i]);
        code[i] = it == mapping.end() ? 0 : it->second;  // unnamed scores as unchanged
      }
      const double analystS = secondsSince(t0);
      if (analyst) results.add("dc3dcd+analyst", *t, scoreCodes(code, t->truth), predictS + analystS);
      const std::vector<double> smoothing = test::envList<double>("DC3DCD_SUP_SMOOTH", {});
      if (!smoothing.empty()) {
        std::vector<int> oracle(code.size());
        for (std::size_t i = 0; i < code.size(); ++i) {
          const std::vector<std::int64_t>& row = truth.counts[p.cluster[i]];
          oracle[i] = schema.ids[std::size_t(std::max_element(row.begin(), row.end()) - row.begin())];
        }
        results.add("dc3dcd[as codes]", *t, scoreCodes(oracle, t->truth), predictS);
        for (double r : smoothing) {
          results.add("dc3dcd[smooth=" + std::to_string(r) + "]", *t, scoreCodes(smoothedCodes(t->pair.epoch2(), oracle, float(r)), t->truth), predictS);
          results.add("dc3dcd+analyst[smooth=" + std::to_string(r) + "]", *t, scoreCodes(smoothedCodes(t->pair.epoch2(), code, float(r)), t->truth), predictS);
        }
      }
      if (namesForest) {
        // A forest grown on this tile's named points (unnamed clusters left out), as `baseline
        // --method rf --labels MAPPING.json --clusters CLUSTERS` does.
        t0 = std::chrono::steady_clock::now();
        EpochPair named = t->pair;
        AttributeInfo info{"analyst_class", ScalarType::UInt8, "the simulated analyst's class", 1.0, 0.0, 255.0};
        std::uint8_t* out = named.epoch2().addAttribute(info).data<std::uint8_t>();
        for (std::size_t i = 0; i < code.size(); ++i) out[i] = mapping.count(p.cluster[i]) ? std::uint8_t(code[i]) : 255;
        LabelOptions names;
        names.labels = "analyst_class";
        ForestOptions fo;
        const ForestTrainResult forest = trainForestBaseline({&named}, {t->files}, names, fo, {});
        const ForestPrediction fp = predictForest(forest.model, named);
        results.add("dc3dcd+analyst+rf", *t, scoreCodes(fp.code, t->truth), predictS + analystS + secondsSince(t0));
      }
      if (!refine) continue;
      TrainingLabels labels;
      labels.schema = schema;
      labels.mapping = ChangeMapping{schema, mapping};
      PointLabels points;
      points.cluster = p.cluster;
      points.margin = p.margin;
      for (std::size_t i = 0; i < code.size(); ++i)
        points.classIndex.push_back(mapping.count(p.cluster[i]) ? schema.indexOf(mapping.at(p.cluster[i])) : -1);
      labels.tiles.push_back(std::move(points));
      TrainingData data = dataOf({t}, net.model.config());
      for (const RefineVariant& v : variants) {
        RefineOptions ro = v.options;
        if (!priors.empty()) ro.modelOut = test::tempDir() + "/refined.dc3dcd";
        t0 = std::chrono::steady_clock::now();
        const RefineResult r = refineModel(net.model, data, labels, ro, {});
        const double refineS = secondsSince(t0);
        results.trainSeconds[v.method] = net.seconds;
        results.add(v.method, *t, scoreCodes(r.code, t->truth), predictS + analystS + refineS);
        for (double rad : test::envList<double>("DC3DCD_SUP_SMOOTH", {}))
          results.add(v.method + "[smooth=" + std::to_string(rad) + "]", *t, scoreCodes(smoothedCodes(t->pair.epoch2(), r.code, float(rad)), t->truth), predictS);
        // The same refined network under other prior corrections (on top of the variant's own).
        for (double tau : priors) {
          ChangeSegmentationModel refined = ChangeSegmentationModel::load(ro.modelOut);
          refined.addToClassifierBias(namePriorShift(r.heldOut.empty() ? labels.tiles[0].classIndex : withoutHeldOut(labels.tiles[0].classIndex, r.heldOut), schema.size(), tau));
          t0 = std::chrono::steady_clock::now();
          const RawPrediction p2 = predictRaw(refined, *t);
          const std::vector<int> code2(p2.cluster.begin(), p2.cluster.end());  // urb3dcd: code = index
          std::ostringstream name;
          name << v.method.substr(0, v.method.size() - (v.method.back() == ']' ? 1 : 0)) << (v.method.back() == ']' ? "," : "[")
               << "prior+=" << tau << "]";
          results.trainSeconds[name.str()] = net.seconds;
          results.add(name.str(), *t, scoreCodes(code2, t->truth), predictS + analystS + refineS + secondsSince(t0));
        }
      }
    }
  }

  for (const auto& [method, scores] : results.scores) {
    double meanMiou = 0, worstMiou = 1e9, meanMacc = 0, worstMacc = 1e9, predict = 0;
    for (const Score& s : scores) {
      meanMiou += s.miou / double(scores.size());
      meanMacc += s.macc / double(scores.size());
      worstMiou = std::min(worstMiou, s.miou);
      worstMacc = std::min(worstMacc, s.macc);
    }
    for (double x : results.predictSeconds[method]) predict += x / double(scores.size());
    std::printf("%s\n", nlohmann::json{{"bench", "supervised_summary"}, {"method", method}, {"tiles", scores.size()},
                                       {"train_pairs", std::vector<std::uint64_t>(seeds.begin(), seeds.begin() + long(trainCount))},
                                       {"mean_miou_ch", meanMiou}, {"worst_miou_ch", worstMiou}, {"mean_macc", meanMacc},
                                       {"worst_macc", worstMacc}, {"train_s", results.trainSeconds[method]},
                                       {"mean_predict_s", predict}, {"k", k}, {"preset", settings.preset}}
                            .dump()
                            .c_str());
  }
  // The targets, as measured (not asserted: quality lives in the figures).
  nlohmann::json targets{{"bench", "supervised_targets"}};
  auto has = [&](const char* m) { return results.scores.count(m) > 0; };
  if (has("dc3dcd+analyst+refine") && has("dc3dcd"))
    targets["refine_minus_oracle_miou_ch"] = results.mean("dc3dcd+analyst+refine") - results.mean("dc3dcd");
  for (const auto& [method, scores] : results.scores)
    if (method.rfind("dc3dcd+analyst+refine[", 0) == 0 && has("dc3dcd"))
      targets["refine_minus_oracle_miou_ch" + method.substr(21)] = results.mean(method) - results.mean("dc3dcd");
  if (has("sup-efskpconv")) targets["sup_efskpconv_miou_ch"] = results.mean("sup-efskpconv");
  if (has("rf") && has("kmeans")) targets["rf_minus_kmeans_miou_ch"] = results.mean("rf") - results.mean("kmeans");
  if (has("rf") && has("sup-efskpconv") && has("sup-siamkpconv"))
    targets["supervised_minus_rf_miou_ch"] =
        std::min(results.mean("sup-efskpconv"), results.mean("sup-siamkpconv")) - results.mean("rf");
  for (const char* dsm : {"dsm-siamese", "dsm-fc-ef"}) {
    if (has(dsm) && has("kmeans")) targets[std::string(dsm) + "_minus_kmeans_miou_ch"] = results.mean(dsm) - results.mean("kmeans");
    if (has(dsm) && has("sup-efskpconv"))
      targets["sup_efskpconv_minus_" + std::string(dsm) + "_miou_ch"] = results.mean("sup-efskpconv") - results.mean(dsm);
  }
  std::printf("%s\n", targets.dump().c_str());
}
