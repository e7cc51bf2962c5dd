// A pair streamed from its LAS/LAZ files (workflow/streamed_pair.h) against the same pair read
// whole, its 10 input features computed whole, then cut (cloud/pair_tiles.h): the same tiles, the
// same points in each window, the same features and, tile by tile, the same clusters.
#include <map>
#include <set>

#include "../data/synthetic_scene.h"
#include "../train/tiny_network.h"
#include "common/error.h"
#include "dl_workflow/dc3dcd_job.h"
#include "io/cloud_io.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/streamed_pair.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

ModelConfig tinyConfig() {
  ModelConfig c = test::tinyNetworkConfig();
  c.network.inputFeatures = true;
  c.data.batchSize = 3;
  return c;
}

// The scene written as `e1.<ext>`, `e2.<ext>`; epoch 2 carries its point's index (point_id).
std::pair<std::string, std::string> writeScene(const std::string& ext) {
  test::SceneOptions o;
  o.size = 110;
  o.density = 1.5;
  o.buildings = 14;
  EpochPair pair = test::syntheticCity(o);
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

// Per point of the whole pair's epoch 2, its cluster predicted tile by tile from the stream;
// `featureDiffers` counts the window points whose f0..f9 differ from the whole pair's.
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
      for (int f = 0; f < kHandCraftedFeatures; ++f) {
        const std::string name = "f" + std::to_string(f);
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

// The same from the whole pair cut (what predict --tile-size did before streaming).
std::vector<std::int32_t> predictCut(ChangeSegmentationModel& model, const EpochPair& whole, double size) {
  std::vector<std::int32_t> cluster(whole.epoch2().size(), -1);
  for (const PlanTile& tile : planTiles(whole, size)) {
    std::vector<std::uint32_t> source;
    TrainingData data = tilePredictionData(whole, tile, model.config(), {"e1", "e2", tile.name}, noProgress(), &source);
    const PredictJobResult r = runPredictJob(model, data, PredictOutputs{}, nlohmann::json::object());
    for (std::size_t j = 0; j < source.size(); ++j) cluster[source[j]] = r.tiles[0].cluster[j];
  }
  return cluster;
}

std::size_t differences(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

}  // namespace

TEST_CASE("streamed tiles: LAS and LAZ windows hold the whole pair's points and features, and give its clusters under two tilings") {
  const ModelConfig config = tinyConfig();
  ChangeSegmentationModel model(config, 4);
  for (const char* ext : {"las", "laz"}) {
    const auto [p1, p2] = writeScene(ext);
    REQUIRE(StreamedPair::canStream(p1, p2));
    EpochPair whole = loadEpochPair(p1, p2);
    REQUIRE(ensureFeatureChannels(whole, {}));
    const std::vector<std::int32_t> reference = predictCut(model, whole, 30);
    const std::set<std::int32_t> used(reference.begin(), reference.end());
    REQUIRE(used.size() >= 3);  // a prediction with something to get wrong
    for (const double size : {30.0, 45.0}) {
      const StreamedPair stream(p1, p2, size, true);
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
