// End-to-end: learning from labels and from the analyst's names through the command line —
// train --supervised (an attribute, a labels file) then predict a class per point, --resume;
// baseline --method rf with --save-model (the change context or the 10 features alone; an older
// forest), then predict with the forest; refine from a mapping
// JSON and from a studio session (the model and the pair found from the clusters' run record),
// with --holdout and --truth, the agreement filter, the prior correction and the refined map's
// review clusters (their margins let a second refine hold out); one-line errors for bad labels, options and models.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "baselines/random_forest.h"
#include "cli_runner.h"
#include "cloud/epoch_pair.h"
#include "nn/change_segmentation_model.h"
#include "dl_workflow/refine_job.h"
#include "io/cloud_io.h"
#include "review/cluster_statistics.h"
#include "review/review_session.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

std::string simDir() { return simulatedPairDir(2, 60); }
std::string pairOf(const std::string& d) { return d + "/epoch1.las " + d + "/epoch2.las"; }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) if (!l.empty()) out.push_back(l);
  return out;
}

std::vector<int> ints(const std::string& path) {
  std::vector<int> v;
  for (const std::string& l : lines(slurp(path))) v.push_back(std::stoi(l));
  return v;
}

// `dc3dcd run` with the tiny preset on the pair, once: clusters.las, clusters.txt, model.dc3dcd.
std::string dc3dcdRun() {
  static const std::string dir = [] {
    const std::string d = simDir(), t = tempDir() + "/run";
    const CliResult r = runCli("--quiet run " + pairOf(d) + " --preset " + tinyPresetFile() + " --seed 2 -o " + t +
                               " --txt " + t + "/clusters.txt");
    if (r.code != 0) recordFailure(__FILE__, __LINE__, "run failed: " + r.err);
    return t;
  }();
  return dir;
}

// A copy of the forest file `from` with its JSON header edited (the file: magic, version, the
// header's length as 8 bytes, the header, the trees).
void editForestHeader(const std::string& from, const std::string& to, void (*edit)(nlohmann::json&)) {
  const std::string bytes = slurp(from);
  const std::size_t at = bytes.find('{');
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + at - sizeof length, sizeof length);
  nlohmann::json header = nlohmann::json::parse(bytes.substr(at, length));
  edit(header);
  const std::string text = header.dump();
  const std::uint64_t newLength = text.size();
  std::string out = bytes.substr(0, at - sizeof length);
  out.append(reinterpret_cast<const char*>(&newLength), sizeof newLength);
  out += text + bytes.substr(at + length);
  std::ofstream(to, std::ios::binary) << out;
}

// The majority class of every cluster, but the smallest cluster left unnamed.
std::map<int, int> majorityMapping(const std::vector<int>& clusters, const std::vector<int>& truth, int* unnamed) {
  std::map<int, std::map<int, int>> votes;
  for (std::size_t i = 0; i < clusters.size(); ++i) ++votes[clusters[i]][truth[i]];
  std::map<int, int> mapping;
  int smallest = -1, smallestSize = 1 << 30;
  for (const auto& [c, v] : votes) {
    int best = -1, n = 0, size = 0;
    for (const auto& [cls, k] : v) {
      size += k;
      if (k > n) best = cls, n = k;
    }
    mapping[c] = best;
    if (size < smallestSize) smallest = c, smallestSize = size;
  }
  mapping.erase(smallest);
  *unnamed = smallest;
  return mapping;
}

// A mapping JSON {"schema": "urb3dcd", "mapping": {cluster: class}}.
template <class Map>
void writeMapping(const std::string& path, const Map& mapping) {
  nlohmann::json m{{"schema", "urb3dcd"}, {"mapping", nlohmann::json::object()}};
  for (const auto& [c, cls] : mapping) m["mapping"][std::to_string(c)] = cls;
  std::ofstream(path) << m.dump();
}
}  // namespace

