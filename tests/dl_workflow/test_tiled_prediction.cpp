// A pair cut into tiles with buffers (cloud/pair_tiles.h, predictionBuffer): the tile grid, the
// parts of a job array, and seamless prediction — the same points get the same clusters whether
// the pair is predicted whole or tile by tile, under two different tilings. Streamed from its
// LAS/LAZ files (workflow/streamed_pair.h), the same tiles, the same points in each window, the
// same features and the same clusters as the pair read whole, featured whole, then cut.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "../data/synthetic_scene.h"
#include "../train/tiny_network.h"
#include "common/error.h"
#include "common/log.h"
#include "dl_workflow/dc3dcd_job.h"
#include "features/change_context.h"
#include "io/cloud_io.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/streamed_pair.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// The tiny network on the 10 input features (the scene carries f0..f9) and the change context
// (computed on the whole pair, or on a streamed window's margin), batches of 3.
ModelConfig tinyConfig() {
  ModelConfig c = test::tinyNetworkConfig();
  c.network.inputFeatures = true;
  c.network.changeContext = true;
  c.data.batchSize = 3;
  return c;
}

// `handCrafted`: f0..f9 carried (stand-ins); otherwise the features are to be computed.
EpochPair scene(bool handCrafted = true) {
  test::SceneOptions o;
  o.size = 110;
  o.density = 1.5;
  o.buildings = 14;
  o.handCrafted = handCrafted;
  return test::syntheticCity(o);
}

// Per point of the whole pair's epoch 2, its cluster, predicted tile by tile (tiles of `size`).
std::vector<std::int32_t> predictTiled(ChangeSegmentationModel& model, const EpochPair& whole, double size) {
  std::vector<std::int32_t> cluster(whole.epoch2().size(), -1);
  for (const PlanTile& tile : planTiles(whole, size)) {
    std::vector<std::uint32_t> source;
    TrainingData data = tilePredictionData(whole, tile, model.config(), {"e1", "e2", tile.name}, noProgress(), &source);
    const PredictJobResult r = runPredictJob(model, data, PredictOutputs{}, nlohmann::json::object());
    REQUIRE(r.tiles[0].cluster.size() == source.size());
    for (std::size_t j = 0; j < source.size(); ++j) {
      CHECK_EQ(cluster[source[j]], -1);  // in one core only
      cluster[source[j]] = r.tiles[0].cluster[j];
    }
  }
  return cluster;
}

// A wire 30 m above the scene across its middle, a point every 6 m: each wire point's 10 nearest
// neighbours are wire points up to 30 m away, past any window's first margin.
void addWire(PointCloud& epoch) {
  Eigen::Vector3f lo = epoch.offsetAt(0), hi = lo;
  for (std::size_t i = 0; i < epoch.size(); ++i) lo = lo.cwiseMin(epoch.offsetAt(i)), hi = hi.cwiseMax(epoch.offsetAt(i));
  const std::size_t n = std::size_t((hi.x() - lo.x() - 2) / 6);
  std::vector<std::uint32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = std::uint32_t(i);
  PointCloud wire = epoch.subset(ids);  // the channels of the epoch's first points
  for (std::size_t i = 0; i < n; ++i) {
    wire.positionVector()[3 * i] = lo.x() + 1.0f + 6.0f * float(i);
    wire.positionVector()[3 * i + 1] = 0.5f * (lo.y() + hi.y()) + 0.3f;
    wire.positionVector()[3 * i + 2] = hi.z() + 30.0f;
  }
  epoch.append(wire, ids);
}

// The scene written as `e1.<ext>`, `e2.<ext>`; epoch 2 carries its point's index (point_id).
std::pair<std::string, std::string> writeScene(const std::string& ext, bool wire = false) {
  EpochPair pair = scene(false);
  if (wire) addWire(pair.epoch2());
  std::vector<std::uint32_t> id(pair.epoch2().size());
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = std::uint32_t(i);
  pair.epoch2().add<std::uint32_t>("point_id", id);
  const std::string dir = test::tempDir() + "/";
  const std::pair<std::string, std::string> paths{dir + "e1." + ext, dir + "e2." + ext};
  writeCloud(pair.epoch1(), paths.first);
  writeCloud(pair.epoch2(), paths.second);
  return paths;
}

