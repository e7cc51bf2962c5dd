// End-to-end: `dc3dcd dsm` on a simulated pair (files, grid, previews; a bad resolution is a
// usage error) and the binary scores of `eval --binary` and `apply-mapping --binary`, checked
// against a 2 × 2 confusion counted here from the files.
#include <array>
#include <filesystem>
#include <fstream>
#include <map>

#include "cli_runner.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

struct Counts {
  double tn = 0, fp = 0, fn = 0, tp = 0;  // truth unchanged/changed × predicted unchanged/changed
  double iouUnchanged() const { return tn / (tn + fp + fn); }
  double iouChanged() const { return tp / (tp + fp + fn); }
  double mAcc() const { return (tn / (tn + fp) + tp / (tp + fn)) / 2; }
};

Counts count(const std::vector<std::int32_t>& predictedClass, const std::vector<std::int32_t>& truth) {
  Counts c;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool t = truth[i] != 0, p = predictedClass[i] != 0;
    (t ? (p ? c.tp : c.fn) : (p ? c.fp : c.tn)) += 1;
  }
  return c;
}

}  // namespace

TEST_CASE("dsm: GeoTIFFs (with GDAL), previews and dsm.json on one grid; a bad resolution is a usage error") {
  const std::string d = simulatedPairDir(3, 60), out = tempDir() + "/dsm";
  const CliResult r = runCli("--quiet dsm " + d + "/epoch1.las " + d + "/epoch2.las -o " + out + " --resolution 0.5 --json");
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK_EQ(j, nlohmann::json::parse(slurp(out + "/dsm.json")));
  CHECK_EQ(j["grid"]["resolution_m"].get<double>(), 0.5);
  CHECK(j["grid"]["cols"].get<int>() >= 110);  // a 60 m scene at 0.5 m
  for (int e : {1, 2}) {
    CHECK(std::filesystem::file_size(out + "/dsm_epoch" + std::to_string(e) + ".png") > 1000);
    CHECK(j["epochs"][e - 1]["measured_cells"].get<int>() > 0);
  }
  if (j["geotiff"].is_null()) {
    CHECK(r.err.find("GeoTIFF needs GDAL") != std::string::npos);
  } else {
    CHECK(std::filesystem::file_size(out + "/dsm_epoch1.tif") > 1000);
  }
  const CliResult bad = runCli("dsm " + d + "/epoch1.las " + d + "/epoch2.las -o " + out + " --resolution 0");
  CHECK_EQ(bad.code, 2);
}

TEST_CASE("eval --binary and apply-mapping --binary: mAcc and the two IoUs of the collapsed classes") {
  const std::string d = simulatedPairDir(3, 60), t = tempDir();
  REQUIRE(runCli("--quiet baseline " + d + "/epoch1.las " + d + "/epoch2.las --k 20 --seed 1 -o " + t + "/km.las --txt " + t +
                 "/km.txt").code == 0);
  const std::vector<std::int32_t> clusters = readPerPointValues(t + "/km.txt"), truth = readPerPointValues(d + "/truth_epoch2.txt");
  REQUIRE(clusters.size() == truth.size());

  // eval --binary: each cluster mapped onto unchanged / changed by its majority of binary truth.
  const CliResult ev = runCli("eval --pred " + t + "/km.txt --truth " + d + "/truth_epoch2.txt --binary --json");
  REQUIRE(ev.code == 0);
  const nlohmann::json e = nlohmann::json::parse(ev.out);
  std::map<std::int32_t, std::array<double, 2>> votes;
  for (std::size_t i = 0; i < truth.size(); ++i) votes[clusters[i]][truth[i] != 0] += 1;
  std::vector<std::int32_t> binaryPred(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) binaryPred[i] = votes[clusters[i]][1] > votes[clusters[i]][0];
  const Counts c = count(binaryPred, truth);
  CHECK_NEAR(e["binary"]["IoU_changed"].get<double>(), c.iouChanged(), 1e-9);
  CHECK_NEAR(e["binary"]["IoU_unchanged"].get<double>(), c.iouUnchanged(), 1e-9);
  CHECK_NEAR(e["binary"]["mAcc"].get<double>(), c.mAcc(), 1e-9);

  // apply-mapping --binary: the analyst's classes collapsed as they are (cluster % 7).
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [cl, v] : votes) m[std::to_string(cl)] = cl % 7;
  std::ofstream(t + "/map.json") << nlohmann::json{{"schema", "urb3dcd"}, {"mapping", m}}.dump();
  const CliResult am = runCli("--quiet apply-mapping " + t + "/map.json " + t + "/km.las -o " + t + "/map.las --truth " + d +
                              "/truth_epoch2.txt --binary --json");
  REQUIRE(am.code == 0);
  const nlohmann::json a = nlohmann::json::parse(am.out)["evaluation"]["binary"];
  std::vector<std::int32_t> mapped(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) mapped[i] = clusters[i] % 7;
  const Counts cm = count(mapped, truth);
  CHECK_NEAR(a["IoU_changed"].get<double>(), cm.iouChanged(), 1e-9);
  CHECK_NEAR(a["IoU_unchanged"].get<double>(), cm.iouUnchanged(), 1e-9);
  CHECK_NEAR(a["mAcc"].get<double>(), cm.mAcc(), 1e-9);
  const CliResult noTruth = runCli("apply-mapping " + t + "/map.json " + t + "/km.las -o " + t + "/x.las --binary");
  CHECK_EQ(noTruth.code, 2);
  CHECK(noTruth.err.find("--truth") != std::string::npos);
}
