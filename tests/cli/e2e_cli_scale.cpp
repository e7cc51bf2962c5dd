// End-to-end: a pair predicted tile by tile (predict --tile-size) gives the clusters of the whole
// pair, tile by tile files; a pair of more than 1 M epoch-2 points is predicted cell by cell into
// one file; the parts of a job array (--tiles I/N) together write exactly what one
// process writes, for a cut pair and for a directory of tiles.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "io/cloud_io.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

using Point = std::tuple<long long, long long, long long, int>;  // x, y, z in mm (the LAS grid), cluster_id

// Every point of the LAS files given, with its cluster, sorted. Each file is read on an origin of
// its own (near its points), so positions are compared on the files' millimetre grid.
std::vector<Point> pointsOf(const std::vector<std::string>& files) {
  std::vector<Point> out;
  for (const std::string& f : files) {
    const dc3dcd::PointCloud c = dc3dcd::readCloud(f);
    const dc3dcd::AttributeChannel* id = c.find("cluster_id");
    REQUIRE(id != nullptr);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3d p = c.position(i);
      out.emplace_back(std::llround(p.x() * 1000), std::llround(p.y() * 1000), std::llround(p.z() * 1000), int(id->value(i)));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> filesIn(const std::string& dir, const std::string& extension) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == extension) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// The text columns of a directory, by file name.
std::vector<std::pair<std::string, std::string>> columnsIn(const std::string& dir) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& f : filesIn(dir, ".txt")) out.emplace_back(fs::path(f).filename().string(), slurp(f));
  return out;
}

// A tiny model trained on the simulated pair (`preset`: the tiny preset's file by default);
// returns {pair arguments, model path}.
std::pair<std::string, std::string> trainedTinyModel(const std::string& root, std::string preset = "") {
  const std::string sim = simulatedPairDir(3, 80);
  fs::create_directories(root);
  const std::string pair = sim + "/epoch1.las " + sim + "/epoch2.las", model = root + "/model.dc3dcd";
  if (preset.empty()) preset = tinyPresetFile();
  REQUIRE(runCli("--quiet train " + pair + " --preset " + preset + " --epochs 1 -o " + model).code == 0);
  return {pair, model};
}

// A directory of three tiles (copies of the simulated pair).
std::string campaignDir(const std::string& root) {
  const std::string sim = simulatedPairDir(3, 80), dir = root + "/campaign";
  for (const char* t : {"a", "b", "c"}) {
    fs::create_directories(dir + "/" + t);
    for (const char* f : {"epoch1.las", "epoch2.las"})
      fs::copy_file(sim + "/" + f, dir + "/" + t + "/" + f, fs::copy_options::overwrite_existing);
  }
  return dir;
}

}  // namespace

TEST_CASE("predict --tile-size of a model that takes the change context: the whole pair's clusters, tile by tile") {
  const std::string root = tempDir() + "/scale_context";
  fs::create_directories(root);
  nlohmann::json preset = nlohmann::json::parse(slurp(tinyPresetFile()));
  preset["name"] = "tiny-context";
  preset["network"]["changeContext"] = true;
  std::ofstream(root + "/tiny_context.json") << preset.dump();
  const auto [pair, model] = trainedTinyModel(root, root + "/tiny_context.json");
  CHECK(slurp(model + ".json").find("\"changeContext\": true") != std::string::npos);
  REQUIRE(runCli("--quiet predict " + model + " " + pair + " -o " + root + "/whole.las").code == 0);
  REQUIRE(runCli("--quiet predict " + model + " " + pair + " --tile-size 30 -o " + root + "/tiles").code == 0);
  const std::vector<Point> whole = pointsOf({root + "/whole.las"}), tiled = pointsOf(filesIn(root + "/tiles", ".las"));
  CHECK_EQ(tiled.size(), whole.size());
  CHECK(tiled == whole);  // the windows' context is the whole pair's
  // The context holds against this pair's other epoch only: outputs leave it out.
  CHECK(dc3dcd::readCloud(root + "/whole.las").find("ctx_above") == nullptr);
  CHECK(dc3dcd::readCloud(root + "/whole.las").find("f9") != nullptr);
  // The model differs from one trained without the context (its first layer takes 16 channels).
  const auto plain = trainedTinyModel(root + "/plain");
  REQUIRE(runCli("--quiet predict " + plain.second + " " + pair + " -o " + root + "/plain.las").code == 0);
  CHECK(pointsOf({root + "/plain.las"}) != whole);
}