std::vector<std::uint32_t> pointIds(const PointCloud& c) {
  std::vector<std::uint32_t> out;
  for (const std::int32_t v : integerValues(c, "point_id")) out.push_back(std::uint32_t(v));
  return out;
}

// The epoch-2 points of the stream's windows (tiles without buffers) whose f0..f9 differ from the
// whole pair's; `compared` counts the points seen.
std::size_t windowFeatureDifferences(const StreamedPair& stream, const EpochPair& whole, std::size_t& compared) {
  std::size_t differs = 0;
  for (const PlanTile& tile : stream.tiles()) {
    const EpochPair window = stream.window(tile, 0);
    const std::vector<std::uint32_t> ids = pointIds(window.epoch2());
    for (std::size_t i = 0; i < ids.size(); ++i, ++compared)
      for (int f = 0; f < kHandCraftedFeatures; ++f) {
        const std::string name = "f" + std::to_string(f);
        if (window.epoch2().attribute(name).value(i) != whole.epoch2().attribute(name).value(ids[i])) {
          ++differs;
          break;
        }
      }
  }
  return differs;
}

// Per point of the whole pair's epoch 2, its cluster predicted tile by tile from the stream;
// `featureDiffers` counts the window points whose inputs (f0..f9, the change context) differ from
// the whole pair's.
std::vector<std::int32_t> predictStreamed(ChangeSegmentationModel& model, const EpochPair& whole,
                                          const StreamedPair& stream, std::size_t& featureDiffers) {
  std::vector<std::int32_t> cluster(whole.epoch2().size(), -1);
  const double buffer = predictionBuffer(model.config());
  for (const PlanTile& tile : stream.tiles()) {
    const EpochPair window = stream.window(tile, buffer);
    // The window's epoch 2 is the whole pair's cut: the same points, in file order, same offsets.
    const CutTile cut = cutTile(whole, tile, buffer);
    const std::vector<std::uint32_t> ids = pointIds(window.epoch2());
    CHECK_EQ(ids.size(), cut.source2.size());
    REQUIRE(ids == cut.source2);
    CHECK_EQ(window.epoch1().size(), cut.pair.epoch1().size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      REQUIRE(window.epoch2().offsetAt(i) == whole.epoch2().offsetAt(ids[i]));
      std::vector<std::string> inputs;
      for (int f = 0; f < kHandCraftedFeatures; ++f) inputs.push_back(featureName(f));
      const ChangeContextOptions context = model.config().network.changeContextOptions();
      for (int c = 0; c < kChangeContextFeatures && hasChangeContextChannels(whole.epoch2(), context); ++c)
        inputs.push_back(changeContextName(c, context));
      for (const std::string& name : inputs) {
        if (window.epoch2().attribute(name).value(i) != whole.epoch2().attribute(name).value(ids[i])) {
          ++featureDiffers;
          break;
        }
      }
    }
    std::vector<std::uint32_t> source;
    TrainingData data = tilePredictionData(window, tile, model.config(), {"e1", "e2", tile.name}, noProgress(), &source);
    const PredictJobResult r = runPredictJob(model, data, PredictOutputs{}, nlohmann::json::object());
    REQUIRE(r.tiles[0].cluster.size() == source.size());
    for (std::size_t j = 0; j < source.size(); ++j) {
      const std::uint32_t i = ids[source[j]];
      CHECK_EQ(cluster[i], -1);  // in one core only
      cluster[i] = r.tiles[0].cluster[j];
    }
  }
  return cluster;
}

std::size_t differences(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

}  // namespace

