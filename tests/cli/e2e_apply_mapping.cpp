// End-to-end: simulate → baseline → (a mapping file, or a review session) → apply-mapping, as an
// analyst runs it; the change map is checked point by point with our reader and with an
// independent one (copc.js).
#include <filesystem>
#include <fstream>
#include <set>

#include "cli_runner.h"
#include "common/log.h"
#include "copc_reader.h"
#include "io/las.h"
#include "review/review_session.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

struct Inputs {
  std::string e1, e2, km, kmTxt, truth;
  std::vector<std::int32_t> clusters;
};

const Inputs& inputs() {
  static const Inputs in = [] {
    setLogLevel(LogLevel::Error);
    const std::string d = simulatedPairDir(5, 60);
    Inputs x{d + "/epoch1.las", d + "/epoch2.las", tempDir() + "/km.las", tempDir() + "/km.txt", d + "/truth_epoch2.txt", {}};
    const CliResult r = runCli("--quiet baseline " + x.e1 + " " + x.e2 + " --k 12 --seed 1 -o " + x.km + " --txt " + x.kmTxt);
    if (r.code != 0) recordFailure(__FILE__, __LINE__, "baseline failed: " + r.err);
    x.clusters = readPerPointValues(x.kmTxt);
    return x;
  }();
  return in;
}

int classFor(std::int32_t cluster) { return cluster % 7; }

std::set<std::int32_t> present() { return {inputs().clusters.begin(), inputs().clusters.end()}; }

// cluster → cluster % 7 for every cluster but `leaveOut`.
std::string writeMapping(const std::string& name, std::int32_t leaveOut) {
  nlohmann::json m = nlohmann::json::object();
  for (std::int32_t c : present())
    if (c != leaveOut) m[std::to_string(c)] = classFor(c);
  const std::string path = tempDir() + "/" + name;
  std::ofstream(path) << nlohmann::json{{"schema", "urb3dcd"}, {"mapping", m}}.dump();
  return path;
}

// Every point's change_class and cluster_id as the mapping says.
void checkChangeMap(const std::string& file, std::int32_t unnamed) {
  const PointCloud back = readLas(file);
  const auto& clusters = inputs().clusters;
  REQUIRE(back.size() == clusters.size());
  const auto cls = integerValues(back, attr::ChangeClass);
  const auto ids = integerValues(back, attr::ClusterId);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < back.size(); ++i)
    wrong += ids[i] != clusters[i] || cls[i] != (clusters[i] == unnamed ? 255 : classFor(clusters[i]));
  CHECK_EQ(wrong, std::size_t(0));
}

}  // namespace

TEST_CASE("apply-mapping: unnamed clusters block, --allow-unassigned writes 255; copc.js agrees") {
  const Inputs& in = inputs();
  const std::int32_t last = *present().rbegin();
  const std::string k = std::to_string(present().size()), named = std::to_string(present().size() - 1);
  const std::string map = writeMapping("map.json", last), t = tempDir();
  CliResult blocked = runCli("--quiet apply-mapping " + map + " " + in.km + " -o " + t + "/blocked.las");
  CHECK_EQ(blocked.code, 1);
  CHECK_EQ(blocked.errLines(), 1);
  CHECK(blocked.err.find(map + ": 1 of " + k + " clusters are unnamed (" + std::to_string(last) + ")") != std::string::npos);
  CHECK(!std::filesystem::exists(t + "/blocked.las"));

  CliResult ok = runCli("--quiet apply-mapping " + map + " " + in.km + " -o " + t + "/final.las --allow-unassigned "
                        "--classification --report " + t + "/report.json --mapping-out " + t + "/mapping.json --truth " + in.truth);
  REQUIRE(ok.code == 0);
  CHECK(ok.out.find(named + " of " + k + " clusters named") != std::string::npos);
  CHECK(ok.out.find("mIoU_ch") != std::string::npos);
  checkChangeMap(t + "/final.las", last);
  const nlohmann::json report = nlohmann::json::parse(slurp(t + "/report.json"));
  CHECK_EQ(report["unnamed_clusters"][0].get<int>(), last);
  CHECK(report["evaluation"].contains("confusion"));
  CHECK(readChangeMapping(t + "/mapping.json").classOfCluster == readChangeMapping(map).classOfCluster);
  const CliResult info = runCli("info " + t + "/final.las");
  CHECK(info.out.find("change_class") != std::string::npos);

  if (!haveCopc()) return;
  const nlohmann::json v = copcView(t + "/final.las", 200);
  const PointCloud ours = readLas(t + "/final.las");
  CHECK_EQ(v["version"].get<std::string>(), std::string("1.4"));  // LAS codes 65..70 need PF 6+
  CHECK(v["pointFormat"].get<int>() >= 6);
  CHECK_EQ(v["pointCount"].get<std::size_t>(), ours.size());
  std::set<std::string> extra;
  for (const auto& e : v["extraBytes"]) extra.insert(e["name"].get<std::string>());
  CHECK(extra.count("change_class") == 1 && extra.count("cluster_id") == 1);
  const auto cls = integerValues(ours, attr::ChangeClass);
  const auto classification = integerValues(ours, attr::Classification);
  const ClassSchema u = ClassSchema::urb3dcd();
  for (std::size_t i = 0; i < v["points"].size(); ++i) {
    const auto& p = v["points"][i];
    const std::int32_t c = in.clusters[i];
    CHECK_EQ(p["cluster_id"].get<int>(), c);
    CHECK_EQ(p["change_class"].get<int>(), cls[i]);
    CHECK_EQ(p["Classification"].get<int>(), classification[i]);
    if (c != last) CHECK_EQ(p["Classification"].get<int>(), u.lasCode(classFor(c)));
    // Within float offsets of the LAS integers (positions are float32 offsets from the origin).
    CHECK_NEAR(p["X"].get<double>(), ours.position(i).x(), 1e-4);
    CHECK_NEAR(p["Z"].get<double>(), ours.position(i).z(), 1e-4);
  }
}

