// End-to-end: `dc3dcd tile E1 E2 --tile-size S [--buffer B] -o DIR` cuts a pair into a directory of
// tile pairs. With no buffer each tile holds exactly the pair's points of its square, in file order,
// every record and attribute as the source gave it (LAS and LAZ input, a real pair with its CRS and
// a tile with no epoch-1 point, skipped); with a buffer, those within B m of it; `run DIR` and
// `eval` take the directory; bad input is one line.
#include <sstream>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "cli_runner.h"
#include "io/cloud_io.h"

#include <nlohmann/json.hpp>

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

// A point as its file holds it: its integer X, Y, Z records on `grid`'s scale and offset, then
// every attribute's stored value in channel order.
using Record = std::vector<double>;

Record recordOf(const dc3dcd::PointCloud& c, std::size_t i, const dc3dcd::SourceHeader& grid) {
  Record r;
  const Eigen::Vector3d p = c.position(i);
  for (int d = 0; d < 3; ++d) r.push_back(std::round((p[d] - grid.offset[d]) / grid.scale[d]));
  for (const dc3dcd::AttributeChannel& a : c.attributes()) r.push_back(a.value(i));
  return r;
}

std::vector<std::string> channelNames(const dc3dcd::PointCloud& c) {
  std::vector<std::string> names;
  for (const dc3dcd::AttributeChannel& a : c.attributes()) names.push_back(a.name());
  return names;
}

// "<x0>_<y0>" → its corner.
std::pair<double, double> cornerOf(const std::string& tile) {
  const std::size_t u = tile.rfind('_');
  return {std::stod(tile.substr(0, u)), std::stod(tile.substr(u + 1))};
}

// Checks every tile of `dir` against `source` (epoch `epoch`, "epoch1.las" / "epoch2.las"): the
// same header grid, CRS and channels, and exactly the source's points within `buffer` m of its
// square, in source order. Returns how many tiles held each source point.
std::vector<int> checkTiles(const std::string& dir, const std::string& source, const std::string& epoch, double size,
                            double buffer) {
  const dc3dcd::PointCloud src = dc3dcd::readCloud(source);
  std::vector<int> held(src.size(), 0);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const dc3dcd::PointCloud tile = dc3dcd::readCloud((e.path() / epoch).string());
    CHECK_EQ(tile.header().scale[0], src.header().scale[0]);
    CHECK_EQ(tile.header().offset[0], src.header().offset[0]);
    CHECK_EQ(tile.header().offset[2], src.header().offset[2]);
    CHECK_EQ(tile.header().pointFormat, src.header().pointFormat);
    CHECK(tile.header().crs == src.header().crs);
    CHECK(channelNames(tile) == channelNames(src));
    const auto [x0, y0] = cornerOf(name);
    std::vector<Record> expected, got;
    for (std::size_t i = 0; i < src.size(); ++i) {
      const Eigen::Vector3d p = src.position(i);
      if (p.x() >= x0 - buffer && p.x() < x0 + size + buffer && p.y() >= y0 - buffer && p.y() < y0 + size + buffer) {
        expected.push_back(recordOf(src, i, src.header()));
        ++held[i];
      }
    }
    for (std::size_t i = 0; i < tile.size(); ++i) got.push_back(recordOf(tile, i, src.header()));
    CHECK_EQ(got.size(), expected.size());
    if (got != expected) recordFailure(__FILE__, __LINE__, "tile " + name + " " + epoch + " differs from its source points");
  }
  return held;
}

int count(const std::vector<int>& held, int n) {
  int k = 0;
  for (int h : held) k += h == n;
  return k;
}

int occurrences(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The simulated pair (label_ch in epoch 2) cut by `tile`.
std::string cut(const std::string& e1, const std::string& e2, const std::string& options, const std::string& name) {
  const std::string out = tempDir() + "/" + name;
  const CliResult r = runCli("--quiet tile " + e1 + " " + e2 + " " + options + " -o " + out);
  if (r.code != 0) recordFailure(__FILE__, __LINE__, "tile failed: " + r.err);
  return out;
}

}  // namespace