TEST_CASE("tile grid: aligned on multiples of the size, every epoch-2 point in one core, buffers around") {
  const EpochPair pair = scene();
  const std::vector<PlanTile> tiles = planTiles(pair, 40);
  REQUIRE(tiles.size() >= 9);
  std::set<std::string> names;
  std::size_t cores = 0;
  for (const PlanTile& t : tiles) {
    CHECK_EQ(std::fmod(t.x0, 40.0), 0.0);
    CHECK_EQ(std::fmod(t.y0, 40.0), 0.0);
    names.insert(t.name);
    const CutTile cut = cutTile(pair, t, 12);
    CHECK(cut.pair.origin() == pair.origin());  // the same offsets as in the whole pair
    CHECK(cut.pair.epoch2().size() > cut.core2.size());  // a buffer around the core
    CHECK(std::is_sorted(cut.core2.begin(), cut.core2.end()));
    for (std::size_t k = 0; k < 3 && k < cut.core2.size(); ++k) {
      const std::uint32_t i = cut.core2[k];
      CHECK(cut.pair.epoch2().offsetAt(i) == pair.epoch2().offsetAt(cut.source2[i]));
    }
    cores += cut.core2.size();
  }
  CHECK_EQ(names.size(), tiles.size());
  CHECK_EQ(cores, pair.epoch2().size());
  CHECK_EQ(tiles[0].name, std::to_string(std::int64_t(tiles[0].x0)) + "_" + std::to_string(std::int64_t(tiles[0].y0)));
  CHECK_THROWS_WITH(planTiles(pair, 0), "tile size must be > 0");
}

TEST_CASE("tile parts: I/N round-robin, the parts partition the tiles; bad parts are usage errors") {
  std::vector<int> seen(10, 0);
  for (int part = 1; part <= 3; ++part)
    for (std::size_t t : tilesOfPart(10, part, 3)) ++seen[t];
  CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  CHECK((tilesOfPart(10, 2, 3) == std::vector<std::size_t>{1, 4, 7}));
  CHECK(tilesOfPart(2, 3, 3).empty());
  CHECK((parseTilePart("3/10") == std::pair<int, int>{3, 10}));
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "1/3x", ""})
    CHECK_THROWS_WITH(parseTilePart(bad), "expected I/N");
}

TEST_CASE("seamless tiles: predicted whole or under two tilings, every point gets the same cluster") {
  const ModelConfig config = tinyConfig();
  EpochPair whole = scene();
  ensureNetworkInputs(whole, config.network);
  ChangeSegmentationModel model(config, 4);
  CHECK_EQ(predictionBuffer(config), 24.0);  // max(16, 8 + 14.14) + 1.41, rounded up
  std::vector<EpochPair> one;
  one.push_back(whole);
  TrainingData data = trainingDataFromPairs(std::move(one), {{"e1", "e2", "whole"}}, config);
  const std::vector<std::int32_t> reference =
      runPredictJob(model, data, PredictOutputs{}, nlohmann::json::object()).tiles[0].cluster;
  const std::set<std::int32_t> used(reference.begin(), reference.end());
  REQUIRE(used.size() >= 3);  // a prediction with something to get wrong
  const std::vector<std::int32_t> a = predictTiled(model, whole, 30), b = predictTiled(model, whole, 45);
  CHECK_EQ(differences(a, reference), std::size_t(0));
  CHECK_EQ(differences(b, reference), std::size_t(0));
}

// A cut tile's prediction runs only the grid cylinders that hold a core point: its core points
// are covered as often as by every cylinder of the window, and the buffer's cylinders are spared.
TEST_CASE("seamless tiles: a tile runs the cylinders of its core points, not those of its buffer alone") {
  const ModelConfig config = tinyConfig();
  EpochPair whole = scene();
  ensureNetworkInputs(whole, config.network);
  std::size_t spared = 0, all = 0;
  for (const PlanTile& tile : planTiles(whole, 30)) {
    const TrainingData data = tilePredictionData(whole, tile, config, {"e1", "e2", tile.name});
    const DatasetTile& t = data.dataset->tile(0);
    std::vector<char> core(t.dl0Second.size(), 0);
    for (const std::uint32_t i : data.core2[0]) core[t.voxelOfRaw2[i]] = 1;
    std::vector<std::size_t> kept;
    const std::vector<std::uint16_t> full = data.dataset->gridCoverCounts(0), mine = data.dataset->gridCoverCounts(0, core, kept);
    for (std::size_t v = 0; v < core.size(); ++v)
      if (core[v]) CHECK_EQ(mine[v], full[v]);
    CHECK(std::is_sorted(kept.begin(), kept.end()));  // the grid's spatial order
    all += data.dataset->gridCylinders().size();
    spared += data.dataset->gridCylinders().size() - kept.size();
  }
  CHECK(spared * 5 >= all);  // 30 m tiles with 24 m buffers: most of a window is buffer
}

