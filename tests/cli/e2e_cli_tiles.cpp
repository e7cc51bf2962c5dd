// End-to-end: a directory of tiles through the command line — `run DIR` predicts and scores every
// tile it trains on, `predict MODEL DIR` gives each tile what predicting its pair alone gives,
// `eval --pred DIR --truth DIR` is one cumulative confusion matrix under one mapping fitted on all
// tiles; mismatched directories are one error naming the tile.
#include <algorithm>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "cli_runner.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;
using Matrix = std::vector<std::vector<long long>>;

namespace {

const std::vector<std::string> kTiles = {"north", "south", "west"};

// Three tiny simulated tiles in the Urb3DCD layout (tiles/<tile>/pointCloud0.ply, pointCloud1.ply
// with label_ch), and their truth as per-tile text files (truth/<tile>.txt).
std::string tilesDir() {
  const std::string root = tempDir() + "/campaign";
  for (std::size_t t = 0; t < kTiles.size(); ++t) {
    const std::string sim = simulatedPairDir(int(t) + 2, 50), dir = root + "/tiles/" + kTiles[t];
    fs::create_directories(dir);
    fs::create_directories(root + "/truth");
    fs::copy_file(sim + "/pointCloud0.ply", dir + "/pointCloud0.ply", fs::copy_options::overwrite_existing);
    fs::copy_file(sim + "/pointCloud1.ply", dir + "/pointCloud1.ply", fs::copy_options::overwrite_existing);
    fs::copy_file(sim + "/truth_epoch2.txt", root + "/truth/" + kTiles[t] + ".txt", fs::copy_options::overwrite_existing);
  }
  return root;
}

std::vector<int> column(const std::string& path) {
  std::vector<int> v;
  std::istringstream s(slurp(path));
  for (std::string l; std::getline(s, l);)
    if (!l.empty() && l[0] != '#') v.push_back(std::stoi(l));
  return v;
}

Matrix countsOf(const nlohmann::json& confusion) { return confusion["counts"].get<Matrix>(); }

}  // namespace

TEST_CASE("run DIR scores every tile; predict DIR equals each pair alone; eval DIR is the tiles' sum") {
  const std::string root = tilesDir(), tiles = root + "/tiles", run = root + "/run";
  const CliResult r = runCli("--quiet run " + tiles + " --preset " + tinyPresetFile() + " --truth label_ch -o " + run +
                             " --txt " + run + "/txt");
  REQUIRE(r.code == 0);
  for (const std::string& t : kTiles) {
    CHECK(fs::exists(run + "/clusters/" + t + ".las"));
    CHECK(fs::exists(run + "/clusters/" + t + "_stats.json"));
    CHECK(r.out.find("tile " + t + ": predicted") != std::string::npos);
  }
  const nlohmann::json runReport = nlohmann::json::parse(slurp(run + "/report.json"));
  long long points = 0;
  for (const std::string& t : kTiles) points += (long long)column(root + "/truth/" + t + ".txt").size();
  CHECK_EQ(runReport["points"].get<long long>(), points);  // all tiles scored, not only the first
  CHECK_EQ(runReport["tiles"].size(), kTiles.size());

  // predict DIR: one model load, each tile's outputs under its name, each equal to the pair alone
  // and to what run predicted on the tiles it held in memory together.
  const std::string model = run + "/model.dc3dcd", pred = root + "/pred";
  const CliResult p = runCli("--quiet predict " + model + " " + tiles + " -o " + pred + " --txt " + pred + " --stats " + pred);
  REQUIRE(p.code == 0);
  for (const std::string& t : kTiles) {
    const std::string pair = tiles + "/" + t + "/pointCloud0.ply " + tiles + "/" + t + "/pointCloud1.ply";
    REQUIRE(runCli("--quiet predict " + model + " " + pair + " --txt " + root + "/" + t + "_alone.txt").code == 0);
    const std::string ids = slurp(pred + "/" + t + ".txt");
    CHECK(!ids.empty());
    CHECK(ids == slurp(root + "/" + t + "_alone.txt"));
    CHECK(ids == slurp(run + "/txt/" + t + ".txt"));
    CHECK(fs::exists(pred + "/" + t + ".las"));
    CHECK(slurp(pred + "/" + t + "_stats.json").find("\"mean_height_change_m\"") != std::string::npos);
  }

  const CliResult file = runCli("--quiet predict " + model + " " + tiles + " -o " + root + "/clusters.las");
  CHECK_EQ(file.code, 2);
  CHECK(file.err.find("clusters.las' looks like a file") != std::string::npos);

  // eval DIR against each tile's epoch-2 label_ch, and against per-tile text files: the same.
  const CliResult e = runCli("eval --json --pred " + pred + " --truth " + tiles + " --k 40");
  REQUIRE(e.code == 0);
  const nlohmann::json report = nlohmann::json::parse(e.out);
  const CliResult eText = runCli("eval --json --pred " + pred + " --truth " + root + "/truth --k 40");
  REQUIRE(eText.code == 0);
  CHECK(countsOf(nlohmann::json::parse(eText.out)["confusion"]) == countsOf(report["confusion"]));
  CHECK_EQ(report["points"].get<long long>(), points);

  // Recomputed here from the files: the majority mapping of all tiles' points together (ties to
  // the smallest class), then each tile's matrix under it; they add up to the reported one.
  std::vector<int> classIds;
  for (const auto& c : report["classes"]) classIds.push_back(c["id"].get<int>());
  const auto classIndex = [&](int id) { return int(std::find(classIds.begin(), classIds.end(), id) - classIds.begin()); };
  const int C = int(classIds.size());
  std::map<int, std::vector<long long>> contingency;
  std::vector<std::vector<int>> ids, truth;
  for (const std::string& t : kTiles) {
    ids.push_back(column(pred + "/" + t + ".txt"));
    truth.push_back(column(root + "/truth/" + t + ".txt"));
    REQUIRE(ids.back().size() == truth.back().size());
    for (std::size_t i = 0; i < ids.back().size(); ++i) {
      auto& row = contingency[ids.back()[i]];
      row.resize(std::size_t(C));
      ++row[std::size_t(classIndex(truth.back()[i]))];
    }
  }
  std::map<int, int> mapping;
  for (const auto& [k, row] : contingency)
    mapping[k] = int(std::max_element(row.begin(), row.end()) - row.begin());
  Matrix sum(std::size_t(C), std::vector<long long>(std::size_t(C), 0));
  for (std::size_t t = 0; t < kTiles.size(); ++t) {
    Matrix m(std::size_t(C), std::vector<long long>(std::size_t(C), 0));
    for (std::size_t i = 0; i < ids[t].size(); ++i) ++m[std::size_t(classIndex(truth[t][i]))][std::size_t(mapping[ids[t][i]])];
    CHECK_EQ(report["tiles"][t]["name"].get<std::string>(), kTiles[t]);
    CHECK(countsOf(report["tiles"][t]["confusion"]) == m);
    for (int a = 0; a < C; ++a)
      for (int b = 0; b < C; ++b) sum[std::size_t(a)][std::size_t(b)] += m[std::size_t(a)][std::size_t(b)];
  }
  CHECK(countsOf(report["confusion"]) == sum);
  // run's report is the same protocol on the same clusters.
  CHECK(countsOf(runReport["confusion"]) == sum);

  // run --truth DIR of per-tile text files: each tile of the training set needs its own, of its length
  // (refused before training).
  const std::string partial = root + "/partial";
  fs::create_directories(partial);
  fs::copy_file(root + "/truth/north.txt", partial + "/north.txt");
  fs::copy_file(root + "/truth/north.txt", partial + "/south.txt");
  const CliResult missing = runCli("--quiet run " + tiles + " --preset " + tinyPresetFile() + " --truth " + partial +
                                   " -o " + root + "/x");
  CHECK_EQ(missing.code, 1);
  CHECK(missing.err.find("no truth for tile 'west'") != std::string::npos);
  fs::copy_file(root + "/truth/west.txt", partial + "/west.txt");
  const CliResult shorter = runCli("--quiet run " + tiles + " --preset " + tinyPresetFile() + " --truth " + partial +
                                   " -o " + root + "/x");
  CHECK_EQ(shorter.code, 1);
  CHECK_EQ(shorter.errLines(), 1);
  CHECK(shorter.err.find("south.txt: tile 'south': " + std::to_string(column(root + "/truth/north.txt").size()) +
                         " values for " + std::to_string(column(root + "/truth/south.txt").size())) != std::string::npos);
}