TEST_CASE("no buffer: every point of the pair in exactly one tile, as its file gave it (LAS and LAZ)") {
  const std::string sim = simulatedPairDir(3, 80);
  const std::string las1 = sim + "/epoch1.las", las2 = sim + "/epoch2.las";
  const std::string laz1 = tempDir() + "/e1.laz", laz2 = tempDir() + "/e2.laz";
  REQUIRE(runCli("--quiet convert " + las1 + " " + laz1).code == 0);
  REQUIRE(runCli("--quiet convert " + las2 + " " + laz2).code == 0);
  for (const auto& [e1, e2, name] : {std::tuple{las1, las2, "las"}, std::tuple{laz1, laz2, "laz"}}) {
    const std::string dir = cut(e1, e2, "--tile-size 30", name);
    CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) >= 9);  // 80 m: at least 3 x 3 tiles
    for (const auto& [source, epoch] : {std::pair{las1, "epoch1.las"}, std::pair{las2, "epoch2.las"}}) {
      const std::vector<int> held = checkTiles(dir, source, epoch, 30, 0);
      CHECK_EQ(count(held, 1), int(held.size()));
    }
  }
  // label_ch, the simulated truth, is among the attributes kept.
  const std::string first = fs::directory_iterator(tempDir() + "/las")->path().string();
  CHECK(dc3dcd::readCloud(first + "/epoch2.las").has("label_ch"));
}

TEST_CASE("a buffer: each tile also holds the points within B m of it, so neighbours overlap by 2B") {
  const std::string sim = simulatedPairDir(3, 80);
  const std::string dir = cut(sim + "/epoch1.las", sim + "/epoch2.las", "--tile-size 30 --buffer 4", "buffered");
  const std::vector<int> held = checkTiles(dir, sim + "/epoch2.las", "epoch2.las", 30, 4);
  CHECK_EQ(count(held, 0), 0);
  CHECK(count(held, 2) > 0);  // within 4 m of an edge
  CHECK(count(held, 4) > 0);  // within 4 m of a corner
}

TEST_CASE("a real pair: its CRS and GPS time kept, a tile with no epoch-1 point skipped and said") {
  const std::string real = sharedDir() + "/data/real/toronto-ttp";
  if (!fs::exists(real + "/ttp_2015.las")) SKIP("no " + real);
  const std::string out = tempDir() + "/ttp";
  const CliResult r = runCli("tile " + real + "/ttp_2015.las " + real + "/ttp_2023.las --tile-size 200 -o " + out);
  REQUIRE(r.code == 0);
  // 2023 reaches x 634,618, 2015 stops at 634,500: the 634600 column has epoch-2 points only.
  CHECK(r.err.find("tile 634600_4831600: epoch 1 has no point within the tile and its buffer; skipped (181 epoch-2") !=
        std::string::npos);
  CHECK(!fs::exists(out + "/634600_4831600"));
  // 2015 starts at x 633,994: the 633800 column has no epoch-2 point, so no tile.
  CHECK(r.err.find("128 of 89815 points lie in no tile holding epoch-2 points") != std::string::npos);
  CHECK(r.out.find("wrote 11 tile pairs of 200 m (buffer 0 m)") != std::string::npos);
  for (const auto& [source, epoch, left] :
       {std::tuple{"ttp_2015.las", "epoch1.las", 128}, std::tuple{"ttp_2023.las", "epoch2.las", 181}}) {
    const std::vector<int> held = checkTiles(out, real + "/" + source, epoch, 200, 0);
    CHECK_EQ(count(held, 0), left);  // every other point in exactly one tile
    CHECK_EQ(count(held, 1), int(held.size()) - left);
  }
  CHECK(dc3dcd::readCloud(out + "/634000_4831400/epoch1.las").header().crs.find("26917") != std::string::npos);
  CHECK(dc3dcd::readCloud(out + "/634000_4831400/epoch1.las").has("gps_time"));
}