TEST_CASE("predict E1 E2 of more than 1 M epoch-2 points: cell by cell into one file, the pair's clusters; its ground dz checked") {
  const std::string root = tempDir() + "/scale_cells";
  const auto model = trainedTinyModel(root).second;
  const std::string big = root + "/big";
  REQUIRE(runCli("--quiet simulate --seed 5 --target-points 1100000 -o " + big).code == 0);
  const dc3dcd::PointCloud e2 = dc3dcd::readCloud(big + "/epoch2.las");
  REQUIRE(e2.size() > 1000000);  // past the cells' threshold
  const std::string pair = big + "/epoch1.las " + big + "/epoch2.las";
  const CliResult cells = runCli("predict " + model + " " + pair + " -o " + root + "/cells.las --txt " + root + "/cells.txt");
  REQUIRE(cells.code == 0);
  CHECK(cells.err.find("consider --register") == std::string::npos);
  // A PLY cloud is not written cell by cell: the pair read whole, the reference.
  REQUIRE(runCli("--quiet predict " + model + " " + pair + " -o " + root + "/whole.ply --txt " + root + "/whole.txt").code == 0);
  const std::vector<std::int32_t> a = dc3dcd::readPerPointValues(root + "/cells.txt"),
                                  b = dc3dcd::readPerPointValues(root + "/whole.txt");
  REQUIRE(a.size() == e2.size());
  REQUIRE(b.size() == e2.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  CHECK(differ * 10000 < a.size());  // float rounding of the windows only (1 in 200 000 at 1 km²)
  // One file in epoch 2's order, with the clusters of the column and the check in its record.
  const dc3dcd::PointCloud out = dc3dcd::readCloud(root + "/cells.las");
  REQUIRE(out.size() == e2.size());
  const dc3dcd::AttributeChannel* id = out.find("cluster_id");
  REQUIRE(id != nullptr);
  std::size_t moved = 0, otherId = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    moved += (out.position(i) - e2.position(i)).norm() > 1e-3;
    otherId += int(id->value(i)) != a[i];
  }
  CHECK_EQ(moved, std::size_t(0));
  CHECK_EQ(otherId, std::size_t(0));
  CHECK(slurp(root + "/cells.las").find("\"ground_dz_median_m\"") != std::string::npos);

  // Epoch 2 raised by 0.5 m: the offset is said, as for a pair read whole.
  dc3dcd::PointCloud raised = e2;
  raised.dropSourceGrid();
  raised.setOrigin(raised.origin() + Eigen::Vector3d(0, 0, 0.5));
  dc3dcd::writeCloud(raised, big + "/raised.las");
  const CliResult offset = runCli("predict " + model + " " + big + "/epoch1.las " + big + "/raised.las --txt " + root + "/raised.txt");
  REQUIRE(offset.code == 0);
  CHECK(offset.err.find("consider --register") != std::string::npos);
  CHECK(offset.err.find("square at its centre") != std::string::npos);
}