TEST_CASE("train --supervised label_ch, then predict: a class and a confidence per point; --resume") {
  const std::string d = simDir(), t = tempDir(), m = t + "/sup.dc3dcd";
  const CliResult tr = runCli("--quiet train " + pairOf(d) + " --supervised label_ch --preset " + tinyPresetFile() +
                              " --seed 3 --truth label_ch -o " + m);
  REQUIRE(tr.code == 0);
  CHECK(tr.out.find("supervised by label_ch") != std::string::npos);
  CHECK(tr.out.find("7 classes of urb3dcd") != std::string::npos);
  const std::vector<std::string> csv = lines(slurp(m + ".log.csv"));
  REQUIRE(csv.size() == 3);
  CHECK(csv[0].find("train_accuracy") != std::string::npos);
  const nlohmann::json record = nlohmann::json::parse(slurp(m + ".json"));
  CHECK_EQ(record["config"]["objective"].get<std::string>(), std::string("supervised"));
  CHECK_EQ(record["config"]["supervised"]["kind"].get<std::string>(), std::string("attribute"));
  CHECK(record["log"][1]["train_accuracy"].is_number());
  CHECK(record["log"][1]["miou_ch"].is_number());  // monitoring with --truth: the predicted classes scored

  const CliResult pr = runCli("--quiet predict " + m + " " + pairOf(d) + " -o " + t + "/sup.las --txt " + t +
                              "/sup.txt --stats " + t + "/sup.json");
  REQUIRE(pr.code == 0);
  CHECK(pr.out.find("classified") != std::string::npos);
  const std::vector<int> codes = ints(t + "/sup.txt");
  CHECK_EQ(codes.size(), lines(slurp(d + "/truth_epoch2.txt")).size());
  for (int c : codes) CHECK(c >= 0 && c <= 6);
  const CliResult info = runCli("info " + t + "/sup.las");
  for (const char* name : {"change_class", "change_confidence", "covered"}) CHECK(info.out.find(name) != std::string::npos);
  CHECK(info.out.find("cluster_id") == std::string::npos);
  const nlohmann::json report = nlohmann::json::parse(slurp(t + "/sup.json"));
  CHECK_EQ(report["classes"].size(), std::size_t(7));
  const PointCloud map = readCloud(t + "/sup.las");
  const std::vector<std::int32_t> written = integerValues(map, "change_class");
  CHECK(std::vector<int>(written.begin(), written.end()) == codes);
  for (std::size_t i = 0; i < map.size(); i += 97) {
    const double c = map.find("change_confidence")->value(i);
    CHECK(!(c < 0) && !(c > 1));
  }

  // --resume to 3 epochs; other labels are refused. (The checkpoint keeps what training sees, the
  // labels of the dl0 voxels: one point in five relabelled changes many of them.)
  REQUIRE(runCli("--quiet train " + pairOf(d) + " --supervised label_ch --preset " + tinyPresetFile() +
                 " --seed 3 --epochs 3 --resume -o " + m).code == 0);
  CHECK_EQ(lines(slurp(m + ".log.csv")).size(), std::size_t(4));
  std::vector<std::int32_t> other = readPerPointValues(d + "/truth_epoch2.txt");
  for (std::size_t i = 0; i < other.size(); i += 5) other[i] = other[i] == 1 ? 2 : 1;
  writePerPointValues(t + "/other.txt", other);
  const CliResult refused = runCli("--quiet train " + pairOf(d) + " --supervised " + t + "/other.txt --preset " +
                                   tinyPresetFile() + " --seed 3 --epochs 4 --resume -o " + m);
  CHECK_EQ(refused.code, 1);
  CHECK_EQ(refused.errLines(), 1);
  CHECK(refused.err.find("other labels") != std::string::npos);
}