TEST_CASE("run and eval take the tile directory; run DIR and predict DIR give each tile the clusters of the pair cut with buffers") {
  const std::string sim = simulatedPairDir(3, 80);
  const std::string dir = cut(sim + "/epoch1.las", sim + "/epoch2.las", "--tile-size 50", "tiles");
  const std::string run = tempDir() + "/run";
  const CliResult r = runCli("--quiet run " + dir + " --preset " + tinyPresetFile() + " --truth label_ch -o " + run +
                             " --txt " + run + "/txt");
  REQUIRE(r.code == 0);
  const CliResult e = runCli("eval --pred " + run + "/txt --truth " + dir + " --k 40");
  CHECK_EQ(e.code, 0);
  CHECK(e.out.find("mIoU") != std::string::npos);
  for (const auto& t : fs::directory_iterator(dir))
    CHECK(fs::exists(run + "/txt/" + t.path().filename().string() + ".txt"));

  // predict --tile-size on the pair gives the same tiles: the same names, each with as many
  // epoch-2 points as the tile's file.
  const std::string cutPred = tempDir() + "/cut_pred";
  REQUIRE(runCli("--quiet predict " + run + "/model.dc3dcd " + sim + "/epoch1.las " + sim + "/epoch2.las --tile-size 50 --txt " +
                 cutPred).code == 0);
  std::size_t tiles = 0;
  for (const auto& p : fs::directory_iterator(cutPred)) {
    const std::string name = p.path().stem().string();
    REQUIRE(fs::exists(dir + "/" + name + "/epoch2.las"));
    const std::string ids = slurp(p.path().string());
    CHECK_EQ(std::size_t(std::count(ids.begin(), ids.end(), '\n')), dc3dcd::readCloud(dir + "/" + name + "/epoch2.las").size());
    // run DIR predicted the tiles as one mosaic, each among its neighbours' points: the clusters
    // of the pair cut with buffers but for the float rounding of sums over the points in another
    // order (the mosaic's points come tile by tile; a few points in 10 000).
    const std::string mosaic = slurp(run + "/txt/" + name + ".txt");
    std::istringstream a(ids), b(mosaic);
    std::size_t points = 0, same = 0;
    for (std::string x, y; std::getline(a, x) && std::getline(b, y); ++points) same += x == y;
    CHECK_EQ(points, dc3dcd::readCloud(dir + "/" + name + "/epoch2.las").size());
    CHECK(same * 1000 >= points * 999);
    ++tiles;
  }
  // predict DIR reads the tiles as run DIR does.
  REQUIRE(runCli("--quiet predict " + run + "/model.dc3dcd " + dir + " --txt " + tempDir() + "/dir_pred").code == 0);
  for (const auto& t : fs::directory_iterator(dir)) {
    const std::string name = t.path().filename().string();
    CHECK(slurp(tempDir() + "/dir_pred/" + name + ".txt") == slurp(run + "/txt/" + name + ".txt"));
  }
  // predict DIR --tile-size: each tile of 50 m in cells of 20 m (how tiles of millions of points
  // are predicted), each cell with its own buffer: the same clusters, the record says the cells.
  const std::string cells = tempDir() + "/cells";
  REQUIRE(runCli("--quiet predict " + run + "/model.dc3dcd " + dir + " --tile-size 20 --txt " + cells + " --stats " + cells).code == 0);
  for (const auto& t : fs::directory_iterator(dir)) {
    const std::string name = t.path().filename().string();
    CHECK(slurp(cells + "/" + name + ".txt") == slurp(tempDir() + "/dir_pred/" + name + ".txt"));
    const nlohmann::json stats = nlohmann::json::parse(slurp(cells + "/" + name + "_stats.json"));
    CHECK_EQ(stats["run"]["config"]["mosaic"].value("cell_m", 0.0), 20.0);
  }
  CHECK_EQ(tiles, std::size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator())));
}