TEST_CASE("predict --tile-size: tile files whose clusters are the whole pair's; --tiles I/N parts add up to one process") {
  const std::string root = tempDir() + "/scale";
  const auto [pair, model] = trainedTinyModel(root);

  REQUIRE(runCli("--quiet predict " + model + " " + pair + " -o " + root + "/whole.las").code == 0);
  const CliResult cut = runCli("--quiet predict " + model + " " + pair + " --tile-size 30 -o " + root + "/tiles --txt " + root + "/tiles");
  REQUIRE(cut.code == 0);
  const std::vector<std::string> tileFiles = filesIn(root + "/tiles", ".las");
  CHECK(tileFiles.size() >= 9);  // 80 m on a 30 m grid
  CHECK(fs::exists(root + "/tiles/" + fs::path(tileFiles[0]).stem().string() + ".txt"));
  const std::vector<Point> whole = pointsOf({root + "/whole.las"}), tiled = pointsOf(tileFiles);
  CHECK_EQ(tiled.size(), whole.size());
  CHECK(tiled == whole);  // every point once, with the cluster of the whole pair

  // Two parts of a job array into one folder: the same tiles and columns as one process.
  for (const char* part : {"1/2", "2/2"})
    REQUIRE(runCli("--quiet predict " + model + " " + pair + " --tile-size 30 --tiles " + part + " --txt " + root + "/parts").code == 0);
  CHECK(columnsIn(root + "/parts") == columnsIn(root + "/tiles"));
  const CliResult first = runCli("--quiet predict " + model + " " + pair + " --tile-size 30 --tiles 1/2 --txt " + root + "/first");
  REQUIRE(first.code == 0);
  CHECK(columnsIn(root + "/first").size() == (tileFiles.size() + 1) / 2);  // tiles 1, 3, 5, ...

  // A directory of tiles: each part predicts its own tiles.
  const std::string dir = campaignDir(root);
  REQUIRE(runCli("--quiet predict " + model + " " + dir + " --txt " + root + "/dir_one").code == 0);
  for (const char* part : {"1/3", "2/3", "3/3"})
    REQUIRE(runCli("--quiet predict " + model + " " + dir + " --tiles " + part + " --txt " + root + "/dir_parts").code == 0);
  CHECK_EQ(columnsIn(root + "/dir_one").size(), std::size_t(3));
  CHECK(columnsIn(root + "/dir_parts") == columnsIn(root + "/dir_one"));

  // Bad requests are usage errors naming the option.
  const CliResult bad = runCli("--quiet predict " + model + " " + pair + " --tile-size 30 --tiles 3/2 --txt " + root + "/x");
  CHECK_EQ(bad.code, 2);
  CHECK(bad.err.find("--tiles") != std::string::npos);
  const CliResult pairParts = runCli("--quiet predict " + model + " " + pair + " --tiles 1/2 --txt " + root + "/y.txt");
  CHECK_EQ(pairParts.code, 2);
  CHECK(pairParts.err.find("--tile-size") != std::string::npos);
  const CliResult dirCut = runCli("--quiet predict " + model + " " + dir + " --tile-size 30 --txt " + root + "/z");
  CHECK_EQ(dirCut.code, 2);
}

