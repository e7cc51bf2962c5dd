// dc3dcd baseline E1 E2 --k K: k-means on the hand-crafted features of epoch 2 (the paper's
// weakly supervised baseline), one cluster id per epoch-2 point; --method rf --labels LABELS: a
// random forest trained on labels, on the same features (the paper's RF baseline, --rf-features
// hand-crafted) or with the change context (the default), one class per point, on a pair or a
// directory of pairs.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "cli_support.h"
#include "common/engine_module.h"
#include "eval/binary_change.h"
#include "trained_baseline.h"
#include "workflow/baseline_job.h"
#include "workflow/change_map_export.h"
#include "workflow/forest_job.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void addFeatureOptions(CLI::App* cmd, FeatureOptions& o);

namespace {

std::string sizeSummary(const std::vector<std::int64_t>& sizes) {
  std::vector<std::int64_t> s = sizes;
  std::sort(s.begin(), s.end());
  const auto empty = std::count(s.begin(), s.end(), 0);
  char line[256];
  std::snprintf(line, sizeof line, "cluster sizes: min %lld, median %lld, max %lld, empty %lld of %zu",
                (long long)s.front(), (long long)s[s.size() / 2], (long long)s.back(), (long long)empty, s.size());
  return line;
}

}  // namespace

namespace {

// A baseline trained on labels (the forest, a DSM network): trained on the labelled points of the
// pair (or of every tile), then every epoch-2 point classified; the change map as apply-mapping
// writes it.
struct TrainedCommand {
  std::string method = "rf";
  LabelOptions labels;
  ForestOptions forest;
  DsmNetworkOptions dsm;
  std::string saveModel, report, truth, model;
};

void runTrainedBaseline(const std::vector<std::string>& inputs, const TrainedCommand& rf, const BaselineTrainer& train,
                        const std::string& out, const std::string& txt, bool json, const PairPreparation& preparation,
                        Progress& bar) {
  const std::vector<PairFiles> files = epochPairsFromArguments(inputs);
  const bool tiles = inputs.size() == 1;
  if (tiles && !rf.truth.empty()) throw UsageError("baseline: --truth is for one pair (score tiles with eval)");
  if (!tiles && out.empty() && txt.empty() && rf.saveModel.empty())
    throw UsageError("baseline: give -o FILE, --txt FILE and/or --save-model MODEL");
  for (const std::string& p : {out, txt})
    if (tiles && !p.empty() && std::filesystem::path(p).has_extension() && !std::filesystem::is_directory(p))
      throw UsageError("baseline: with a directory of pairs the outputs are directories, one file per tile; '" + p +
                       "' looks like a file");
  SubProgress loading(bar, 0.0, 0.2), training(bar, 0.2, 0.6), predicting(bar, 0.6, 1.0);
  std::vector<PreparedPair> prepared;
  std::vector<EpochPair*> pairs;
  for (std::size_t t = 0; t < files.size(); ++t) {
    SubProgress one(loading, double(t) / double(files.size()), double(t + 1) / double(files.size()));
    prepared.push_back(loadPreparedPair(files[t].epoch1, files[t].epoch2, preparation, one));
  }
  for (PreparedPair& p : prepared) pairs.push_back(&p.pair);
  TrainedBaseline trained = train(pairs, files, training);
  if (!rf.saveModel.empty() && !trained.save) throw UsageError("baseline --method " + rf.method + ": nothing to save (--save-model)");
  if (!rf.saveModel.empty()) trained.save(rf.saveModel);
  nlohmann::json summary = trained.summary;
  if (!json) std::printf("%s\n", trained.line.c_str());
  nlohmann::json perTile = nlohmann::json::array();
  for (std::size_t t = 0; t < files.size() && (!out.empty() || !txt.empty()); ++t) {
    SubProgress one(predicting, double(t) / double(files.size()), double(t + 1) / double(files.size()));
    SubProgress predict(one, 0.0, 0.8), write(one, 0.8, 1.0);
    const ClassMapPrediction p = trained.classify(*pairs[t], predict);
    ChangeMapExportOptions x;
    x.lasPath = tiles && !out.empty() ? tileOutputPath(out, files[t].name, ".las") : out;
    x.reportPath = tiles || rf.report.empty() ? "" : rf.report;
    x.command = "baseline";
    x.config = {{"method", rf.method}, {"epoch1", files[t].epoch1}, {"epoch2", files[t].epoch2},
                {"preparation", prepared[t].record}, {"training", summary}};
    if (!rf.truth.empty()) {
      x.truth = readPerPointValues(rf.truth);
      if (trained.truthSchema) x.truth = binaryIds(x.truth, *trained.truthSchema, rf.truth.c_str());
      x.truthName = rf.truth;
    }
    const ChangeMapExportResult r = exportClassMap(std::move(pairs[t]->epoch2()), p.code, trained.schema,
                                                   {{}, p.confidence}, x, {}, write);
    const std::string text = tiles && !txt.empty() ? tileOutputPath(txt, files[t].name, ".txt") : txt;
    if (!text.empty()) writePerPointValues(text, std::vector<std::int32_t>(p.code.begin(), p.code.end()));
    perTile.push_back({{"tile", files[t].name}, {"points", p.code.size()}, {"report", r.report}});
    if (json) continue;
    std::printf("%s: %zu epoch-2 points classified\n", files[t].name.c_str(), p.code.size());
    for (int c = 0; c < trained.schema.size(); ++c)
      std::printf("  %-20s %10lld points\n", trained.schema.names[std::size_t(c)].c_str(),
                  (long long)r.pointsPerClass[std::size_t(c)]);
    if (r.report.contains("evaluation") && r.report["evaluation"].contains("mIoU_ch")) {
      const nlohmann::json& e = r.report["evaluation"];
      if (trained.truthSchema)  // binary: the paper's three scores
        std::printf("against %s: %s\n", rf.truth.c_str(),
                    binaryScoresLine({{"mAcc", e["mAcc"]}, {"IoU_unchanged", e["classes"][0]["iou"]},
                                      {"IoU_changed", e["classes"][1]["iou"]}}).c_str());
      else
        std::printf("against %s: mIoU_ch %.2f%%, mAcc %.2f%%\n", rf.truth.c_str(), 100 * e["mIoU_ch"].get<double>(),
                    100 * e["mAcc"].get<double>());
    }
    for (const std::string& f : {x.lasPath, text, x.reportPath})
      if (!f.empty()) std::printf("wrote %s\n", f.c_str());
  }
  if (!rf.saveModel.empty() && !json) std::printf("wrote %s\n", rf.saveModel.c_str());
  if (json) {
    summary["tiles"] = perTile;
    std::printf("%s\n", summary.dump().c_str());
  }
}

// The random forest (baseline/random_forest.h) as a trained baseline.
BaselineTrainer forestTrainer(const TrainedCommand& rf, const FeatureOptions& features) {
  return [&rf, &features](const std::vector<EpochPair*>& pairs, const std::vector<PairFiles>& files, Progress& progress) {
    auto trained = std::make_shared<ForestTrainResult>(trainForestBaseline(pairs, files, rf.labels, rf.forest, features, progress));
    TrainedBaseline b;
    b.schema = trained->model.schema;
    b.summary = {{"method", "rf"}, {"library", RandomForest::library()}, {"labels", trained->labels.record},
                 {"forest", rf.forest.toJson()}, {"training_rows", trained->model.forest.trainingRows()},
                 {"feature_seconds", trained->featureSeconds}, {"train_seconds", trained->trainSeconds}};
    char line[512];
    std::snprintf(line, sizeof line, "random forest (%s): %d trees on the %s features of %lld of the %s",
                  RandomForest::library().c_str(), rf.forest.trees, rf.forest.changeContext ? "hand-crafted+change" : "hand-crafted",
                  (long long)trained->model.forest.trainingRows(), trained->labels.source.c_str());
    b.line = line;
    b.classify = [trained](EpochPair& pair, Progress& p) {
      ForestPrediction f = predictForest(trained->model, pair, p);
      return ClassMapPrediction{std::move(f.code), std::move(f.confidence)};
    };
    b.save = [trained](const std::string& path) { trained->model.save(path); };
    return b;
  };
}

// An entry of the network module (LibTorch is loaded only now); `what` names the method.
template <class Entry>
Entry networkEntry(const char* symbol, const std::string& what) {
  const EngineModule network =
      openEngineModule("dc3dcd-network.so", symbol, what + " needs LibTorch, and this build has no network support");
  if (!network.entry) throw Error(network.why);
  return reinterpret_cast<Entry>(network.entry);
}

// DCVA on a DC3DCD model's features.
BaselineTrainer dcvaTrainer(const TrainedCommand& c) {
  BaselineTrainer t;
  networkEntry<DcvaEntry>(kDcvaEntry, "DCVA")(c.model, ClassSchema::load(c.labels.schema), &t);
  return t;
}

// A DSM network's trainer.
BaselineTrainer dsmTrainer(const TrainedCommand& c) {
  BaselineTrainer t;
  networkEntry<DsmTrainerEntry>(kDsmTrainerEntry, "the DSM networks")(c.dsm, c.labels, &t);
  return t;
}

}  // namespace