TEST_CASE("train --supervised: the preset's training.supervisedEpochs unless --epochs and its data.supervisedAugmentMinKeep; "
          "DC3DCD keeps training.epochs and data.augmentMinKeep") {
  const std::string d = simDir(), t = tempDir(), preset = t + "/tiny_sup.json";
  nlohmann::json p = nlohmann::json::parse(slurp(tinyPresetFile()));
  p["training"]["epochs"] = 1;
  p["training"]["supervisedEpochs"] = 2;
  p["data"]["augmentMinKeep"] = 1.0;
  p["data"]["supervisedAugmentMinKeep"] = 0.5;
  std::ofstream(preset) << p.dump();
  // Epochs used: in the log (one line per epoch), the record's configuration and the model's.
  auto trainedEpochs = [&](const std::string& options, const std::string& model) {
    const CliResult r = runCli("--quiet train " + pairOf(d) + " --preset " + preset + " --seed 3 " + options + " -o " + model);
    REQUIRE(r.code == 0);
    const nlohmann::json record = nlohmann::json::parse(slurp(model + ".json"));
    CHECK_EQ(record["log"].size(), lines(slurp(model + ".log.csv")).size() - 1);
    CHECK_EQ(nlohmann::json::parse(ChangeSegmentationModel::load(model).config().toJson())["training"]["epochs"],
             record["config"]["training"]["epochs"]);
    CHECK(r.out.find(std::to_string(record["log"].size()) + " epochs") != std::string::npos);
    return record["config"]["training"]["epochs"].get<int>();
  };
  CHECK_EQ(trainedEpochs("--supervised label_ch", t + "/sup.dc3dcd"), 2);
  CHECK_EQ(trainedEpochs("--supervised label_ch --epochs 3", t + "/sup3.dc3dcd"), 3);
  CHECK_EQ(trainedEpochs("", t + "/dc3dcd.dc3dcd"), 1);
  // The density augmentation each trained with, and the thinned training differs from none.
  const auto keep = [](const std::string& model) { return ChangeSegmentationModel::load(model).config().data.augmentMinKeep; };
  CHECK_EQ(keep(t + "/sup.dc3dcd"), 0.5f);
  CHECK_EQ(keep(t + "/dc3dcd.dc3dcd"), 1.0f);
  p["data"]["supervisedAugmentMinKeep"] = 0.0;  // 0: augmentMinKeep's
  std::ofstream(preset) << p.dump();
  CHECK_EQ(trainedEpochs("--supervised label_ch", t + "/sup_none.dc3dcd"), 2);
  CHECK_EQ(keep(t + "/sup_none.dc3dcd"), 1.0f);
  CHECK(slurp(t + "/sup_none.dc3dcd.log.csv") != slurp(t + "/sup.dc3dcd.log.csv"));
}