TEST_CASE("mpirun -np 2 predict: the ranks share the tiles and write what one process writes; -np 1 is one process") {
  // Skipped where this build has no MPI module or the machine no mpirun (a failure under CI=true).
  if (!fs::exists(binaryDir() + "/lib/dc3dcd/dc3dcd-mpi.so") || std::system("command -v mpirun >/dev/null 2>&1") != 0)
    SKIP("no dc3dcd-mpi.so (libopenmpi-dev at build time) or no mpirun (openmpi-bin)");
  const std::string root = tempDir() + "/mpi";
  const auto [pair, model] = trainedTinyModel(root);
  const std::string dir = campaignDir(root);
  // As root (CI), OpenMPI wants to be told; --oversubscribe: 2 ranks on however many cores.
  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -np ";
  auto underMpi = [&](int ranks, const std::string& args) {
    const std::string base = root + "/mpirun" + std::to_string(ranks);
    const int status = std::system((mpirun + std::to_string(ranks) + " " + cliPath() + " --quiet --threads 1 " + args +
                                    " </dev/null >" + base + ".out 2>" + base + ".err").c_str());
    if (status != 0) std::printf("%s\n", slurp(base + ".err").c_str());
    return status;
  };
  REQUIRE(runCli("--quiet predict " + model + " " + pair + " --tile-size 30 --txt " + root + "/one").code == 0);
  REQUIRE(underMpi(2, "predict " + model + " " + pair + " --tile-size 30 --txt " + root + "/two") == 0);
  CHECK(columnsIn(root + "/two").size() >= 9);
  CHECK(columnsIn(root + "/two") == columnsIn(root + "/one"));
  REQUIRE(underMpi(1, "predict " + model + " " + pair + " --tile-size 30 --txt " + root + "/single") == 0);
  CHECK(columnsIn(root + "/single") == columnsIn(root + "/one"));

  REQUIRE(runCli("--quiet predict " + model + " " + dir + " --txt " + root + "/dir_one").code == 0);
  REQUIRE(underMpi(2, "predict " + model + " " + dir + " --txt " + root + "/dir_two") == 0);
  CHECK(columnsIn(root + "/dir_two") == columnsIn(root + "/dir_one"));
  // One pair without --tile-size has nothing to share: a usage error, not two ranks writing one file.
  CHECK(underMpi(2, "predict " + model + " " + pair + " --txt " + root + "/x.txt") != 0);
  CHECK(slurp(root + "/mpirun2.err").find("--tile-size") != std::string::npos);
}

namespace {

// One column of a MODEL.log.csv (`name` in its header line), one value per epoch.
std::vector<double> logColumn(const std::string& csv, const std::string& name) {
  std::istringstream in(slurp(csv));
  std::string line, cell;
  std::getline(in, line);  // header: epoch,learning_rate,loss,...
  std::istringstream header(line);
  std::size_t column = 0;
  while (std::getline(header, cell, ',') && cell != name) ++column;
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    for (std::size_t c = 0; c <= column && std::getline(row, cell, ','); ++c) {}
    out.push_back(std::stod(cell));
  }
  return out;
}

std::vector<double> lossesOf(const std::string& csv) { return logColumn(csv, "loss"); }

}  // namespace