TEST_CASE("bad input is one line: a bad size, epochs that do not overlap, a used directory, a PLY pair") {
  const std::string sim = simulatedPairDir(3, 80), e1 = sim + "/epoch1.las", e2 = sim + "/epoch2.las";
  for (const std::string& size : {"0", "-5", "nan"}) {
    const CliResult r = runCli("tile " + e1 + " " + e2 + " --tile-size " + size + " -o " + tempDir() + "/bad");
    CHECK(r.code != 0);
    CHECK_EQ(r.errLines(), 1);
    CHECK(r.err.find("tile-size") != std::string::npos);
  }
  dc3dcd::PointCloud far = dc3dcd::readCloud(e2);
  far.setOrigin(far.origin() + Eigen::Vector3d(10000, 0, 0));
  const std::string moved = tempDir() + "/far.las";
  dc3dcd::writeCloud(far, moved);
  const CliResult apart = runCli("tile " + e1 + " " + moved + " --tile-size 30 -o " + tempDir() + "/apart");
  CHECK_EQ(apart.code, 1);
  CHECK_EQ(apart.errLines(), 1);
  CHECK(apart.err.find("do not overlap") != std::string::npos);

  const std::string used = cut(e1, e2, "--tile-size 40", "used");
  const CliResult again = runCli("tile " + e1 + " " + e2 + " --tile-size 40 -o " + used);
  CHECK(again.code != 0);
  CHECK(again.err.find("not empty") != std::string::npos);
  const CliResult ply = runCli("tile " + sim + "/pointCloud0.ply " + sim + "/pointCloud1.ply --tile-size 40 -o " +
                               tempDir() + "/ply");
  CHECK(ply.code != 0);
  CHECK(ply.err.find("LAS or LAZ") != std::string::npos);
  const CliResult help = runCli("tile --help");
  CHECK(help.out.find("--buffer") != std::string::npos);
  CHECK(runCli("--help").out.find("tile") != std::string::npos);
}

TEST_CASE("train (E1 E2 | DIR) --tile-size: the model of `tile` then `train DIR`, the tiles removed afterwards") {
  const std::string sim = simulatedPairDir(3, 80), e1 = sim + "/epoch1.las", e2 = sim + "/epoch2.las";
  const std::string dir = cut(e1, e2, "--tile-size 40", "train_tiles");
  const std::string options = " --preset " + tinyPresetFile() + " --epochs 2 --resident-tiles 1 --seed 5";
  REQUIRE(runCli("--quiet train " + dir + options + " -o " + tempDir() + "/from_dir.dc3dcd").code == 0);
  const std::string model = tempDir() + "/cut/model.dc3dcd";
  const CliResult r = runCli("train " + e1 + " " + e2 + " --tile-size 40" + options + " -o " + model);
  REQUIRE(r.code == 0);
  CHECK(r.err.find("tiles of 40 m under") != std::string::npos);
  CHECK(slurp(model) == slurp(tempDir() + "/from_dir.dc3dcd"));
  const nlohmann::json record = nlohmann::json::parse(slurp(model + ".json"));
  CHECK(record["config"]["cut_from"]["epoch2"] == e2);
  CHECK(record["config"]["cut_from"]["tile_size_m"] == 40.0);
  CHECK_EQ(record["config"]["inputs"].size(), std::size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator())));
  for (const auto& f : fs::directory_iterator(tempDir() + "/cut"))  // model, checkpoint, logs, record: no tiles left
    CHECK(f.path().filename().string().find(".tiles-") == std::string::npos);

  // A directory: each given tile cut so, as `tile` cuts it, its tiles under <tile>-<x0>_<y0>.
  const std::string recut = tempDir() + "/recut";
  fs::create_directories(recut);
  std::size_t given = 0;
  for (const auto& t : fs::directory_iterator(dir)) {
    const std::string name = t.path().filename().string(), part = tempDir() + "/recut_" + name;
    ++given;
    if (runCli("--quiet tile " + t.path().string() + "/epoch1.las " + t.path().string() + "/epoch2.las --tile-size 20 -o " + part).code != 0)
      continue;
    for (const auto& c : fs::directory_iterator(part)) fs::rename(c.path(), recut + "/" + name + "-" + c.path().filename().string());
  }
  REQUIRE(runCli("--quiet train " + recut + options + " -o " + tempDir() + "/recut.dc3dcd").code == 0);
  const std::string onDir = tempDir() + "/on_dir/model.dc3dcd";
  const CliResult cutDir = runCli("train " + dir + " --tile-size 20" + options + " -o " + onDir);
  REQUIRE(cutDir.code == 0);
  CHECK(cutDir.err.find("tiles of 20 m under") != std::string::npos);
  CHECK(slurp(onDir) == slurp(tempDir() + "/recut.dc3dcd"));
  const nlohmann::json dirRecord = nlohmann::json::parse(slurp(onDir + ".json"));
  CHECK(dirRecord["config"]["cut_from"]["directory"] == dir);
  CHECK_EQ(dirRecord["config"]["cut_from"]["given_tiles"].get<std::size_t>(), given);
  CHECK(dirRecord["config"]["cut_from"]["tiles"].get<std::size_t>() > given);
  for (const auto& f : fs::directory_iterator(tempDir() + "/on_dir")) CHECK(f.path().filename().string().find(".tiles-") == std::string::npos);
  // Labels in a file are per point of the whole pair.
  const CliResult labelsFile = runCli("train " + e1 + " " + e2 + " --tile-size 40 --truth " + sim + "/truth_epoch2.txt" +
                                      options + " -o " + tempDir() + "/y.dc3dcd");
  CHECK(labelsFile.code != 0);
  CHECK(labelsFile.err.find("epoch-2 attribute") != std::string::npos);
}