TEST_CASE("streamed tiles: LAS and LAZ windows hold the whole pair's points and features, and give its clusters under two tilings") {
  const ModelConfig config = tinyConfig();
  ChangeSegmentationModel model(config, 4);
  for (const char* ext : {"las", "laz"}) {
    const auto [p1, p2] = writeScene(ext);
    REQUIRE(StreamedPair::canStream(p1, p2));
    EpochPair whole = loadEpochPair(p1, p2);
    ensureNetworkInputs(whole, config.network);
    REQUIRE(hasChangeContextChannels(whole.epoch2(), config.network.changeContextOptions()));
    const std::vector<std::int32_t> reference = predictTiled(model, whole, 30);
    const std::set<std::int32_t> used(reference.begin(), reference.end());
    REQUIRE(used.size() >= 3);  // a prediction with something to get wrong
    for (const double size : {30.0, 45.0}) {
      StreamedPair stream(p1, p2, size, true);
      stream.setChangeContext(true, config.network.changeContextOptions());
      CHECK(stream.origin() == whole.origin());
      std::vector<std::string> names, wholeNames;
      for (const PlanTile& t : stream.tiles()) names.push_back(t.name);
      for (const PlanTile& t : planTiles(whole, size)) wholeNames.push_back(t.name);
      CHECK(names == wholeNames);
      std::size_t featureDiffers = 0;
      const std::vector<std::int32_t> streamed = predictStreamed(model, whole, stream, featureDiffers);
      CHECK_EQ(featureDiffers, std::size_t(0));
      CHECK_EQ(differences(streamed, reference), std::size_t(0));
    }
  }
}

TEST_CASE("streamed tiles: DTMs built in strips of rows narrower than the raster give the whole pair's features") {
  // A 4 m SMRF window (a 16-row halo) and 10-row strips: the 110 m scene's surfaces are built in
  // 11 strips, each filtered with its own halo, and must equal those of the pair featured whole.
  FeatureOptions o;
  o.dtm.smrf.window = 4;
  o.dtm.smrf.stripRows = 10;
  const auto [p1, p2] = writeScene("las");
  EpochPair whole = loadEpochPair(p1, p2);
  REQUIRE(ensureFeatureChannels(whole, o));
  const StreamedPair stream(p1, p2, 45, true, o);
  std::size_t compared = 0;
  const std::size_t differs = windowFeatureDifferences(stream, whole, compared);
  CHECK_EQ(compared, whole.epoch2().size());
  CHECK_EQ(differs, std::size_t(0));
}

TEST_CASE("streamed tiles: points whose neighbours pass the window's margin (a wire above the scene) get the whole pair's features") {
  const auto [p1, p2] = writeScene("las", true);
  EpochPair whole = loadEpochPair(p1, p2);
  REQUIRE(ensureFeatureChannels(whole, FeatureOptions{}));
  const StreamedPair stream(p1, p2, 45, true);
  std::size_t widened = 0, compared = 0;
  setLogSink([&](LogLevel, const std::string& m) { widened += m.find("neighbours reach beyond the window") != std::string::npos; });
  const std::size_t differs = windowFeatureDifferences(stream, whole, compared);
  setLogSink(nullptr);
  CHECK(widened >= 2);  // the wire crosses the tiles: the margin doubled in more than one
  CHECK_EQ(compared, whole.epoch2().size());
  CHECK_EQ(differs, std::size_t(0));
}

