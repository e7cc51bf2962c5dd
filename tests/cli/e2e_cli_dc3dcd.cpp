// End-to-end: DC3DCD through the command line — train (2 epochs, a small preset file), predict,
// run with --truth; --resume; clear one-line errors for bad models and options.
#include <filesystem>
#include <set>

#include "cli_runner.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

std::string simDir() { return simulatedPairDir(2, 60); }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream s(text);
  for (std::string l; std::getline(s, l);) if (!l.empty()) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("train then predict: every epoch-2 point gets a cluster, the log has both epochs") {
  const std::string d = simDir(), t = tempDir(), pair = d + "/epoch1.las " + d + "/epoch2.las";
  const CliResult tr = runCli("--quiet train " + pair + " --preset " + tinyPresetFile() + " --seed 3 -o " + t + "/m.dc3dcd");
  REQUIRE(tr.code == 0);
  CHECK(tr.out.find("trained tiny") != std::string::npos);
  for (const char* f : {"m.dc3dcd", "m.dc3dcd.checkpoint", "m.dc3dcd.log.csv", "m.dc3dcd.log.jsonl", "m.dc3dcd.json"})
    CHECK(fs::exists(t + "/" + f));
  const std::vector<std::string> csv = lines(slurp(t + "/m.dc3dcd.log.csv"));
  REQUIRE(csv.size() == 3);
  CHECK(csv[1].rfind("1,", 0) == 0);
  CHECK(csv[2].rfind("2,", 0) == 0);
  CHECK(slurp(t + "/m.dc3dcd.json").find("\"seed\": 3") != std::string::npos);

  const CliResult pr = runCli("--quiet predict " + t + "/m.dc3dcd " + pair + " -o " + t + "/c.las --txt " + t +
                              "/c.txt --stats " + t + "/s.json");
  REQUIRE(pr.code == 0);
  const std::vector<std::string> clusters = lines(slurp(t + "/c.txt"));
  CHECK_EQ(clusters.size(), lines(slurp(d + "/truth_epoch2.txt")).size());
  std::set<int> ids;
  for (const std::string& c : clusters) ids.insert(std::stoi(c));
  CHECK(*ids.begin() >= 0);
  CHECK(*ids.rbegin() < 40);
  CHECK(ids.size() > 1);
  const CliResult info = runCli("info " + t + "/c.las");
  for (const char* name : {"cluster_id", "cluster_margin", "covered"}) CHECK(info.out.find(name) != std::string::npos);
  CHECK(slurp(t + "/s.json").find("\"mean_height_change_m\"") != std::string::npos);
  // Same model, same data: the same clusters.
  REQUIRE(runCli("--quiet predict " + t + "/m.dc3dcd " + pair + " --txt " + t + "/c2.txt").code == 0);
  CHECK(slurp(t + "/c.txt") == slurp(t + "/c2.txt"));

  // --resume to more epochs continues from the checkpoint; another seed is refused.
  const CliResult more = runCli("--quiet train " + pair + " --preset " + tinyPresetFile() + " --seed 3 --epochs 3 --resume -o " +
                                t + "/m.dc3dcd");
  REQUIRE(more.code == 0);
  CHECK_EQ(lines(slurp(t + "/m.dc3dcd.log.csv")).size(), std::size_t(4));
  const CliResult seed = runCli("--quiet train " + pair + " --preset " + tinyPresetFile() + " --seed 4 --resume -o " + t + "/m.dc3dcd");
  CHECK_EQ(seed.code, 1);
  CHECK_EQ(seed.errLines(), 1);
  CHECK(seed.err.find("seed") != std::string::npos);
}