TEST_CASE("run E1 E2 --tile-size: trained on the cut tiles, the pair predicted from its files into one clusters file, scored") {
  const std::string sim = simulatedPairDir(3, 80), e1 = sim + "/epoch1.las", e2 = sim + "/epoch2.las";
  // auto holds every tile, as --truth needs them held: the model of the tiles read whole.
  const std::string options = " --preset " + tinyPresetFile() + " --epochs 2 --seed 5";
  const std::string trained = tempDir() + "/run_cut_train/model.dc3dcd", run = tempDir() + "/run_cut";
  REQUIRE(runCli("--quiet train " + e1 + " " + e2 + " --tile-size 40" + options + " -o " + trained).code == 0);
  const CliResult r = runCli("run " + e1 + " " + e2 + " --tile-size 40 --truth label_ch" + options + " -o " + run +
                             " --txt " + run + "/clusters.txt");
  REQUIRE(r.code == 0);
  CHECK(r.err.find("tiles of 40 m under") != std::string::npos);
  // --truth label_ch only monitors: the same model.
  CHECK(slurp(run + "/model.dc3dcd") == slurp(trained));
  for (const auto& f : fs::directory_iterator(run)) CHECK(f.path().filename().string().find(".tiles-") == std::string::npos);
  // One clusters file in epoch 2's order, as `predict MODEL E1 E2` writes it.
  REQUIRE(runCli("--quiet predict " + trained + " " + e1 + " " + e2 + " --txt " + tempDir() + "/run_cut_predict.txt").code == 0);
  CHECK(slurp(run + "/clusters.txt") == slurp(tempDir() + "/run_cut_predict.txt"));
  const dc3dcd::PointCloud out = dc3dcd::readCloud(run + "/clusters.las");
  CHECK_EQ(out.size(), dc3dcd::readCloud(e2).size());
  CHECK(out.has("cluster_id"));
  CHECK(fs::exists(run + "/clusters_stats.json"));
  // Scored over the whole pair with one mapping, as a pair read whole is.
  const nlohmann::json report = nlohmann::json::parse(slurp(run + "/report.json"));
  REQUIRE(report["tiles"].size() == 1);
  CHECK_EQ(report["tiles"][0]["points"].get<std::size_t>(), out.size());
  CHECK(report["tiles"][0]["mIoU_ch"].get<double>() > 0);
  CHECK(r.out.find("majority mapping on epoch 2 of") != std::string::npos);
  // 0 holds the pair whole: the model of `train E1 E2`.
  const std::string whole = tempDir() + "/run_whole";
  REQUIRE(runCli("--quiet run " + e1 + " " + e2 + " --tile-size 0" + options + " -o " + whole).code == 0);
  REQUIRE(runCli("--quiet train " + e1 + " " + e2 + options + " -o " + tempDir() + "/train_whole.dc3dcd").code == 0);
  CHECK(slurp(whole + "/model.dc3dcd") == slurp(tempDir() + "/train_whole.dc3dcd"));
  CHECK(slurp(whole + "/model.dc3dcd") != slurp(trained));
  for (const char* size : {"nan", "inf"}) {
    const CliResult bad = runCli("run " + e1 + " " + e2 + " --tile-size " + size + options + " -o " + tempDir() + "/run_bad");
    CHECK(bad.code != 0);
    CHECK(bad.err.find("--tile-size") != std::string::npos);
  }
  // run DIR writes per given tile: cutting them again is refused, naming what to do instead.
  const CliResult dir = runCli("run " + cut(e1, e2, "--tile-size 40", "run_cut_dir") + " --tile-size 20" + options + " -o " +
                               tempDir() + "/run_dir_cut");
  CHECK(dir.code != 0);
  CHECK(dir.err.find("run DIR --tile-size") != std::string::npos);
}

