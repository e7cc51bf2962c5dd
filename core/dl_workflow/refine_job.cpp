#include "dl_workflow/refine_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "dl_workflow/dc3dcd_job.h"
#include "eval/eval_report.h"
#include "io/cloud_io.h"
#include "review/review_session.h"
#include "workflow/baseline_job.h"
#include "workflow/change_map_export.h"
#include "workflow/run_record.h"
#include "workflow/training_labels.h"

namespace dc3dcd {

namespace fs = std::filesystem;

namespace {

// Where the pair, the clusters and the model come from: the options, else the session, else the
// run record the clusters file carries (`predict` names its model and epochs; `run` writes
// model.dc3dcd beside clusters.las, or one folder up for a directory of tiles).
struct RefineInputs {
  std::string epoch1, epoch2, clusters, model, registration;
};

bool isMappingFile(const std::string& path) {
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  return j.is_object() && j.contains("mapping");
}

std::string existingBeside(const std::string& base, const std::string& path) {
  if (path.empty() || fs::exists(path)) return path;
  const fs::path beside = fs::path(base).parent_path() / path;
  return fs::exists(beside) ? beside.string() : path;
}

RefineInputs resolveInputs(const RefineOptions& o) {
  RefineInputs in;
  if (isSessionFile(o.mapping)) {
    const ReviewSession session = ReviewSession::load(o.mapping);
    in.epoch1 = locateSessionInput(o.mapping, session.inputs().epoch1);
    in.epoch2 = locateSessionInput(o.mapping, session.inputs().epoch2);
    in.clusters = locateSessionInput(o.mapping, session.inputs().clusters);
    in.registration = session.inputs().registration;
    if (!session.inputs().model.empty()) in.model = locateSessionInput(o.mapping, session.inputs().model);
  }
  else if (!isMappingFile(o.mapping))
    throwFileError(o.mapping, "neither a studio session nor a mapping JSON {\"schema\", \"mapping\"}");
  if (!o.clusters.empty()) in.clusters = o.clusters;
  if (in.clusters.empty())
    throw UsageError("refine: " + o.mapping + " is a mapping: give its clusters file (refine MAPPING.json CLUSTERS.las)");
  nlohmann::json record;
  if (!isValueColumnFile(in.clusters)) record = runRecordOf(readCloud(in.clusters));
  const nlohmann::json config = record.is_object() ? record.value("config", nlohmann::json::object()) : nlohmann::json::object();
  const std::string command = record.is_object() ? record.value("command", std::string()) : std::string();
  if (command == "predict") {
    if (in.epoch1.empty()) in.epoch1 = config.value("epoch1", std::string());
    if (in.epoch2.empty()) in.epoch2 = config.value("epoch2", std::string());
    if (in.model.empty()) in.model = existingBeside(in.clusters, config.value("model", std::string()));
  } else if (command == "train" && config.contains("inputs") && config["inputs"].size() == 1) {
    if (in.epoch1.empty()) in.epoch1 = config["inputs"][0].value("epoch1", std::string());
    if (in.epoch2.empty()) in.epoch2 = config["inputs"][0].value("epoch2", std::string());
  }
  if (command == "train" && in.model.empty())
    for (const fs::path& dir : {fs::path(in.clusters).parent_path(), fs::path(in.clusters).parent_path().parent_path()})
      if (in.model.empty() && fs::exists(dir / "model.dc3dcd")) in.model = (dir / "model.dc3dcd").string();
  if (!o.epoch1.empty()) in.epoch1 = o.epoch1;
  if (!o.epoch2.empty()) in.epoch2 = o.epoch2;
  if (!o.model.empty()) in.model = o.model;
  if (in.epoch1.empty() || in.epoch2.empty())
    throw UsageError("refine: the pair of " + in.clusters + " is unknown: give --epoch1 E1 --epoch2 E2");
  if (in.model.empty())
    throw RefineModelMissing("refine: give --model MODEL, the DC3DCD model that predicted " + in.clusters +
                     " (its run record names none)");
  return in;
}

void checkOptions(const RefineOptions& o) {
  if (!(o.holdout >= 0 && o.holdout <= 0.95)) throw UsageError("--holdout must be in [0, 0.95]");
  if (o.epochs < 1) throw UsageError("--epochs must be >= 1");
  if (!(o.filterConfidence >= 0 && o.filterConfidence <= 1)) throw UsageError("refine: the agreement filter's confidence must be in [0, 1]");
  if (!(o.priorCorrection >= -2 && o.priorCorrection <= 2)) throw UsageError("refine: the prior correction must be in [-2, 2]");
  if (!(o.learningRate >= 0 && o.learningRate <= 10)) throw UsageError("refine: the learning rate must be in [0, 10]");
  if (o.resume && o.modelOut.empty()) throw UsageError("--resume needs --save-model MODEL (where the checkpoint is)");
}

// Each class's row: the normalised mean of the prototypes of its points' clusters (clusters made
// by a split have no prototype of their own and are skipped), so that the classifier starts as
// the mapping: argmax_c f·W_c ≈ the class of argmax_k f·p_k.
std::vector<float> initialClassifier(const std::vector<float>& prototypes, int k, int dim, const PointLabels& labels,
                                     int classes) {
  std::vector<double> sum(std::size_t(classes) * std::size_t(dim), 0.0);
  for (std::size_t i = 0; i < labels.classIndex.size(); ++i) {
    const std::int32_t c = labels.classIndex[i], cl = labels.cluster[i];
    if (c < 0 || cl < 0 || cl >= k) continue;
    for (int d = 0; d < dim; ++d) sum[std::size_t(c) * dim + d] += prototypes[std::size_t(cl) * dim + d];
  }
  std::vector<float> w(sum.size(), 0.0f);
  for (int c = 0; c < classes; ++c) {
    double norm = 0;
    for (int d = 0; d < dim; ++d) norm += sum[std::size_t(c) * dim + d] * sum[std::size_t(c) * dim + d];
    norm = std::sqrt(norm);
    if (norm > 0)
      for (int d = 0; d < dim; ++d) w[std::size_t(c) * dim + d] = float(sum[std::size_t(c) * dim + d] / norm);
  }
  return w;
}

// Point weights (cluster_margin / its mean over the kept labelled points) and the hold-out: the
// `share` of labelled points with the smallest margins lose their label (ties: lowest index last).
std::vector<float> marginWeights(PointLabels& labels, double share, bool weigh, std::vector<std::uint8_t>& heldOut) {
  const std::size_t n = labels.classIndex.size();
  heldOut.assign(n, 0);
  std::vector<float> w(n, 1.0f);
  if (labels.margin.empty()) {
    if (share > 0) throw UsageError("--holdout needs the clusters file's cluster_margin (a dc3dcd predict output)");
    if (weigh) logWarning("refine: the clusters file has no cluster_margin; every named point weighs the same");
    return w;
  }
  auto marginOf = [&](std::size_t i) {
    const float m = labels.margin[i];
    return std::isfinite(m) && m > 0 ? m : 0.0f;
  };
  if (share > 0) {
    std::vector<std::size_t> labelled;
    for (std::size_t i = 0; i < n; ++i)
      if (labels.classIndex[i] >= 0) labelled.push_back(i);
    std::stable_sort(labelled.begin(), labelled.end(), [&](std::size_t a, std::size_t b) { return marginOf(a) < marginOf(b); });
    const std::size_t drop = std::size_t(std::floor(share * double(labelled.size())));
    for (std::size_t k = 0; k < drop; ++k) {
      heldOut[labelled[k]] = 1;
      labels.classIndex[labelled[k]] = -1;
    }
  }
  if (!weigh) return w;
  double sum = 0, count = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (labels.classIndex[i] >= 0) sum += marginOf(i), count += 1;
  const double mean = count > 0 ? sum / count : 0;
  if (!(mean > 0)) return w;  // no margin at all: uniform
  for (std::size_t i = 0; i < n; ++i) w[i] = float(marginOf(i) / mean);
  return w;
}

// Scores of per-point class codes against truth ids over the points with a code.
nlohmann::json scoreCodes(const std::vector<int>& code, const std::vector<std::int32_t>& truth, const ClassSchema& schema,
                          const std::vector<int>* onlyWhere = nullptr) {
  std::vector<std::int32_t> predicted, ids;
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (code[i] == kUnassigned || (onlyWhere && (*onlyWhere)[i] == kUnassigned)) continue;
    predicted.push_back(schema.indexOf(code[i]));
    ids.push_back(truth[i]);
  }
  if (predicted.empty()) return nlohmann::json::object();
  EvalOptions eo;
  eo.clusters = schema.size();
  eo.mapping = schema.ids;
  nlohmann::json j = evaluateClustering(predicted, ids, schema, eo).toJson();
  j["evaluated_points"] = predicted.size();
  return j;
}

}  // namespace