TEST_CASE("mpirun -np 2 train: data-parallel on the tiles, rank 0 writes one model; -np 1 is one process bit for bit") {
  if (!fs::exists(binaryDir() + "/lib/dc3dcd/dc3dcd-mpi.so") || std::system("command -v mpirun >/dev/null 2>&1") != 0)
    SKIP("no dc3dcd-mpi.so (libopenmpi-dev at build time) or no mpirun (openmpi-bin)");
  const std::string root = tempDir() + "/mpitrain";
  fs::create_directories(root);
  const std::string dir = campaignDir(root);  // 3 tiles: rank 0 trains on a and c, rank 1 on b
  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -np ";
  auto underMpi = [&](int ranks, const std::string& args, const std::string& base) {
    const int status = std::system((mpirun + std::to_string(ranks) + " " + cliPath() + " --threads 1 " + args +
                                    " </dev/null >" + base + ".out 2>" + base + ".err").c_str());
    if (status != 0) std::printf("%s\n", slurp(base + ".err").c_str());
    return status;
  };
  const std::string train = "train " + dir + " --preset " + tinyPresetFile() + " --epochs 3 --seed 11 -o ";
  REQUIRE(runCli("--threads 1 " + train + root + "/one.dc3dcd").code == 0);
  REQUIRE(underMpi(2, train + root + "/two.dc3dcd", root + "/two") == 0);
  // Rank 1 prints nothing: one summary line; the ranks' weights were compared after every epoch
  // (the job fails when they differ), and rank 0's model predicts.
  const std::string out = slurp(root + "/two.out");
  CHECK_EQ(out.find("trained tiny"), out.rfind("trained tiny"));
  CHECK(slurp(root + "/two.err").find("data-parallel training on 2 ranks: 3 tiles shared round robin") != std::string::npos);
  REQUIRE(runCli("--quiet predict " + root + "/two.dc3dcd " + dir + " --txt " + root + "/two_clusters").code == 0);
  CHECK_EQ(columnsIn(root + "/two_clusters").size(), std::size_t(3));
  // Not the same run as one process (each rank draws its half of the batch from its own tiles, with
  // batch norm over that half), so the stated tolerance: every epoch's loss (the whole batch's,
  // allreduced) within 5 % of the one process's. Measured: 1.0, 2.0, 1.8 % (the tiny preset: K = 40,
  // losses near ln 40 = 3.69).
  const std::vector<double> one = lossesOf(root + "/one.dc3dcd.log.csv"), two = lossesOf(root + "/two.dc3dcd.log.csv");
  REQUIRE(two.size() == 3);
  REQUIRE(one.size() == two.size());
  for (std::size_t e = 0; e < one.size(); ++e) CHECK(std::abs(two[e] - one[e]) <= 0.05 * one[e]);

  // One rank is one process: the same model file, byte for byte.
  REQUIRE(underMpi(1, train + root + "/single.dc3dcd", root + "/single") == 0);
  CHECK(slurp(root + "/single.dc3dcd") == slurp(root + "/one.dc3dcd"));
  // Streamed under mpirun: rank 0 holds one of its two tiles at a time (rank 1's one tile is read
  // whole); every epoch's loss within 5 % of the two ranks' reading whole.
  REQUIRE(underMpi(2, train + root + "/streamed.dc3dcd --resident-tiles 1", root + "/streamed") == 0);
  CHECK(slurp(root + "/streamed.err").find("2 tiles streamed, at most 1 resident") != std::string::npos);
  const std::vector<double> streamed = lossesOf(root + "/streamed.dc3dcd.log.csv");
  REQUIRE(streamed.size() == two.size());
  for (std::size_t e = 0; e < two.size(); ++e) {
    std::printf("epoch %zu: loss %.4f two ranks, %.4f two ranks streamed\n", e + 1, two[e], streamed[e]);
    CHECK(std::abs(streamed[e] - two[e]) <= 0.05 * two[e]);
  }

  // One pair, two ranks: both hold it and cluster their halves of the sample.
  const std::string sim = simulatedPairDir(3, 80);
  REQUIRE(underMpi(2, "train " + sim + "/epoch1.las " + sim + "/epoch2.las --preset " + tinyPresetFile() + " -o " + root + "/pair.dc3dcd",
                   root + "/pair") == 0);
  CHECK(slurp(root + "/pair.err").find("every rank holds all 1 pair(s)") != std::string::npos);
  CHECK(fs::exists(root + "/pair.dc3dcd"));

  // The change-balanced k-means (the cpu preset's) on the tiles: the cells are counted over both
  // ranks, so together they fit about half of the rows, as one process does; losses within 5 %
  // (measured: 0.5, 2.6, 1.7 %).
  nlohmann::json balanced = nlohmann::json::parse(slurp(tinyPresetFile()));
  balanced["network"]["changeContext"] = true;
  balanced["training"]["kmeansChangeBalance"] = 0.5;
  std::ofstream(root + "/balanced.json") << balanced.dump();
  const std::string trainBalanced = "train " + dir + " --preset " + root + "/balanced.json --epochs 3 --seed 11 -o ";
  REQUIRE(runCli("--threads 1 " + trainBalanced + root + "/bal_one.dc3dcd").code == 0);
  REQUIRE(underMpi(2, trainBalanced + root + "/bal_two.dc3dcd", root + "/bal_two") == 0);
  for (const char* run : {"bal_one", "bal_two"}) {
    const std::string log = root + "/" + run + ".dc3dcd.log.csv";
    const std::vector<double> fitted = logColumn(log, "kmeans_fit_rows"), rows = logColumn(log, "feature_rows");
    REQUIRE(fitted.size() == 3);
    for (std::size_t e = 0; e < 3; ++e) CHECK(fitted[e] > 0.4 * rows[e] && fitted[e] < 0.6 * rows[e]);
  }
  const std::vector<double> balOne = lossesOf(root + "/bal_one.dc3dcd.log.csv"), balTwo = lossesOf(root + "/bal_two.dc3dcd.log.csv");
  for (std::size_t e = 0; e < 3; ++e) {
    std::printf("epoch %zu: balanced loss %.4f one process, %.4f two ranks\n", e + 1, balOne[e], balTwo[e]);
    CHECK(std::abs(balTwo[e] - balOne[e]) <= 0.05 * balOne[e]);
  }

  // An error on one rank (rank 1's tile is truncated) ends the job, naming the file; no hang.
  fs::create_directories(root + "/bad/a");
  fs::create_directories(root + "/bad/b");
  for (const char* f : {"epoch1.las", "epoch2.las"}) {
    fs::copy_file(sim + "/" + f, root + "/bad/a/" + f, fs::copy_options::overwrite_existing);
    fs::copy_file(sim + "/" + f, root + "/bad/b/" + f, fs::copy_options::overwrite_existing);
  }
  fs::resize_file(root + "/bad/b/epoch1.las", 500);
  CHECK(underMpi(2, "train " + root + "/bad --preset " + tinyPresetFile() + " -o " + root + "/bad.dc3dcd", root + "/bad") != 0);
  CHECK(slurp(root + "/bad.err").find("bad/b/epoch1.las") != std::string::npos);
  CHECK(!fs::exists(root + "/bad.dc3dcd"));
  // Monitoring would score rank 0's tiles alone: refused.
  CHECK(underMpi(2, train + root + "/t.dc3dcd --truth label_ch", root + "/truth") != 0);
  CHECK(slurp(root + "/truth.err").find("--truth") != std::string::npos);
}