TEST_CASE("eval DIR: a tile missing on one side or a count mismatch is one error naming the tile") {
  const std::string t = tempDir() + "/mismatch";
  fs::create_directories(t + "/pred");
  fs::create_directories(t + "/truth");
  const auto write = [](const std::string& path, const std::string& text) { std::ofstream(path) << text; };
  write(t + "/pred/a.txt", "0\n1\n1\n");
  write(t + "/pred/b.txt", "1\n0\n");
  write(t + "/truth/a.txt", "0\n1\n1\n");
  write(t + "/truth/b.txt", "1\n0\n");
  const CliResult ok = runCli("eval --json --pred " + t + "/pred --truth " + t + "/truth");
  REQUIRE(ok.code == 0);
  CHECK_EQ(nlohmann::json::parse(ok.out)["points"].get<int>(), 5);

  // With `file` written as `text`, eval fails with one line holding `message`; then `file` goes back.
  const auto failsWith = [&](const std::string& file, const std::string& text, const std::string& message) {
    const std::string before = slurp(file);
    write(file, text);
    const CliResult r = runCli("eval --pred " + t + "/pred --truth " + t + "/truth");
    CHECK_EQ(r.code, 1);
    CHECK_EQ(r.errLines(), 1);
    if (r.err.find(message) == std::string::npos) recordFailure(__FILE__, __LINE__, "expected '" + message + "' in: " + r.err);
    if (before.empty()) fs::remove(file);
    else write(file, before);
  };
  failsWith(t + "/pred/c.txt", "0\n", "no truth for tile 'c'");
  failsWith(t + "/truth/d.txt", "0\n", "no prediction for tile 'd'");
  failsWith(t + "/truth/b.txt", "1\n0\n0\n", "tile 'b': 2 predictions, but " + t + "/truth/b.txt has 3 labels");

  CHECK_EQ(runCli("eval --pred " + t + "/pred --truth " + t + "/truth/a.txt").code, 2);
  fs::create_directories(t + "/empty");
  const CliResult empty = runCli("eval --pred " + t + "/empty --truth " + t + "/truth");
  CHECK_EQ(empty.code, 1);
  CHECK(empty.err.find("no per-tile file") != std::string::npos);
}
