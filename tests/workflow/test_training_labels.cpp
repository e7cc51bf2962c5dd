// The labels supervised steps learn from (workflow/training_labels.h): a labels file, an epoch-2
// attribute, a directory of per-tile labels, a mapping JSON with its clusters file, a studio
// session (its clusters file and cluster_margin); unnamed clusters and 255 have no label; every
// malformed input is one Error naming the file.
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "review/cluster_statistics.h"
#include "review/review_session.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/training_labels.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  EpochPair pair;
  PairFiles files;
  std::vector<std::int32_t> truth, clusters;  // clusters: label_ch * 10 + i % 4
  std::string clustersPath;                   // epoch 2 with cluster_id and cluster_margin
};

const Fixture& fixture() {
  static const Fixture f = [] {
    setLogLevel(LogLevel::Error);
    CitySimOptions o;
    o.size = 50;
    o.seed = 4;
    SimulatedPair sim = simulateCityPair(o);
    const std::string dir = test::tempDir();
    Fixture x{EpochPair(std::move(sim.epoch1), std::move(sim.epoch2), dir + "/e1.las", dir + "/e2.las"),
              {dir + "/e1.las", dir + "/e2.las", "e2"}, {}, {}, dir + "/clusters.las"};
    x.truth = integerValues(x.pair.epoch2(), attr::ChangeLabel);
    std::vector<float> margin;
    for (std::size_t i = 0; i < x.truth.size(); ++i) {
      x.clusters.push_back(x.truth[i] * 10 + std::int32_t(i % 4));
      margin.push_back(float(i % 4));
    }
    writeCloud(x.pair.epoch1(), x.files.epoch1);
    writeCloud(x.pair.epoch2(), x.files.epoch2);
    PointCloud c = x.pair.epoch2();
    addClusterChannel(c, x.clusters);
    c.add("cluster_margin", margin, "margin");
    writeCloud(c, x.clustersPath);
    return x;
  }();
  return f;
}

TrainingLabels read(const LabelOptions& o) {
  const Fixture& f = fixture();
  return readTrainingLabels(o, {f.files}, {&f.pair});
}

}  // namespace

TEST_CASE("labels: a file, an attribute, a directory give the class index of every point") {
  const Fixture& f = fixture();
  const std::string dir = test::tempDir();
  std::vector<std::int32_t> ids = f.truth;
  ids[0] = 255;  // no label
  writePerPointValues(dir + "/labels.txt", ids);
  LabelOptions o;
  o.labels = dir + "/labels.txt";
  TrainingLabels l = read(o);
  CHECK_EQ(l.kind, std::string("labels-file"));
  REQUIRE(l.tiles.size() == 1);
  CHECK_EQ(l.tiles[0].classIndex[0], -1);
  for (std::size_t i = 1; i < ids.size(); ++i) CHECK_EQ(l.tiles[0].classIndex[i], f.truth[i]);  // urb3dcd: id = index
  CHECK_EQ(l.labelledPoints(), std::int64_t(ids.size()) - 1);
  o.labels = "label_ch";
  l = read(o);
  CHECK_EQ(l.kind, std::string("attribute"));
  CHECK_EQ(l.labelledPoints(), std::int64_t(ids.size()));
  fs::create_directories(dir + "/perTile");
  writePerPointValues(dir + "/perTile/e2.txt", f.truth);
  o.labels = dir + "/perTile";
  l = read(o);
  CHECK_EQ(l.kind, std::string("labels-dir"));
  CHECK(l.tiles[0].classIndex == f.truth);
  CHECK(l.tiles[0].cluster.empty());
}