TEST_CASE("apply-mapping reads a review session, and a column of cluster ids with --epoch2") {
  const Inputs& in = inputs();
  const std::string t = tempDir(), k = std::to_string(present().size());
  // The studio's loop, headless: statistics, a session, every cluster named from the keyboard.
  {
    const EpochPair pair = loadEpochPair(in.e1, in.km);
    const ClusterStatsTable table = computeClusterStatistics(pair, clusterIdsOf(pair.epoch2()));
    ReviewSession s = ReviewSession::create({in.e1, in.km, in.km, "cluster_id"}, ClassSchema::urb3dcd(), table,
                                            t + "/review.session.json");
    for (std::size_t k = 0; k < s.reviewOrder().size(); ++k) s.assignCurrentAndAdvance(classFor(*s.current()));
    CHECK_EQ(s.progressText(), k + " / " + k + " clusters named, 100 % of points");
  }
  CliResult fromSession = runCli("--quiet apply-mapping " + t + "/review.session.json -o " + t + "/from_session.las");
  REQUIRE(fromSession.code == 0);
  checkChangeMap(t + "/from_session.las", -1);

  const std::string map = writeMapping("full.json", -1);
  CliResult column = runCli("--quiet apply-mapping " + map + " " + in.kmTxt + " --epoch2 " + in.e2 + " -o " + t + "/from_txt.las");
  REQUIRE(column.code == 0);
  checkChangeMap(t + "/from_txt.las", -1);
  // The original epoch 2 (no features) was written, not the baseline's copy.
  CHECK(!readLas(t + "/from_txt.las").has("f0"));
  CliResult noEpoch = runCli("--quiet apply-mapping " + map + " " + in.kmTxt + " -o " + t + "/x.las");
  CHECK_EQ(noEpoch.code, 2);
  CHECK(noEpoch.err.find("--epoch2") != std::string::npos);
}

TEST_CASE("apply-mapping: bad mapping files give one line naming the file") {
  const Inputs& in = inputs();
  const std::string t = tempDir();
  auto file = [&](const std::string& name, const std::string& text) {
    std::ofstream(t + "/" + name) << text;
    return t + "/" + name;
  };
  struct Bad {
    std::string file, expected;
  };
  const std::vector<Bad> cases = {
      {file("trunc.json", R"({"schema": "urb3dcd", "mapping": {"0": 1, )"), "trunc.json: not valid JSON"},
      {file("code.json", R"({"schema": "ahn", "mapping": {"0": 6}})"), "code.json: mapping.\"0\": class 6 is not in schema 'ahn'"},
      {file("schema.json", R"({"schema": "nope", "mapping": {"0": 1}})"), "schema.json: schema: 'nope' is neither"},
      {file("none.json", R"({"clusters": {}})"), "none.json: no \"mapping\""},
  };
  for (const Bad& b : cases) {
    const CliResult r = runCli("--quiet apply-mapping " + b.file + " " + in.km + " -o " + t + "/bad.las");
    CHECK_EQ(r.code, 1);
    CHECK_EQ(r.errLines(), 1);
    if (r.err.find(b.expected) == std::string::npos) recordFailure(__FILE__, __LINE__, "stderr: " + r.err);
  }
  CHECK(!std::filesystem::exists(t + "/bad.las"));
  // A clusters file without cluster_id.
  const CliResult noIds = runCli("--quiet apply-mapping " + writeMapping("ok.json", -1) + " " + in.e1 + " -o " + t + "/bad.las");
  CHECK_EQ(noIds.code, 1);
  CHECK(noIds.err.find("no 'cluster_id' attribute") != std::string::npos);
}