TEST_CASE("streamed training: each epoch samples a window of tiles that moves a tile at a time, from the seed") {
  const std::string root = tempDir() + "/streamwindow";
  fs::create_directories(root);
  const std::string dir = campaignDir(root);  // 3 tiles
  // One resident tile, a sample of 4 grid cylinders (one tile holds more): a window of one tile.
  const std::string train = "--threads 1 train " + dir + " --preset " + tinyPresetFile() +
                            " --seed 5 --resident-tiles 1 --cluster-cylinders 4 -o " + root;
  const CliResult r = runCli(train + "/window.dc3dcd --epochs 4");
  REQUIRE(r.code == 0);
  // Epochs 1-4: one tile each, the next one loaded (none in epoch 1: the last tile indexed is
  // still resident). Before, the 4 cylinders came from any tile, and a pass loaded up to 3.
  for (int e = 1; e <= 4; ++e) {
    const std::string line = "epoch " + std::to_string(e) + ": clustering pass over 1 of 3 tiles (" +
                             (e == 1 ? "0" : "1") + " loaded, at most 1 resident); the steps draw from 1";
    CHECK(r.err.find(line) != std::string::npos);
  }
  // The window comes from the seed and the epoch: resumed after epoch 2, the same model.
  REQUIRE(runCli(train + "/resumed.dc3dcd --epochs 2").code == 0);
  REQUIRE(runCli(train + "/resumed.dc3dcd --epochs 4 --resume").code == 0);
  CHECK(slurp(root + "/resumed.dc3dcd") == slurp(root + "/window.dc3dcd"));
  // Every tile resident: no window, the model of the tiles read whole.
  const std::string held = "--threads 1 train " + dir + " --preset " + tinyPresetFile() + " --seed 5 --cluster-cylinders 4 -o " + root;
  REQUIRE(runCli(held + "/held.dc3dcd --epochs 2 --resident-tiles 3").code == 0);
  REQUIRE(runCli(held + "/whole.dc3dcd --epochs 2 --resident-tiles 0").code == 0);
  CHECK(slurp(root + "/held.dc3dcd") == slurp(root + "/whole.dc3dcd"));
}