void registerBaseline(CLI::App& app) {
  auto* cmd = app.add_subcommand("baseline",
                                 "The seed paper's baselines: k-means on the hand-crafted features of epoch 2 (a cluster_id per "
                                 "point), or a random forest on them (and by default the change context) trained on labels (a change_class per point)");
  struct Opts {
    std::vector<std::string> inputs;
    std::string out, txt, init = "random", method = "kmeans", rfFeatures = "hand-crafted+change";
    BaselineOptions baseline;
    TrainedCommand rf;
    bool json = false;
    PairPreparationOptions prep;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("inputs", o->inputs, "Epoch 1 and epoch 2 (f0..f9 reused if present); rf, dsm-*: or a directory of pairs")
      ->required()->expected(1, 2)->check(CLI::ExistingPath);
  cmd->add_option("-o,--out", o->out, "Copy of epoch 2 with cluster_id (rf, dsm-*: change_class, change_confidence) and f0..f9: .las .ply .txt");
  cmd->add_option("--txt", o->txt, "cluster_id (rf, dsm-*: change_class), one per line in epoch-2 file order");
  cmd->add_option("--method", o->method,
                  "kmeans (clusters to name); trained on --labels: rf (a random forest on the features), dsm-siamese "
                  "(FC-Siam-conc) or dsm-fc-ef (FC-EF) on the epochs' DSMs; dcva: binary change by deep change vector "
                  "analysis on the features of --model")
      ->check(CLI::IsMember({"kmeans", "rf", "dsm-siamese", "dsm-fc-ef", "dcva"}))->capture_default_str();
  cmd->add_option("--model", o->rf.model, "dcva: the DC3DCD model whose features are compared")->check(CLI::ExistingFile);
  cmd->add_option("--k", o->baseline.k, "Number of clusters (the paper: 1000)")->capture_default_str()->check(CLI::Range(1, 65534));
  cmd->add_option("--dl0", o->baseline.dl0, "Cluster the points of this voxel grid, m (0: raw points)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_flag("--standardize", o->baseline.standardize, "z-score each feature before clustering");
  cmd->add_option("--iterations", o->baseline.kmeans.iterations, "Lloyd iterations")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--init", o->init, "Seeding: random (faiss, the reference) or kmeans++")
      ->check(CLI::IsMember({"random", "kmeans++"}))->capture_default_str();
  cmd->add_option("--seed", o->baseline.seed, "Random seed")->capture_default_str();
  cmd->add_option("--labels", o->rf.labels.labels,
                  "rf, dsm-*: the training labels: a labels file, a directory of per-tile labels, an epoch-2 attribute "
                  "(label_ch), a studio session, or a mapping JSON with --clusters");
  cmd->add_option("--clusters", o->rf.labels.clusters, "rf, dsm-*: with --labels MAPPING.json, its clusters file")->check(CLI::ExistingFile);
  cmd->add_option("--classes", o->rf.labels.schema, "rf, dsm-*: class schema of the labels: urb3dcd, ahn or a JSON file")
      ->capture_default_str();
  cmd->add_option("--save-model", o->rf.saveModel, "rf, dsm-*: keep the forest or network (apply it with dc3dcd predict MODEL E1 E2)");
  cmd->add_option("--trees", o->rf.forest.trees, "rf: trees")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--max-depth", o->rf.forest.maxDepth, "rf: depth of a tree")->capture_default_str()->check(CLI::Range(1, 1000));
  cmd->add_option("--min-leaf", o->rf.forest.minSamplesLeaf, "rf: fewest points a node is split from")
      ->capture_default_str()->check(CLI::Range(1, 1000000));
  cmd->add_option("--max-samples", o->rf.forest.maxSamples, "rf: training points, drawn class-balanced")
      ->capture_default_str()->check(CLI::Range(std::int64_t(1), std::int64_t(1) << 40));
  cmd->add_option("--vote-radius", o->rf.forest.voteRadius,
                  "rf: a point's class is the trees' vote over the epoch-2 points within this radius, m (0: its own "
                  "vote alone); kept in the saved forest")
      ->capture_default_str()->check(CLI::Range(0.0f, 100.0f));
  cmd->add_option("--prior-weight", o->rf.forest.priorWeight,
                  "rf: each class's votes times its share of the training labels to this power (0: every class as "
                  "likely, rare changes found most; 1: the labels' own shares, fewest false alarms); kept in the saved forest")
      ->capture_default_str()->check(CLI::Range(0.0, 4.0));
  cmd->add_option("--rf-features", o->rfFeatures,
                  "rf: the forest's inputs: hand-crafted (the paper's RF: the 10 features of epoch 2) or "
                  "hand-crafted+change (with epoch 1 above and below each point, its cloud-to-cloud distance, epoch 1's "
                  "height there and epoch 2's own top within 3 m); kept in the saved forest")
      ->check(CLI::IsMember({"hand-crafted", "hand-crafted+change"}))->capture_default_str();
  cmd->add_option("--context-radius", o->rf.forest.contextRadius,
                  "rf: radius of the change context's vertical cylinder (epoch 1 above and below), m")
      ->capture_default_str()->check(CLI::Range(0.05f, 100.0f));
  cmd->add_option("--resolution", o->rf.dsm.resolution, "dsm-*: DSM cell size, m")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--steps", o->rf.dsm.steps, "dsm-*: training steps")->capture_default_str()->check(CLI::Range(1, 1000000));
  cmd->add_option("--batch", o->rf.dsm.batch, "dsm-*: tiles per step")->capture_default_str()->check(CLI::Range(1, 1024));
  cmd->add_option("--tile", o->rf.dsm.tile, "dsm-*: training tile, pixels")->capture_default_str()->check(CLI::Range(16, 4096));
  cmd->add_option("--report", o->rf.report, "rf: the change map's report JSON (per-class points, areas; scores with --truth)");
  cmd->add_option("--truth", o->rf.truth, "rf: ground truth of epoch 2 for the report's scores (never trained on)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", o->json, "Print the run summary as JSON");
  addFeatureOptions(cmd, o->baseline.features);
  addPairPreparationOptions(cmd, o->prep);
  cmd->callback([o, cmd] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("baseline");
      if (o->method == "dcva") {
        if (o->rf.model.empty()) throw UsageError("baseline --method dcva: give --model MODEL (a DC3DCD model)");
        if (!o->rf.labels.labels.empty()) throw UsageError("baseline --method dcva: unsupervised, no --labels");
        if (o->inputs.size() != 2) throw UsageError("baseline --method dcva: one pair (E1 E2)");
        o->rf.method = o->method;
        return runTrainedBaseline(o->inputs, o->rf, dcvaTrainer(o->rf), o->out, o->txt, o->json, resolvePairPreparation(o->prep), bar);
      }
      if (cmd->count("--model")) throw UsageError("baseline: --model is for --method dcva");
      if (o->method != "kmeans") {
        if (o->rf.labels.labels.empty())
          throw UsageError("baseline --method " + o->method + ": give --labels LABELS (what it learns)");
        o->rf.method = o->method;
        o->rf.forest.seed = o->rf.dsm.seed = o->baseline.seed;
        o->rf.forest.changeContext = o->rfFeatures == "hand-crafted+change";
        o->rf.dsm.architecture = o->method == "dsm-siamese" ? DsmArchitecture::Siamese : DsmArchitecture::EarlyFusion;
        return runTrainedBaseline(o->inputs, o->rf, o->method == "rf" ? forestTrainer(o->rf, o->baseline.features) : dsmTrainer(o->rf),
                                  o->out, o->txt, o->json, resolvePairPreparation(o->prep), bar);
      }
      for (const char* rfOnly : {"--labels", "--clusters", "--save-model", "--trees", "--vote-radius", "--prior-weight", "--rf-features", "--context-radius", "--report", "--truth", "--steps", "--tile"})
        if (cmd->count(rfOnly)) throw UsageError(std::string("baseline: ") + rfOnly + " is for a method trained on --labels");
      if (o->inputs.size() != 2) throw UsageError("baseline: k-means takes one pair (E1 E2)");
      if (o->out.empty() && o->txt.empty()) throw UsageError("baseline: give -o FILE and/or --txt FILE");
      o->baseline.kmeans.init = o->init == "random" ? KMeansInit::Random : KMeansInit::PlusPlus;
      PreparedPair prepared = loadPreparedPair(o->inputs[0], o->inputs[1], resolvePairPreparation(o->prep), bar);
      EpochPair& pair = prepared.pair;
      const BaselineResult r = runKMeansBaseline(pair, o->baseline, bar);
      nlohmann::json config = r.config;
      config["preparation"] = prepared.record;
      const nlohmann::json record = makeRunRecord("baseline", o->baseline.seed, config);
      attachRunRecord(pair.epoch2(), record);
      writeEpochResult(pair.epoch2(), r.clusterOfPoint, {o->out, o->txt}, bar);
      nlohmann::json summary = record;
      summary["points"] = r.clusterOfPoint.size();
      summary["clustered_points"] = r.clusteredPoints;
      summary["feature_seconds"] = r.featureSeconds;
      summary["cluster_seconds"] = r.clusterSeconds;
      summary["cluster_sizes"] = r.clusterSizes;
      if (o->json) {
        std::printf("%s\n", summary.dump().c_str());
      } else {
        std::printf("k-means baseline: %zu epoch-2 points, %zu clustered (dl0 %.2f m), K = %d, seed %llu\n",
                    r.clusterOfPoint.size(), r.clusteredPoints, o->baseline.dl0, o->baseline.k,
                    (unsigned long long)o->baseline.seed);
        std::printf("%s\nfeatures %.2f s, k-means %.2f s\n", sizeSummary(r.clusterSizes).c_str(),
                    r.featureSeconds, r.clusterSeconds);
      }
    });
  });
}

}  // namespace dc3dcd::cli