nlohmann::json compareWithMapping(const std::vector<int>& refined, const std::vector<int>& mapped,
                                  const std::vector<std::int32_t>& cluster, const ClassSchema& schema,
                                  const std::vector<std::uint8_t>& heldOut) {
  const std::size_t classes = std::size_t(schema.size());
  if (refined.size() != mapped.size() || cluster.size() != mapped.size() || (!heldOut.empty() && heldOut.size() != mapped.size()))
    throw Error("refine: per-point classes, mapping and clusters of different lengths");
  std::vector<std::vector<std::int64_t>> confusion(classes + 1, std::vector<std::int64_t>(classes, 0));
  std::map<std::int32_t, std::vector<std::int64_t>> perCluster;
  std::int64_t named = 0, agree = 0, held = 0, heldAgree = 0;
  for (std::size_t i = 0; i < refined.size(); ++i) {
    const int r = schema.indexOf(refined[i]);
    if (r < 0) continue;
    const int m = mapped[i] == kUnassigned ? int(classes) : schema.indexOf(mapped[i]);
    ++confusion[std::size_t(m)][std::size_t(r)];
    if (mapped[i] != kUnassigned) {
      ++named;
      agree += refined[i] == mapped[i];
      if (!heldOut.empty() && heldOut[i]) ++held, heldAgree += refined[i] == mapped[i];
    }
    if (cluster[i] >= 0) {
      std::vector<std::int64_t>& c = perCluster[cluster[i]];
      if (c.empty()) c.assign(classes, 0);
      ++c[std::size_t(r)];
    }
  }
  nlohmann::json perClass = nlohmann::json::array();
  for (std::size_t c = 0; c < classes; ++c) {
    std::int64_t inMapping = 0, inRefined = 0;
    for (std::size_t r = 0; r < classes; ++r) inMapping += confusion[c][r];
    for (std::size_t m = 0; m <= classes; ++m) inRefined += confusion[m][c];
    perClass.push_back({{"id", schema.ids[c]}, {"name", schema.names[c]}, {"mapping_points", inMapping},
                        {"refined_points", inRefined}});
  }
  // A cluster is split when a second class holds at least 10 % of its points.
  struct Split {
    std::int32_t id;
    std::int64_t points;
    nlohmann::json shares;
  };
  std::vector<Split> splits;
  for (const auto& [id, counts] : perCluster) {
    std::vector<std::int64_t> sorted = counts;
    std::sort(sorted.rbegin(), sorted.rend());
    std::int64_t total = 0;
    for (std::int64_t x : counts) total += x;
    if (classes < 2 || total == 0 || sorted[1] * 10 < total) continue;
    nlohmann::json shares = nlohmann::json::object();
    for (std::size_t c = 0; c < classes; ++c)
      if (counts[c]) shares[std::to_string(schema.ids[c])] = counts[c];
    splits.push_back({id, total, shares});
  }
  std::stable_sort(splits.begin(), splits.end(), [](const Split& a, const Split& b) { return a.points > b.points; });
  nlohmann::json listed = nlohmann::json::array();
  for (std::size_t k = 0; k < splits.size() && k < 50; ++k)
    listed.push_back({{"cluster", splits[k].id}, {"points", splits[k].points}, {"refined_points_by_class", splits[k].shares}});
  nlohmann::json j{{"named_points", named},
                   {"agreement", named ? double(agree) / double(named) : 0.0},
                   {"changed_points", named - agree},
                   {"classes", perClass},
                   {"confusion", {{"rows", "mapping (class order, then unnamed)"}, {"columns", "refined"}, {"counts", confusion}}},
                   {"clusters", perCluster.size()},
                   {"split_clusters", splits.size()},
                   {"largest_split_clusters", listed}};
  if (!heldOut.empty()) {
    j["held_out_points"] = held;
    j["held_out_agreement"] = held ? double(heldAgree) / double(held) : 0.0;
  }
  return j;
}