TEST_CASE("train DIR --resident-tiles: all held is the model of the tiles read whole, one held stays close, resume is exact") {
  const std::string root = tempDir() + "/streamtrain";
  fs::create_directories(root);
  const std::string dir = campaignDir(root);  // 3 tiles
  const std::string train = "--threads 1 train " + dir + " --preset " + tinyPresetFile() + " --seed 5 -o " + root;
  REQUIRE(runCli(train + "/whole.dc3dcd --epochs 3 --resident-tiles 0").code == 0);
  // Every tile resident: the streamed dataset's index and batches, the same model byte for byte.
  REQUIRE(runCli(train + "/held.dc3dcd --epochs 3 --resident-tiles 3").code == 0);
  CHECK(slurp(root + "/held.dc3dcd") == slurp(root + "/whole.dc3dcd"));
  // One resident tile: each epoch's clustering pass goes tile by tile and its steps draw from one
  // tile, so another run; the stated tolerance: every epoch's loss within 5 % of the tiles read
  // whole (measured: see docs/benchmarks.md, "Streamed training").
  const CliResult one = runCli(train + "/one.dc3dcd --epochs 3 --resident-tiles 1");
  REQUIRE(one.code == 0);
  CHECK(one.err.find("3 tiles streamed, at most 1 resident") != std::string::npos);
  const std::vector<double> whole = lossesOf(root + "/whole.dc3dcd.log.csv"), streamed = lossesOf(root + "/one.dc3dcd.log.csv");
  REQUIRE(whole.size() == 3);
  REQUIRE(streamed.size() == whole.size());
  for (std::size_t e = 0; e < whole.size(); ++e) {
    std::printf("epoch %zu: loss %.4f whole, %.4f one resident tile\n", e + 1, whole[e], streamed[e]);
    CHECK(std::abs(streamed[e] - whole[e]) <= 0.05 * whole[e]);
  }
  CHECK(slurp(root + "/one.dc3dcd") != slurp(root + "/whole.dc3dcd"));
  // Resumed after epoch 2: the uninterrupted run's losses, clusters and model byte for byte (the
  // tiles' order comes from the seed; the model's configuration says the 3 epochs asked for, not
  // the checkpoint's 2).
  REQUIRE(runCli(train + "/resumed.dc3dcd --epochs 2 --resident-tiles 1").code == 0);
  REQUIRE(runCli(train + "/resumed.dc3dcd --epochs 3 --resident-tiles 1 --resume").code == 0);
  CHECK(lossesOf(root + "/resumed.dc3dcd.log.csv") == streamed);
  CHECK(slurp(root + "/resumed.dc3dcd") == slurp(root + "/one.dc3dcd"));
  for (const char* m : {"resumed", "one"})
    REQUIRE(runCli("--quiet predict " + root + "/" + m + ".dc3dcd " + dir + " --txt " + root + "/" + m + "_clusters").code == 0);
  CHECK(columnsIn(root + "/resumed_clusters") == columnsIn(root + "/one_clusters"));
  // run predicts every tile, read again one at a time.
  REQUIRE(runCli("--quiet --threads 1 run " + dir + " --preset " + tinyPresetFile() + " --epochs 1 --resident-tiles 1 -o " +
                 root + "/run --txt " + root + "/run/txt").code == 0);
  CHECK_EQ(columnsIn(root + "/run/txt").size(), std::size_t(3));
  // What reads every tile's raw points during training is refused with a limit.
  const CliResult truth = runCli(train + "/t.dc3dcd --resident-tiles 1 --truth label_ch");
  CHECK_EQ(truth.code, 2);
  CHECK(truth.err.find("--resident-tiles") != std::string::npos);
}