TEST_CASE("streamed tiles: what cannot be streamed is said, naming the file") {
  const auto [p1, p2] = writeScene("las");
  const std::string ply = test::tempDir() + "/e2.ply";
  writeCloud(readCloud(p2), ply);
  CHECK(!StreamedPair::canStream(p1, ply));
  // An epoch without points.
  PointCloud empty = readCloud(p2).subset({});
  const std::string none = test::tempDir() + "/none.las";
  writeCloud(empty, none);
  CHECK_THROWS_WITH(StreamedPair(p1, none, 30, true), "none.las");
}

namespace {

// `pair` written as tile files of `size` m without buffer (every point in one tile, in the
// pair's order), the grid's order: a campaign given as tiles. Returns each epoch's files.
std::pair<std::vector<std::string>, std::vector<std::string>> writeTiles(const EpochPair& pair, double size) {
  std::pair<std::vector<std::string>, std::vector<std::string>> files;
  const std::string dir = test::tempDir() + "/tiles" + std::to_string(int(size)) + "/";
  std::filesystem::create_directories(dir);
  for (const PlanTile& tile : planTiles(pair, size)) {
    const CutTile cut = cutTile(pair, tile, 0);
    files.first.push_back(dir + tile.name + "_e1.las");
    files.second.push_back(dir + tile.name + "_e2.las");
    writeCloud(cut.pair.epoch1(), files.first.back());
    writeCloud(cut.pair.epoch2(), files.second.back());
  }
  return files;
}

}  // namespace

// On this scene bit for bit; in general but for float sums over the points in the mosaic's order
// (a few points in 10 000 of a simulated pair, e2e_cli_tile).
TEST_CASE("a campaign given as tiles: each predicted among its neighbours' points gets the whole pair's clusters, under two tilings") {
  const ModelConfig config = tinyConfig();
  ChangeSegmentationModel model(config, 4);
  const auto [p1, p2] = writeScene("las");
  const EpochPair raw = loadEpochPair(p1, p2);
  EpochPair whole = raw;
  ensureNetworkInputs(whole, config.network);
  const std::vector<std::int32_t> reference = predictTiled(model, whole, 30);
  const double buffer = predictionBuffer(config);
  for (const double size : {30.0, 55.0}) {
    const auto [files1, files2] = writeTiles(raw, size);
    REQUIRE(files2.size() >= 4);
    REQUIRE(StreamedPair::canStream(files1, files2));
    StreamedPair mosaic(files1, files2, 0, true);
    mosaic.setChangeContext(true, config.network.changeContextOptions());
    CHECK(mosaic.tiles().empty());
    std::vector<std::int32_t> cluster(whole.epoch2().size(), -1);
    for (std::size_t t = 0; t < files2.size(); ++t) {
      std::vector<std::uint32_t> core2;
      EpochPair window = mosaic.fileWindow(t, "tile" + std::to_string(t), buffer, core2);
      const std::vector<std::uint32_t> ids = pointIds(window.epoch2());
      // Its core is its own file's points, all of them, in file order.
      const std::vector<std::uint32_t> own = pointIds(readCloud(files2[t]));
      REQUIRE(core2.size() == own.size());
      for (std::size_t j = 0; j < own.size(); ++j) CHECK_EQ(ids[core2[j]], own[j]);
      CHECK(window.epoch2().size() > core2.size() || files2.size() == 1);  // neighbours' points around it
      TrainingData data = windowPredictionData(std::move(window), core2, config, {"e1", "e2", "tile"});
      const PredictJobResult r = runPredictJob(model, data, PredictOutputs{}, nlohmann::json::object());
      REQUIRE(r.tiles[0].cluster.size() == core2.size());
      for (std::size_t j = 0; j < core2.size(); ++j) {
        CHECK_EQ(cluster[ids[core2[j]]], -1);  // in one tile only
        cluster[ids[core2[j]]] = r.tiles[0].cluster[j];
      }
    }
    CHECK_EQ(differences(cluster, reference), std::size_t(0));
  }
}