TEST_CASE("baseline --method rf: trained on labels, saved, and predict applies the forest to the pair") {
  const std::string d = simDir(), t = tempDir();
  if (std::string why; !RandomForest::available(&why)) {
    const CliResult r = runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch -o " + t + "/rf.las");
    CHECK_EQ(r.code, 1);
    CHECK(r.err.find("OpenCV") != std::string::npos);
    return;
  }
  const CliResult r = runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch --trees 20 --save-model " +
                             t + "/rf.model -o " + t + "/rf.las --txt " + t + "/rf.txt --report " + t + "/rf.json --truth " +
                             d + "/truth_epoch2.txt");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("RTrees") != std::string::npos);
  CHECK(r.out.find("mIoU_ch") != std::string::npos);
  const nlohmann::json report = nlohmann::json::parse(slurp(t + "/rf.json"));
  // Trained and scored on the same points: the forest fits them well.
  CHECK(report["evaluation"]["OA"].get<double>() > 0.8);
  const CliResult p = runCli("--quiet predict " + t + "/rf.model " + pairOf(d) + " -o " + t + "/rf2.las --txt " + t + "/rf2.txt");
  REQUIRE(p.code == 0);
  CHECK(ints(t + "/rf2.txt") == ints(t + "/rf.txt"));
  CHECK(runCli("info " + t + "/rf2.las").out.find("change_confidence") != std::string::npos);
  // The paper's RF on the 10 hand-crafted features alone: another forest, kept as such.
  const CliResult h = runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch --trees 20 --rf-features "
                             "hand-crafted --save-model " + t + "/rf10.model --txt " + t + "/rf10.txt");
  REQUIRE(h.code == 0);
  CHECK(ints(t + "/rf10.txt") != ints(t + "/rf.txt"));
  REQUIRE(runCli("--quiet predict " + t + "/rf10.model " + pairOf(d) + " --txt " + t + "/rf10b.txt").code == 0);
  CHECK(ints(t + "/rf10b.txt") == ints(t + "/rf10.txt"));
  // A forest saved before the change context existed (no forest.inputs) predicts as before.
  editForestHeader(t + "/rf10.model", t + "/old.model", [](nlohmann::json& j) {
    j["forest"].erase("inputs");
    j["forest"].erase("context_radius_m");
  });
  REQUIRE(runCli("--quiet predict " + t + "/old.model " + pairOf(d) + " --txt " + t + "/old.txt").code == 0);
  CHECK(ints(t + "/old.txt") == ints(t + "/rf10.txt"));
  // A forest saved before the own epoch's top (no forest.context_own_top_m) reads the local
  // stability in its place, as it was grown on: other inputs here, so other classes.
  editForestHeader(t + "/rf.model", t + "/stability.model", [](nlohmann::json& j) { j["forest"].erase("context_own_top_m"); });
  REQUIRE(runCli("--quiet predict " + t + "/stability.model " + pairOf(d) + " --txt " + t + "/stability.txt").code == 0);
  CHECK(ints(t + "/stability.txt") != ints(t + "/rf.txt"));
  editForestHeader(t + "/rf.model", t + "/negative.model", [](nlohmann::json& j) { j["forest"]["context_own_top_m"] = -3; });
  const CliResult negative = runCli("--quiet predict " + t + "/negative.model " + pairOf(d) + " --txt " + t + "/x.txt");
  CHECK_EQ(negative.code, 1);
  CHECK(negative.err.find("negative.model: corrupt random-forest header (forest.context_own_top_m)") != std::string::npos);
  // A header that claims the change context for a forest of 10 inputs is refused, naming the file.
  editForestHeader(t + "/rf10.model", t + "/lying.model", [](nlohmann::json& j) {
    j["forest"]["inputs"] = "hand-crafted+change";
  });
  const CliResult lying = runCli("--quiet predict " + t + "/lying.model " + pairOf(d) + " --txt " + t + "/x.txt");
  CHECK_EQ(lying.code, 1);
  CHECK_EQ(lying.errLines(), 1);
  CHECK(lying.err.find("lying.model") != std::string::npos);
  // A truncated forest is one clear error.
  fs::copy_file(t + "/rf.model", t + "/cut.model");
  fs::resize_file(t + "/cut.model", fs::file_size(t + "/cut.model") / 2);
  const CliResult cut = runCli("--quiet predict " + t + "/cut.model " + pairOf(d) + " --txt " + t + "/x.txt");
  CHECK_EQ(cut.code, 1);
  CHECK_EQ(cut.errLines(), 1);
  CHECK(cut.err.find("cut.model") != std::string::npos);
}