std::vector<float> namePriorShift(const std::vector<std::int32_t>& classIndex, int classes, double tau) {
  std::vector<double> count(std::size_t(classes), 0.0);
  double total = 0;
  for (std::int32_t c : classIndex)
    if (c >= 0 && c < classes) count[std::size_t(c)] += 1, total += 1;
  std::vector<float> shift(std::size_t(classes), 0.0f);
  if (total == 0) return shift;
  for (int c = 0; c < classes; ++c) shift[std::size_t(c)] = float(tau * std::log(std::max(count[std::size_t(c)] / total, 1e-4)));
  return shift;
}

void writeRefinedClusters(const std::string& path, PointCloud epoch2, const std::vector<std::int32_t>& clusters,
                          const std::vector<float>& margin) {
  if (clusters.size() != epoch2.size() || margin.size() != epoch2.size())
    throw Error("refine: " + path + ": clusters and margins for " + std::to_string(clusters.size()) + " and " +
                std::to_string(margin.size()) + " of " + std::to_string(epoch2.size()) + " epoch-2 points");
  addClusterChannel(epoch2, clusters);
  epoch2.add("cluster_margin", margin, "the refined network's mean log-probability margin (confidence)");
  writeCloud(epoch2, path);
}

RefineResult refineModel(const ChangeSegmentationModel& model, TrainingData& data, TrainingLabels labels,
                         const RefineOptions& o, const std::vector<std::int32_t>& truth, Progress& progress,
                         const std::function<void(const std::vector<EpochRecord>&)>& onEpoch) {
  checkOptions(o);
  if (model.config().network.head != HeadKind::Prototypes)
    throw Error("refine starts from the DC3DCD model that made the clusters, not from a supervised model");
  if (data.pairs.size() != 1 || labels.tiles.size() != 1 || labels.tiles[0].cluster.empty())
    throw Error("refine: one pair and the analyst's names over its clusters expected");
  const ClassSchema& schema = labels.schema;
  PointLabels& points = labels.tiles[0];
  RefineResult result;
  result.mappedCode.assign(points.classIndex.size(), kUnassigned);
  for (std::size_t i = 0; i < points.classIndex.size(); ++i)
    if (points.classIndex[i] >= 0) result.mappedCode[i] = schema.ids[std::size_t(points.classIndex[i])];
  int namedClasses = 0;
  for (std::int64_t n : labels.pointsPerClass()) namedClasses += n > 0;
  if (namedClasses < 2) logWarning("refine: the names use only one class; the refined map will have that class only");
  SubProgress training(progress, 0.0, 0.85), predicting(progress, 0.85, 1.0);

  std::vector<std::uint8_t> heldOut;
  const std::vector<float> rawWeight = marginWeights(points, o.holdout, o.marginWeights, heldOut);
  result.heldOut = heldOut;
  std::vector<float> dl0Weight;
  const DatasetTile& tile = data.dataset->tile(0);
  TrainerOptions to;
  to.config = withClassifierHead(model.config(), schema);
  to.config.training.epochs = o.epochs;
  if (o.learningRate > 0) to.config.training.learningRate = o.learningRate;
  to.seed = o.seed;
  to.classLabelsPerTile = {dl0ClassLabels(tile, points.classIndex, rawWeight, &dl0Weight)};
  if (o.marginWeights) to.pointWeightsPerTile = {dl0Weight};
  to.batchWorkers = o.batchWorkers;
  if (!o.modelOut.empty()) to.checkpointPath = o.modelOut + ".checkpoint";
  if (!truth.empty()) {
    to.truthPerTile = {truth};
    to.truthSchema = schema;
  }
  // With the agreement filter the run has two stages; the log the callers see is one.
  std::vector<EpochRecord> firstStage;
  to.onEpoch = [&](const std::vector<EpochRecord>& log) {
    std::vector<EpochRecord> all = firstStage;
    for (EpochRecord e : log) {
      e.epoch += int(firstStage.size());
      all.push_back(e);
    }
    if (!o.modelOut.empty()) {
      writeTextFileAtomically(o.modelOut + ".log.csv", epochLogCsv(all));
      writeTextFileAtomically(o.modelOut + ".log.jsonl", epochLogJsonLines(all));
    }
    if (onEpoch) onEpoch(all);
  };
  const int dim = model.config().network.headWidth, k = model.config().network.clusters;
  ChangeSegmentationModel initial =
      model.withClassifier(schema.size(), to.config.classes, initialClassifier(model.prototypes(), k, dim, points, schema.size()));
  auto t0 = std::chrono::steady_clock::now();
  const bool filtering = o.filterConfidence > 0 && o.epochs > 1;
  std::optional<DeepClusterTrainer> trainer;
  if (filtering) {
    // Stage 1: the first half of the epochs on every name.
    TrainerOptions first = to;
    first.config.training.epochs = o.epochs / 2;
    if (!o.modelOut.empty()) first.checkpointPath = o.modelOut + ".stage1.checkpoint";
    SubProgress stage1(training, 0.0, 0.5);
    DeepClusterTrainer t1(*data.dataset, first, &initial);
    firstStage = t1.train(o.resume, stage1).log;
    // Stage 2 on the names the network agrees with: a named point it gives another class with
    // at least filterConfidence loses its name (a mixed cluster's minority, named by the majority).
    const CloudPrediction p1 = predictTileDl0Clusters(t1.model(), *data.dataset, 0);
    std::vector<std::int32_t>& names = to.classLabelsPerTile[0];
    for (std::size_t v = 0; v < names.size(); ++v)
      if (names[v] >= 0 && p1.cluster[v] >= 0 && p1.cluster[v] != names[v] && p1.confidence[v] >= o.filterConfidence) {
        names[v] = -1;
        ++result.filteredPoints;
      }
    to.config.training.epochs = o.epochs - o.epochs / 2;
    to.seed = deriveSeed(o.seed, 2);
    initial = std::move(t1.model());
    training.report(0.5, "agreement filter: " + std::to_string(result.filteredPoints) + " dl0 points lose their name");
  }
  SubProgress stage2(training, filtering ? 0.5 : 0.0, 1.0);
  trainer.emplace(*data.dataset, to, &initial);
  // An interrupted stage 1 resumes above; stage 2 only when it had begun.
  const bool resumeStage2 = o.resume && (!filtering || fs::exists(to.checkpointPath));
  const TrainingResult trained = trainer->train(resumeStage2, stage2);
  result.log = firstStage;
  for (EpochRecord e : trained.log) {
    e.epoch += int(firstStage.size());
    result.log.push_back(e);
  }
  if (o.priorCorrection != 0) trainer->model().addToClassifierBias(namePriorShift(points.classIndex, schema.size(), o.priorCorrection));
  result.trainSeconds = secondsSince(t0);
  if (!o.modelOut.empty()) trainer->model().save(o.modelOut);

  t0 = std::chrono::steady_clock::now();
  const CloudPrediction dl0 = predictTileDl0Clusters(trainer->model(), *data.dataset, 0, 0, predicting);
  const RawPrediction p = toRawPoints(dl0, tile, data.pairs[0].epoch2());
  result.predictSeconds = secondsSince(t0);
  result.code.resize(p.cluster.size());
  for (std::size_t i = 0; i < p.cluster.size(); ++i) result.code[i] = schema.ids[std::size_t(p.cluster[i])];
  result.confidence = p.confidence;
  result.margin = p.margin;
  result.covered = p.covered;
  result.cluster = points.cluster;

  nlohmann::json comparison = compareWithMapping(result.code, result.mappedCode, points.cluster, schema, heldOut);
  result.agreement = comparison["agreement"].get<double>();
  comparison["labelled_points"] = labels.labelledPoints();  // the held-out ones have lost theirs
  comparison["epochs"] = result.log.size();
  if (filtering) comparison["agreement_filtered_dl0_points"] = result.filteredPoints;
  if (!truth.empty()) {
    comparison["mapping_evaluation"] = scoreCodes(result.mappedCode, truth, schema);
    comparison["refined_evaluation_on_named_points"] = scoreCodes(result.code, truth, schema, &result.mappedCode);
  }
  result.report = {{"refine", comparison}};
  return result;
}