TEST_CASE("run: train, predict and score with --truth in one folder") {
  const std::string d = simDir(), t = tempDir() + "/run";
  const CliResult r = runCli("--quiet run " + d + "/epoch1.las " + d + "/epoch2.las --preset " + tinyPresetFile() +
                             " --truth " + d + "/truth_epoch2.txt -o " + t + " --txt " + t + "/clusters.txt");
  REQUIRE(r.code == 0);
  for (const char* f : {"model.dc3dcd", "model.dc3dcd.log.csv", "clusters.las", "clusters_stats.json", "report.json", "clusters.txt"})
    CHECK(fs::exists(t + "/" + f));
  CHECK(r.out.find("mIoU_ch") != std::string::npos);
  CHECK(slurp(t + "/model.dc3dcd.log.csv").find("miou_ch") != std::string::npos);
}

TEST_CASE("train --contrastive c2c-otsu: DC3DCD-V2 logs its term; recorded in the run record") {
  const std::string d = simDir(), t = tempDir();
  const CliResult r = runCli("--quiet train " + d + "/epoch1.las " + d + "/epoch2.las --preset " + tinyPresetFile() +
                             " --contrastive c2c-otsu -o " + t + "/v2.dc3dcd");
  REQUIRE(r.code == 0);
  const std::vector<std::string> csv = lines(slurp(t + "/v2.dc3dcd.log.csv"));
  REQUIRE(csv.size() == 3);
  CHECK(csv[0].find(",contrastive,") != std::string::npos);
  CHECK(slurp(t + "/v2.dc3dcd.json").find("\"contrastive\": \"c2c-otsu\"") != std::string::npos);
  CHECK_EQ(runCli("train " + d + "/epoch1.las " + d + "/epoch2.las --contrastive truth -o " + t + "/x").code, 2);
  CHECK_EQ(runCli("train " + d + "/epoch1.las " + d + "/epoch2.las --backbone siamkpconv --contrastive m3c2 -o " + t + "/x").code, 2);
}

TEST_CASE("bad input: one line naming the file, usage errors exit 2") {
  const std::string d = simDir(), t = tempDir(), pair = d + "/epoch1.las " + d + "/epoch2.las";
  const CliResult notModel = runCli("predict " + d + "/truth_epoch2.txt " + pair + " --txt " + t + "/x.txt");
  CHECK_EQ(notModel.code, 1);
  CHECK_EQ(notModel.errLines(), 1);
  CHECK(notModel.err.find("truth_epoch2.txt") != std::string::npos);
  CHECK(!fs::exists(t + "/x.txt"));
  CHECK_EQ(runCli("train " + pair + " --k 1 -o " + t + "/m").code, 2);
  CHECK_EQ(runCli("train " + pair + " --backbone unet -o " + t + "/m").code, 2);
  CHECK_EQ(runCli("train " + pair + " --input-features --no-input-features -o " + t + "/m").code, 2);
  const CliResult preset = runCli("train " + pair + " --preset " + t + "/nope.json -o " + t + "/m");
  CHECK_EQ(preset.code, 1);
  CHECK(preset.err.find("nope.json") != std::string::npos);
  const CliResult manyK = runCli("--quiet train " + pair + " --preset " + tinyPresetFile() + " --k 60000 -o " + t + "/m");
  CHECK_EQ(manyK.code, 1);
  CHECK(manyK.err.find("fewer than K") != std::string::npos);
  // An output that cannot be written (a file where its folder would be) is said before the pair
  // is read, not after the training.
  const std::string blocked = d + "/epoch1.las/m.dc3dcd";
  const CliResult noFolder = runCli("--quiet train " + pair + " --preset " + tinyPresetFile() + " -o " + blocked);
  CHECK_EQ(noFolder.code, 1);
  CHECK_EQ(noFolder.errLines(), 1);
  CHECK(noFolder.err.find(blocked) != std::string::npos);
  CHECK(noFolder.err.find("epoch 1:") == std::string::npos);  // no epoch ran
  const CliResult noTxt = runCli("predict " + d + "/truth_epoch2.txt " + pair + " --txt " + d + "/epoch1.las/x.txt");
  CHECK_EQ(noTxt.code, 1);
  CHECK(noTxt.err.find("epoch1.las/x.txt") != std::string::npos);
}