TEST_CASE("refine MAPPING CLUSTERS: a class per point, unnamed clusters left out, the report compares") {
  const std::string d = simDir(), run = dc3dcdRun(), t = tempDir();
  const std::vector<int> clusters = ints(run + "/clusters.txt"), truth = ints(d + "/truth_epoch2.txt");
  int unnamed = -1;
  const std::map<int, int> mapping = majorityMapping(clusters, truth, &unnamed);
  writeMapping(t + "/mapping.json", mapping);
  std::int64_t named = 0;
  for (int c : clusters) named += c != unnamed;

  const CliResult r = runCli("--quiet refine " + t + "/mapping.json " + run + "/clusters.las --epochs 2 -o " + t +
                             "/refined.las --txt " + t + "/refined.txt --report " + t + "/report.json --truth label_ch");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("keep the mapping's class") != std::string::npos);
  CHECK(r.out.find("mIoU_ch refined") != std::string::npos);
  const std::vector<int> codes = ints(t + "/refined.txt");
  REQUIRE(codes.size() == clusters.size());
  for (int c : codes) CHECK(c >= 0 && c <= 6);
  const nlohmann::json report = nlohmann::json::parse(slurp(t + "/report.json"));
  const nlohmann::json& c = report["refine"];
  CHECK_EQ(c["named_points"].get<std::int64_t>(), named);
  std::int64_t agree = 0;
  for (std::size_t i = 0; i < codes.size(); ++i)
    if (clusters[i] != unnamed) agree += codes[i] == mapping.at(clusters[i]);
  CHECK_NEAR(c["agreement"].get<double>(), double(agree) / double(named), 1e-12);
  CHECK(c["mapping_evaluation"].contains("mIoU_ch"));
  CHECK(report["evaluation"].contains("mIoU_ch"));
  CHECK_EQ(report["run"]["command"].get<std::string>(), std::string("refine"));
  const CliResult info = runCli("info " + t + "/refined.las");
  for (const char* name : {"change_class", "change_confidence", "cluster_id"}) CHECK(info.out.find(name) != std::string::npos);

  // --holdout: the least confident share of the named points is left out of training.
  const CliResult h = runCli("--quiet refine " + t + "/mapping.json " + run + "/clusters.las --epochs 1 --holdout 0.3 --txt " +
                             t + "/held.txt --report " + t + "/held.json --save-model " + t + "/refined.dc3dcd");
  REQUIRE(h.code == 0);
  const nlohmann::json held = nlohmann::json::parse(slurp(t + "/held.json"))["refine"];
  CHECK_NEAR(double(held["held_out_points"].get<std::int64_t>()), 0.3 * double(named), 1.0);
  CHECK(fs::exists(t + "/refined.dc3dcd"));
  // The refined model is a supervised model: predict gives classes; refine refuses to start from it.
  REQUIRE(runCli("--quiet predict " + t + "/refined.dc3dcd " + pairOf(d) + " --txt " + t + "/again.txt").code == 0);
  CHECK(ints(t + "/again.txt") == ints(t + "/held.txt"));
  const CliResult wrong = runCli("--quiet refine " + t + "/mapping.json " + run + "/clusters.las --model " + t +
                                 "/refined.dc3dcd --txt " + t + "/w.txt");
  CHECK_EQ(wrong.code, 1);
  CHECK_EQ(wrong.errLines(), 1);
  CHECK(wrong.err.find("supervised model") != std::string::npos);

  // The same names train a supervised network from scratch (train --supervised MAPPING --clusters):
  // the unnamed cluster's points have no label, so the record counts only the named ones.
  const std::string sup = t + "/from_mapping.dc3dcd";
  REQUIRE(runCli("--quiet train " + pairOf(d) + " --supervised " + t + "/mapping.json --clusters " + run +
                 "/clusters.las --preset " + tinyPresetFile() + " --epochs 1 -o " + sup).code == 0);
  const nlohmann::json sr = nlohmann::json::parse(slurp(sup + ".json"))["config"]["supervised"];
  CHECK_EQ(sr["kind"].get<std::string>(), std::string("mapping"));
  CHECK_EQ(sr["labelled_points"].get<std::int64_t>(), named);
  REQUIRE(runCli("--quiet predict " + sup + " " + pairOf(d) + " --txt " + t + "/sup.txt").code == 0);
  for (int code : ints(t + "/sup.txt")) CHECK(code >= 0 && code <= 6);
  // Without its clusters file a mapping is a usage error.
  CHECK_EQ(runCli("--quiet train " + pairOf(d) + " --supervised " + t + "/mapping.json --preset " + tinyPresetFile() +
                  " -o " + t + "/y.dc3dcd").code, 2);
}

