// End-to-end: `dc3dcd dsm` on a simulated pair (files, grid, previews; a bad resolution is a
// usage error) and the binary scores of `eval --binary` and `apply-mapping --binary`, checked
// against a 2 × 2 confusion counted here from the files.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "cli_runner.h"
#include "io/cloud_io.h"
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

TEST_CASE("baseline --method dsm-fc-ef: --save-model then predict gives the same classes; --labels is required") {
  const std::string d = simulatedPairDir(3, 60), t = tempDir(), pair = d + "/epoch1.las " + d + "/epoch2.las";
  const CliResult trained = runCli("--quiet --threads 2 baseline " + pair + " --method dsm-fc-ef --labels " + d +
                                   "/truth_epoch2.txt --steps 5 --batch 2 --tile 32 --save-model " + t + "/ef.net --txt " + t +
                                   "/ef.txt -o " + t + "/ef.las");
  REQUIRE(trained.code == 0);
  const CliResult predicted = runCli("--quiet --threads 2 predict " + t + "/ef.net " + pair + " --txt " + t + "/ef_predict.txt");
  REQUIRE(predicted.code == 0);
  const std::vector<std::int32_t> a = readPerPointValues(t + "/ef.txt"), b = readPerPointValues(t + "/ef_predict.txt");
  CHECK_EQ(a.size(), readPerPointValues(d + "/truth_epoch2.txt").size());
  CHECK(a == b);
  const CliResult noLabels = runCli("baseline " + pair + " --method dsm-siamese -o " + t + "/x.las");
  CHECK_EQ(noLabels.code, 2);
  CHECK(noLabels.err.find("--labels") != std::string::npos);
}

TEST_CASE("baseline --method dcva: Otsu splits the change-vector magnitude; epoch 2 against itself has no change") {
  const std::string d = simulatedPairDir(3, 60), t = tempDir(), e2 = d + "/epoch2.las";
  REQUIRE(runCli("--quiet --threads 2 train " + d + "/epoch1.las " + e2 + " --preset " + tinyPresetFile() + " -o " + t +
                 "/tiny.dc3dcd").code == 0);
  const CliResult r = runCli("--quiet --threads 2 baseline " + d + "/epoch1.las " + e2 + " --method dcva --model " + t +
                             "/tiny.dc3dcd -o " + t + "/dcva.las --txt " + t + "/dcva.txt --truth " + d + "/truth_epoch2.txt");
  REQUIRE(r.code == 0);
  const PointCloud map = readCloud(t + "/dcva.las");
  const std::vector<std::int32_t> changed = readPerPointValues(t + "/dcva.txt");
  REQUIRE(map.has("dcva_magnitude"));
  const AttributeChannel& m = map.attribute("dcva_magnitude");
  double maxUnchanged = -1, minChanged = 1e30;
  std::size_t nChanged = 0;
  for (std::size_t i = 0; i < changed.size(); ++i) {
    const double v = m.value(i);
    REQUIRE(changed[i] == 0 || changed[i] == 1);
    if (changed[i]) minChanged = std::min(minChanged, v), ++nChanged;
    else if (std::isfinite(v)) maxUnchanged = std::max(maxUnchanged, v);
  }
  CHECK(nChanged > 0 && nChanged < changed.size());
  CHECK(maxUnchanged < minChanged);
  // The pair (E2, E2): F(E2, E2) − F(E2, E2) = 0 everywhere, nothing above the threshold.
  REQUIRE(runCli("--quiet --threads 2 baseline " + e2 + " " + e2 + " --method dcva --model " + t + "/tiny.dc3dcd -o " + t +
                 "/self.las --txt " + t + "/self.txt").code == 0);
  const std::vector<std::int32_t> self = readPerPointValues(t + "/self.txt");
  CHECK_EQ(std::size_t(std::count(self.begin(), self.end(), 0)), self.size());
  const PointCloud selfMap = readCloud(t + "/self.las");
  double largestSelf = 0;
  for (std::size_t i = 0; i < selfMap.size(); ++i) largestSelf = std::max(largestSelf, selfMap.attribute("dcva_magnitude").value(i));
  CHECK(largestSelf * 100 < minChanged);
  CHECK_EQ(runCli("baseline " + d + "/epoch1.las " + e2 + " --method dcva --txt " + t + "/x.txt").code, 2);
}