TEST_CASE("a campaign given as tiles: files that cannot be one cloud are said, naming the file") {
  const auto [p1, p2] = writeScene("las");
  const EpochPair raw = loadEpochPair(p1, p2);
  auto [files1, files2] = writeTiles(raw, 55);
  REQUIRE(files2.size() >= 2);
  PointCloud other = readCloud(files2[1]);
  other.add<std::uint32_t>("extra_channel", std::vector<std::uint32_t>(other.size(), 7));
  writeCloud(other, files2[1]);
  const auto refused = [](const std::vector<std::string>& f1, const std::vector<std::string>& f2, const std::string& file,
                          const std::string& why) {
    try {
      StreamedPair mosaic(f1, f2, 0, true);
      CHECK(false);  // not reached
    } catch (const MosaicMismatch& e) {
      CHECK(std::string(e.what()).find(file) != std::string::npos);
      CHECK(std::string(e.what()).find(why) != std::string::npos);
    }
  };
  refused(files1, files2, files2[1], "channels");
  // A tile with a buffer: its points overlap its neighbours'.
  writeCloud(readCloud(files2[0]), files2[1]);
  const CutTile buffered = cutTile(raw, planTiles(raw, 55)[0], 10);
  writeCloud(buffered.pair.epoch2(), files2[0]);
  refused(files1, files2, "overlaps", "tiles with buffers");
}

namespace {

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The points of two clouds differ in nothing but cluster_margin, and in that by float rounding.
void checkSameButMargins(const PointCloud& a, const PointCloud& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.attributes().size() == b.attributes().size());
  for (std::size_t i = 0; i < a.size(); ++i) REQUIRE(a.offsetAt(i) == b.offsetAt(i));
  for (std::size_t k = 0; k < a.attributes().size(); ++k) {
    const AttributeChannel &x = a.attributes()[k], &y = b.attributes()[k];
    REQUIRE(x.name() == y.name());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      // A margin is a difference of two sums of tens of float log-probabilities (6.6e-4 apart
      // at worst on this scene).
      differ += x.name() == "cluster_margin" || x.name() == "change_confidence"
                    ? !(std::abs(x.value(i) - y.value(i)) <= 2e-3)
                    : x.value(i) != y.value(i);
    CHECK_EQ(differ, std::size_t(0));
  }
}

// Two JSON values equal but for numbers within a relative 1e-9 (sums of a tile's points taken in
// another order); `where` names the first difference.
bool nearlySame(const nlohmann::json& a, const nlohmann::json& b, std::string& where, const std::string& at = "") {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (std::abs(x - y) <= 1e-9 * std::max({1.0, std::abs(x), std::abs(y)})) return true;
  } else if (a.type() == b.type() && (a.is_object() || a.is_array()) && a.size() == b.size()) {
    if (a.is_object()) {
      for (auto it = a.begin(); it != a.end(); ++it)
        if (!b.contains(it.key()) || !nearlySame(it.value(), b.at(it.key()), where, at + "/" + it.key())) return false;
    } else {
      for (std::size_t i = 0; i < a.size(); ++i)
        if (!nearlySame(a[i], b[i], where, at + "/" + std::to_string(i))) return false;
    }
    return true;
  } else if (a == b) {
    return true;
  }
  if (where.empty()) where = at + ": " + a.dump().substr(0, 80) + " against " + b.dump().substr(0, 80);
  return false;
}

}  // namespace

// A given tile too large for one window (predict DIR's tiles of many millions of points): cell by
// cell, each cell with its own buffer, written as it comes, the same outputs as the tile in one
// window: the points in the file's order, their clusters and text column; the statistics but for
// the order of their sums; the margins but for float rounding (a cell's cylinders go through the
// network in other batches).
namespace {

// The tiny network with a classifier head over 3 classes (a supervised model: a change map).
ModelConfig tinyClassifier() {
  ModelConfig c = tinyConfig();
  c.network.head = HeadKind::Classifier;
  c.network.clusters = 3;
  c.classes = R"({"name": "scene", "classes": [{"id": 0, "name": "unchanged"}, {"id": 1, "name": "new building"},
                  {"id": 2, "name": "demolition"}]})";
  return c;
}