TEST_CASE("sliver tiles: train, run and predict DIR name them; the model is the one of the directory without them") {
  // Seed 1's pair reaches y = 6519100.000 in both epochs: cut at 50 m, its 6519100 row is one tile
  // of a point per epoch, the two apart in plan (no pair to train on, nor to predict alone).
  const std::string sim = simulatedPairDir(1, 100), e1 = sim + "/epoch1.las", e2 = sim + "/epoch2.las";
  const std::string dir = cut(e1, e2, "--tile-size 50", "sliver_tiles"), apart = "842050_6519100";
  REQUIRE(dc3dcd::readCloud(dir + "/" + apart + "/epoch1.las").size() == 1);
  REQUIRE(dc3dcd::readCloud(dir + "/" + apart + "/epoch2.las").size() == 1);
  // The tiles without their slivers, the one of a point per epoch and a 4 m corner of a tile
  // (under 100 points: a sliver too, but one that can be predicted alone).
  const std::string without = tempDir() + "/sliver_tiles_without";
  fs::create_directories(without);
  for (const auto& t : fs::directory_iterator(dir))
    if (t.path().filename() != apart) fs::copy(t.path(), without + "/" + t.path().filename().string(), fs::copy_options::recursive);
  const std::string corner = dir + "/corner";
  fs::create_directories(corner);
  for (const char* epoch : {"epoch1.las", "epoch2.las"}) {
    const dc3dcd::PointCloud tile = dc3dcd::readCloud(dir + "/842000_6519000/" + epoch);
    std::vector<std::uint32_t> inside;
    for (std::size_t i = 0; i < tile.size(); ++i)
      if (tile.position(i).x() < 842004 && tile.position(i).y() < 6519004) inside.push_back(std::uint32_t(i));
    REQUIRE(inside.size() >= 10);
    REQUIRE(inside.size() < 100);
    dc3dcd::writeCloud(tile.subset(inside), corner + "/" + epoch);
  }
  const std::string options = " --preset " + tinyPresetFile() + " --epochs 1 --resident-tiles 1 --seed 5";
  const CliResult trained = runCli("train " + dir + options + " -o " + tempDir() + "/sliver.dc3dcd");
  REQUIRE(trained.code == 0);
  CHECK(trained.err.find("tile " + apart + ": 1 epoch-1 and 1 epoch-2 points, too few to train on (< ") != std::string::npos);
  CHECK(trained.err.find("tile corner: ") != std::string::npos);
  CHECK_EQ(occurrences(trained.err, "left out"), 2);
  CHECK(trained.err.find("4 tiles streamed") != std::string::npos);
  REQUIRE(runCli("--quiet train " + without + options + " -o " + tempDir() + "/without.dc3dcd").code == 0);
  CHECK(slurp(tempDir() + "/sliver.dc3dcd") == slurp(tempDir() + "/without.dc3dcd"));
  CHECK_EQ(nlohmann::json::parse(slurp(tempDir() + "/sliver.dc3dcd.json"))["config"]["inputs"].size(), std::size_t(4));
  // train --tile-size cuts the same tiles and leaves out the same sliver: the same model again.
  const CliResult cutTrained = runCli("train " + e1 + " " + e2 + " --tile-size 50" + options + " -o " + tempDir() + "/cut.dc3dcd");
  REQUIRE(cutTrained.code == 0);
  CHECK_EQ(occurrences(cutTrained.err, "left out"), 1);
  CHECK(slurp(tempDir() + "/cut.dc3dcd") == slurp(tempDir() + "/without.dc3dcd"));
  CHECK(nlohmann::json::parse(slurp(tempDir() + "/cut.dc3dcd.json"))["config"]["cut_from"]["tiles"] == 4);

  // Prediction covers every tile it can: the corner alone; the tile of two points apart is named,
  // its point without output. predict DIR and run DIR alike.
  const CliResult predicted = runCli("predict " + tempDir() + "/sliver.dc3dcd " + dir + " --txt " + tempDir() + "/sliver_pred");
  const CliResult run = runCli("run " + dir + options + " -o " + tempDir() + "/sliver_run --txt " + tempDir() + "/sliver_run/txt");
  for (const auto& [r, txt] : {std::pair{predicted, tempDir() + "/sliver_pred"}, std::pair{run, tempDir() + "/sliver_run/txt"}}) {
    REQUIRE(r.code == 0);
    CHECK(r.err.find("tile " + apart + ": 1 epoch-1 and 1 epoch-2 points, too few to predict alone (") != std::string::npos);
    CHECK(r.err.find("its epoch-2 points get no output") != std::string::npos);
    CHECK(r.out.find("predicted 5 tiles") != std::string::npos);
    CHECK(!fs::exists(txt + "/" + apart + ".txt"));
    for (const auto& t : fs::directory_iterator(without)) {
      const std::string ids = slurp(txt + "/" + t.path().filename().string() + ".txt");
      CHECK_EQ(std::size_t(std::count(ids.begin(), ids.end(), '\n')), dc3dcd::readCloud((t.path() / "epoch2.las").string()).size());
    }
    const std::string ids = slurp(txt + "/corner.txt");
    CHECK_EQ(std::size_t(std::count(ids.begin(), ids.end(), '\n')), dc3dcd::readCloud(corner + "/epoch2.las").size());
  }
  // The corner lies inside a tile: predict DIR says why the tiles are predicted each alone.
  CHECK(predicted.err.find("corner/epoch2.las overlaps") != std::string::npos);
  // Without it the tiles are one mosaic, each predicted among its neighbours' points: the
  // sliver too.
  const std::string mosaicDir = tempDir() + "/sliver_tiles_mosaic", mosaicTxt = tempDir() + "/sliver_mosaic";
  fs::copy(dir, mosaicDir, fs::copy_options::recursive);
  fs::remove_all(mosaicDir + "/corner");
  // And a sliver 5 km away, with no neighbour: alone, named, no output.
  const std::string far = mosaicDir + "/far";
  fs::create_directories(far);
  for (const char* epoch : {"epoch1.las", "epoch2.las"}) {
    dc3dcd::PointCloud c = dc3dcd::readCloud(dir + "/" + apart + "/" + epoch);
    c.setPosition(0, c.position(0) + Eigen::Vector3d(5000, 0, 0));
    dc3dcd::writeCloud(c, far + "/" + epoch);
  }
  const CliResult mosaic = runCli("predict " + tempDir() + "/sliver.dc3dcd " + mosaicDir + " --txt " + mosaicTxt);
  REQUIRE(mosaic.code == 0);
  CHECK(mosaic.err.find("tile " + apart + ": 1 epoch-1") == std::string::npos);  // predicted among its neighbours
  CHECK(mosaic.err.find("tile far: 1 epoch-1 and 1 epoch-2 points, too few to predict alone (") != std::string::npos);
  CHECK(!fs::exists(mosaicTxt + "/far.txt"));
  fs::remove_all(far);
  CHECK(mosaic.out.find("predicted 5 tiles") != std::string::npos);
  for (const auto& t : fs::directory_iterator(mosaicDir)) {
    const std::string ids = slurp(mosaicTxt + "/" + t.path().filename().string() + ".txt");
    CHECK_EQ(std::size_t(std::count(ids.begin(), ids.end(), '\n')), dc3dcd::readCloud((t.path() / "epoch2.las").string()).size());
  }
}