TEST_CASE("labels: a mapping with its clusters file; unnamed clusters have none; margins come along") {
  const Fixture& f = fixture();
  const std::string dir = test::tempDir();
  std::ofstream(dir + "/mapping.json") << R"({"schema": "urb3dcd", "mapping": {"10": 1, "11": 1, "0": 0, "30": 2}})";
  LabelOptions o;
  o.labels = dir + "/mapping.json";
  CHECK_THROWS_WITH(read(o), "--clusters");
  o.clusters = f.clustersPath;
  const TrainingLabels l = read(o);
  CHECK_EQ(l.kind, std::string("mapping"));
  REQUIRE(l.mapping.has_value());
  const PointLabels& p = l.tiles[0];
  REQUIRE(p.margin.size() == f.clusters.size());
  for (std::size_t i = 0; i < f.clusters.size(); ++i) {
    const std::int32_t c = f.clusters[i];
    const int expected = c == 10 || c == 11 ? 1 : c == 0 ? 0 : c == 30 ? 2 : -1;
    CHECK_EQ(p.classIndex[i], expected);
    CHECK_EQ(p.cluster[i], c);
    CHECK_EQ(p.margin[i], float(i % 4));
  }
  // A column of cluster ids works too (no margins then).
  writePerPointValues(dir + "/ids.txt", f.clusters);
  o.clusters = dir + "/ids.txt";
  CHECK(read(o).tiles[0].margin.empty());
  std::ofstream(dir + "/none.json") << R"({"schema": "urb3dcd", "mapping": {"9999": 1}})";
  o.labels = dir + "/none.json";
  CHECK_THROWS_WITH(read(o), "no point belongs to a named cluster");
}

TEST_CASE("labels: a studio session names its clusters file, relative to itself") {
  const Fixture& f = fixture();
  const std::string dir = test::tempDir() + "/session";
  fs::create_directories(dir);
  fs::copy_file(f.clustersPath, dir + "/clusters.las", fs::copy_options::overwrite_existing);
  const std::string path = dir + "/e2.session.json";
  fs::remove(path);
  {
    ReviewSession s = ReviewSession::create({f.files.epoch1, f.files.epoch2, "clusters.las", "cluster_id"},
                                            ClassSchema::urb3dcd(), computeClusterStatistics(f.pair, f.clusters), path);
    s.assignBatch({10, 11, 12, 13}, 1);
    s.assign(0, 0);
  }
  LabelOptions o;
  o.labels = path;
  const TrainingLabels l = read(o);
  CHECK_EQ(l.kind, std::string("session"));
  std::int64_t named = 0;
  for (std::size_t i = 0; i < f.clusters.size(); ++i) {
    const std::int32_t c = f.clusters[i];
    const int expected = c >= 10 && c <= 13 ? 1 : c == 0 ? 0 : -1;
    CHECK_EQ(l.tiles[0].classIndex[i], expected);
    named += expected >= 0;
  }
  CHECK_EQ(l.labelledPoints(), named);
  CHECK(!l.tiles[0].margin.empty());
}

TEST_CASE("labels errors: wrong count, unknown class id, no attribute, a file for tiles") {
  const Fixture& f = fixture();
  const std::string dir = test::tempDir();
  writePerPointValues(dir + "/short.txt", std::vector<std::int32_t>(10, 1));
  LabelOptions o;
  o.labels = dir + "/short.txt";
  CHECK_THROWS_WITH(read(o), "short.txt: 10 labels for");
  std::vector<std::int32_t> ids = f.truth;
  ids[5] = 9;
  writePerPointValues(dir + "/nine.txt", ids);
  o.labels = dir + "/nine.txt";
  CHECK_THROWS_WITH(read(o), "nine.txt: point 5 has class id 9");
  o.labels = "no_such_attribute";
  CHECK_THROWS_WITH(read(o), "no such attribute in epoch 2");
  writePerPointValues(dir + "/unlabelled.txt", std::vector<std::int32_t>(f.truth.size(), 255));
  o.labels = dir + "/unlabelled.txt";
  CHECK_THROWS_WITH(read(o), "no point has a class label");
  o.labels = dir + "/nine.txt";
  CHECK_THROWS_WITH(readTrainingLabels(o, {f.files, f.files}, {&f.pair, &f.pair}), "for one pair");
}