// The report or statistics of a prediction without its run record (a supervised map's record
// carries the time it was made) and the path of its map.
nlohmann::json withoutRun(nlohmann::json j) {
  j.erase("run");
  j.erase("change_map");
  return j;
}

void checkCellsAsOneWindow(const ModelConfig& config, const std::string& name) {
  ChangeSegmentationModel model(config, 4);
  const auto [p1, p2] = writeScene("las");
  const auto [files1, files2] = writeTiles(loadEpochPair(p1, p2), 55);
  StreamedPair mosaic(files1, files2, 0, true);
  mosaic.setChangeContext(true, config.network.changeContextOptions());
  const std::string dir = test::tempDir() + "/cells-" + name + "/";
  std::filesystem::create_directories(dir);
  const nlohmann::json record = {{"command", "predict"}, {"seed", 1}};
  std::size_t cellCount = 0;
  for (std::size_t t = 0; t < files2.size(); ++t) {
    const PairFiles f{files1[t], files2[t], "tile" + std::to_string(t)};
    const PredictOutputs whole{dir + f.name + "_whole.las", dir + f.name + "_whole.txt", dir + f.name + "_whole.json"};
    const PredictOutputs cells{dir + f.name + "_cells.las", dir + f.name + "_cells.txt", dir + f.name + "_cells.json"};
    std::vector<std::uint32_t> core2;
    EpochPair window = mosaic.fileWindow(t, f.name, predictionBuffer(config), core2);
    TrainingData data = windowPredictionData(std::move(window), core2, config, f);
    const PredictJobResult one = runPredictJob(model, data, whole, record);
    const std::vector<StreamedPair::FileCell> plan = mosaic.fileCells(t, 20);
    cellCount += plan.size();
    std::size_t points = 0;
    for (const StreamedPair::FileCell& c : plan) points += c.points;
    CHECK_EQ(points, mosaic.filePoints2(t));
    CHECK_EQ(core2.size(), mosaic.filePoints2(t));
    const PredictJobResult split = predictFileInCells(model, mosaic, t, f, 20, cells, record);
    REQUIRE(split.tiles[0].cluster.size() == one.tiles[0].cluster.size());
    CHECK(split.tiles[0].cluster == one.tiles[0].cluster);
    CHECK_EQ(split.tiles[0].uncoveredPoints, one.tiles[0].uncoveredPoints);
    std::string where;
    CHECK(nearlySame(withoutRun(split.stats[0]), withoutRun(one.stats[0]), where));
    CHECK(nearlySame(withoutRun(nlohmann::json::parse(fileBytes(cells.statsPath))),
                     withoutRun(nlohmann::json::parse(fileBytes(whole.statsPath))), where));
    if (!where.empty()) std::printf("statistics differ at %s\n", where.c_str());
    CHECK(fileBytes(cells.textPath) == fileBytes(whole.textPath));
    const PointCloud written = readCloud(cells.cloudPath);
    checkSameButMargins(written, readCloud(whole.cloudPath));  // covered too
    CHECK(written.header().vlrs.size() == readCloud(whole.cloudPath).header().vlrs.size());
    // The points are the file's, in its order.
    CHECK(pointIds(written) == pointIds(readCloud(files2[t])));
  }
  CHECK(cellCount >= 3 * files2.size());  // tiles of 55 m (and the edge's) in cells of 20 m
}

}  // namespace

TEST_CASE("a given tile predicted cell by cell writes what it writes predicted in one window") {
  checkCellsAsOneWindow(tinyConfig(), "dc3dcd");
}

// A supervised model's change map, cell by cell: the same classes, report and map.
TEST_CASE("a supervised model's change map predicted cell by cell is its one window's") {
  checkCellsAsOneWindow(tinyClassifier(), "supervised");
}