TEST_CASE("refine's agreement filter and prior correction; the refined map's review clusters carry its margins") {
  const std::string d = simDir(), run = dc3dcdRun(), t = tempDir();
  int unnamed = -1;
  writeMapping(t + "/mapping.json", majorityMapping(ints(run + "/clusters.txt"), ints(d + "/truth_epoch2.txt"), &unnamed));

  RefineOptions o;
  o.mapping = t + "/mapping.json";
  o.clusters = run + "/clusters.las";
  o.epochs = 2;
  o.filterConfidence = 0.3;
  o.priorCorrection = 1;
  o.textPath = t + "/filtered.txt";
  o.reportPath = t + "/filtered.json";
  o.modelOut = t + "/filtered.dc3dcd";
  o.reviewClustersPath = t + "/review.clusters.las";
  const RefineResult r = runRefineJob(o);
  // Two stages, one log: epoch 1 on every name, epoch 2 on the names the network agrees with.
  REQUIRE(r.log.size() == 2);
  CHECK_EQ(r.log[0].epoch, 1);
  CHECK_EQ(r.log[1].epoch, 2);
  const nlohmann::json report = nlohmann::json::parse(slurp(o.reportPath))["refine"];
  CHECK_EQ(report["agreement_filtered_dl0_points"].get<std::int64_t>(), r.filteredPoints);
  CHECK(r.filteredPoints >= 0);
  // Resumed when both stages are done: the same classes (the filter is recomputed from stage 1).
  RefineOptions again = o;
  again.resume = true;
  again.textPath = t + "/resumed.txt";
  again.reviewClustersPath.clear();
  CHECK_EQ(runRefineJob(again).filteredPoints, r.filteredPoints);
  CHECK(ints(t + "/resumed.txt") == ints(o.textPath));

  // The review clusters: the class map's clusters and the refined network's margin per point.
  const PointCloud review = readCloud(o.reviewClustersPath);
  CHECK(integerValues(review, "cluster_id") == r.reviewClusters.clusterOfPoint);
  const AttributeChannel* margin = review.find("cluster_margin");
  REQUIRE(margin != nullptr);
  std::size_t same = 0, covered = 0;
  for (std::size_t i = 0; i < review.size(); ++i)
    if (r.covered[i]) ++covered, same += std::abs(margin->value(i) - double(r.margin[i])) < 1e-5 && margin->value(i) >= 0;
  CHECK(covered > 0);
  CHECK_EQ(same, covered);
  // A second refine from them (its names: the refined classes) weighs by them and holds out.
  writeMapping(t + "/mapping2.json", r.reviewClusters.classOf);
  const CliResult second = runCli("--quiet refine " + t + "/mapping2.json " + o.reviewClustersPath + " --model " + run +
                                  "/model.dc3dcd " + "--epoch1 " + d + "/epoch1.las --epoch2 " + d + "/epoch2.las --epochs 1 " +
                                  "--holdout 0.25 --txt " + t + "/second.txt --report " + t + "/second.json");
  REQUIRE(second.code == 0);
  CHECK(second.err.find("no cluster_margin") == std::string::npos);
  const nlohmann::json held = nlohmann::json::parse(slurp(t + "/second.json"))["refine"];
  CHECK_NEAR(double(held["held_out_points"].get<std::int64_t>()), 0.25 * double(held["named_points"].get<std::int64_t>()), 1.0);
  // Out-of-range settings are usage errors.
  CHECK_EQ(runCli("--quiet refine " + t + "/mapping.json " + run + "/clusters.las --agreement-filter 1.5 --txt " + t + "/x.txt").code, 2);
  CHECK_EQ(runCli("--quiet refine " + t + "/mapping.json " + run + "/clusters.las --learning-rate -1 --txt " + t + "/x.txt").code, 2);
  RefineOptions bad = o;
  bad.priorCorrection = 3;
  CHECK_THROWS_WITH(runRefineJob(bad), "prior correction");
}