RefineResult runRefineJob(const RefineOptions& o, Progress& progress,
                          const std::function<void(const std::vector<EpochRecord>&)>& onEpoch) {
  if (o.outPath.empty() && o.textPath.empty()) throw UsageError("refine: give -o FILE and/or --txt FILE");
  checkOptions(o);
  const RefineInputs in = resolveInputs(o);
  const ChangeSegmentationModel model = ChangeSegmentationModel::load(in.model);
  if (model.config().network.head != HeadKind::Prototypes)
    throwFileError(in.model, "refine starts from the DC3DCD model that made the clusters; this is a supervised model");
  PairPreparation preparation = o.preparation;
  if (!in.registration.empty() && !preparation.registerEpochs) {
    preparation.registerEpochs = true;
    preparation.registration.method = registrationMethodNamed(in.registration, o.mapping + ": inputs.registration");
  }
  SubProgress preparing(progress, 0.0, 0.1), refining(progress, 0.1, 0.95), writing(progress, 0.95, 1.0);
  const PairFiles files{in.epoch1, in.epoch2, fs::path(in.epoch2).stem().string()};
  TrainingData data = prepareTrainingData({files}, model.config(), {}, preparing, &preparation);
  LabelOptions lo;
  lo.labels = o.mapping;
  lo.clusters = in.clusters;
  TrainingLabels labels = readTrainingLabels(lo, data.files, {&data.pairs[0]});
  const ClassSchema schema = labels.schema;
  const std::vector<std::int32_t> truth = o.truth.empty() ? std::vector<std::int32_t>() : readTruthPerTile(data, o.truth)[0];
  const nlohmann::json config{{"mapping", o.mapping}, {"clusters", in.clusters}, {"model", in.model}, {"epoch1", in.epoch1},
                              {"epoch2", in.epoch2}, {"epochs", o.epochs}, {"holdout", o.holdout},
                              {"margin_weights", o.marginWeights}, {"labels", labels.record},
                              {"preparation", data.preparations[0]}, {"monitoring_truth", o.truth}};
  RefineResult result = refineModel(model, data, std::move(labels), o, truth, refining, onEpoch);
  result.model = in.model;
  const nlohmann::json record = makeRunRecord("refine", o.seed, config);
  if (!o.modelOut.empty()) {
    nlohmann::json r = record;
    nlohmann::json log = nlohmann::json::array();
    for (const EpochRecord& e : result.log) log.push_back(e.toJson());
    r["log"] = log;
    writeJsonFile(o.modelOut + ".json", r);
  }
  ChangeMapExportOptions x;
  x.lasPath = o.outPath;
  x.reportPath = o.reportPath;
  x.command = "refine";
  x.config = config;
  x.truth = truth;
  x.truthName = o.truth;
  result.reviewClusters = clustersOfClassMap(result.cluster, result.code);
  if (!o.reviewClustersPath.empty())
    writeRefinedClusters(o.reviewClustersPath, data.pairs[0].epoch2(), result.reviewClusters.clusterOfPoint, result.margin);
  PointCloud epoch2 = data.pairs[0].epoch2();
  epoch2.add("covered", result.covered, "1: in a prediction cylinder, 0: took the nearest covered point's class");
  const ChangeMapExportResult written =
      exportClassMap(std::move(epoch2), result.code, schema, {result.cluster, result.confidence}, x, result.report, writing);
  if (!o.textPath.empty()) writePerPointValues(o.textPath, std::vector<std::int32_t>(result.code.begin(), result.code.end()));
  result.report = written.report;
  return result;
}

}  // namespace dc3dcd