TEST_CASE("refine SESSION: the session's pair and clusters, the model from their run record") {
  const std::string d = simDir(), run = dc3dcdRun(), t = tempDir();
  const std::vector<int> clusters = ints(run + "/clusters.txt"), truth = ints(d + "/truth_epoch2.txt");
  int unnamed = -1;
  const std::map<int, int> mapping = majorityMapping(clusters, truth, &unnamed);
  const std::string session = t + "/e2.session.json";
  {
    EpochPair pair(readCloud(d + "/epoch1.las"), readCloud(d + "/epoch2.las"));
    const std::vector<std::int32_t> ids(clusters.begin(), clusters.end());
    ReviewSession s = ReviewSession::create({d + "/epoch1.las", d + "/epoch2.las", run + "/clusters.las", "cluster_id"},
                                            ClassSchema::urb3dcd(), computeClusterStatistics(pair, ids), session);
    for (const auto& [c, cls] : mapping) s.assign(c, cls);
  }
  const CliResult r = runCli("--quiet refine " + session + " --epochs 1 -o " + t + "/refined.las --txt " + t + "/r.txt");
  REQUIRE(r.code == 0);
  CHECK_EQ(ints(t + "/r.txt").size(), clusters.size());
  // The forest learns from the same session.
  if (RandomForest::available())
    CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --method rf --trees 10 --labels " + session + " --txt " + t +
                    "/rf.txt").code, 0);
}

TEST_CASE("supervised errors: bad labels name their file; option clashes are usage errors") {
  const std::string d = simDir(), t = tempDir();
  const std::string train = "--quiet train " + pairOf(d) + " --preset " + tinyPresetFile() + " -o " + t + "/x.dc3dcd ";
  CliResult r = runCli(train + "--supervised no_such_attribute");
  CHECK_EQ(r.code, 1);
  CHECK_EQ(r.errLines(), 1);
  CHECK(r.err.find("no_such_attribute") != std::string::npos);
  std::vector<std::int32_t> nine = readPerPointValues(d + "/truth_epoch2.txt");
  nine[3] = 9;
  writePerPointValues(t + "/nine.txt", nine);
  r = runCli(train + "--supervised " + t + "/nine.txt");
  CHECK_EQ(r.code, 1);
  CHECK(r.err.find("nine.txt: point 3 has class id 9") != std::string::npos);
  CHECK_EQ(runCli(train + "--supervised label_ch --k 10").code, 2);
  CHECK_EQ(runCli(train + "--supervised label_ch --contrastive c2c-otsu").code, 2);
  CHECK_EQ(runCli(train + "--clusters " + d + "/epoch2.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --method rf -o " + t + "/rf.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch --prior-weight -1 -o " + t + "/rf.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --k 5 --vote-radius 2 -o " + t + "/km.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --k 5 --rf-features hand-crafted -o " + t + "/km.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch --rf-features change -o " + t + "/rf.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --method rf --labels label_ch --context-radius 0 -o " + t + "/rf.las").code, 2);
  CHECK_EQ(runCli("--quiet baseline " + pairOf(d) + " --labels label_ch -o " + t + "/km.las").code, 2);
  r = runCli("--quiet refine " + t + "/nine.txt -o " + t + "/r.las");
  CHECK_EQ(r.code, 1);
  CHECK_EQ(r.errLines(), 1);
  CHECK(r.err.find("nine.txt: neither a studio session nor a mapping") != std::string::npos);
}
