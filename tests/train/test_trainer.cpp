// The DC3DCD trainer on a tiny synthetic pair with a tiny network: votes, the per-epoch log,
// learning-rate decay, checkpoint → resume equal to the uninterrupted run, cancel mid-epoch,
// clear errors for bad set-ups.
#include <filesystem>
#include <set>

#include "../data/synthetic_scene.h"
#include "tiny_network.h"
#include "common/error.h"
#include "eval/clustering_metrics.h"
#include "features/change_context.h"
#include "testing.h"
#include "train/deep_cluster_trainer.h"
#include "train/pseudo_label_votes.h"
#include <nlohmann/json.hpp>

using namespace dc3dcd;

namespace {

// The tiny network without input features, batches of 2, 3 short epochs.
ModelConfig tinyConfig() {
  ModelConfig c = test::tinyNetworkConfig();
  c.network.inputFeatures = false;
  c.data.batchSize = 2;
  c.data.samplesPerEpoch = 6;
  c.training.epochs = 3;
  c.training.kmeansInitBatches = 2;  // several chunks: exercises the running-mean updates
  c.training.kmeansChunkBatches = 2;
  c.training.kmeansIterations = 5;
  return c;
}

EpochPair tinyPair() {
  test::SceneOptions o;
  o.size = 40;
  o.density = 2;
  o.buildings = 6;
  return test::syntheticCity(o);
}

// The scene's change labels, one per epoch-2 point (monitoring truth, or the supervised labels).
std::vector<std::int32_t> truthOf(const EpochPair& pair) {
  std::vector<std::int32_t> truth;
  for (std::size_t i = 0; i < pair.epoch2().size(); ++i)
    truth.push_back(std::int32_t(std::lround(pair.epoch2().find("label_ch")->value(i))));
  return truth;
}

// The tiny configuration, `seed`, and the scene's truth for monitoring.
TrainerOptions monitoredOptions(const EpochPair& pair, std::uint64_t seed) {
  TrainerOptions o;
  o.config = tinyConfig();
  o.seed = seed;
  o.truthPerTile = {truthOf(pair)};
  return o;
}

struct Run {
  TrainingResult result;
  std::vector<float> prototypes;
  std::vector<float> features;  // eval-mode head features of the first grid batch
};

Run train(const EpochPair& pair, TrainerOptions options, bool resume = false, Progress& progress = noProgress()) {
  CylinderDataset data(datasetOptionsFor(options.config), options.config.pyramidSpec());
  data.addTile(pair, "tiny");
  DeepClusterTrainer trainer(data, options);
  Run r;
  r.result = trainer.train(resume, progress);
  r.prototypes = trainer.model().prototypes();
  r.features = trainer.model().forward(data.gridBatch({0, 1}, 0, 2), false, false).features;
  return r;
}

// Cancels as soon as a progress message mentions `marker`.
class CancelAt final : public Progress {
 public:
  explicit CancelAt(std::string marker) : marker_(std::move(marker)) {}
  void report(double, const std::string& message) override {
    if (message.find(marker_) != std::string::npos) cancel_ = true;
  }
  bool cancelRequested() const override { return cancel_; }

 private:
  std::string marker_;
  bool cancel_ = false;
};

}  // namespace

TEST_CASE("votes: majority per point, ties to the smallest cluster, unvoted points -1") {
  PseudoLabelVotes v(4);
  for (int c : {5, 3, 5, 3}) v.add(0, c);  // tie 2-2 between 3 and 5 → 3
  for (int c : {7, 2, 7}) v.add(1, c);     // 7 wins
  v.add(3, 9);
  CHECK_EQ(v.votes(), std::size_t(8));
  const std::vector<std::int32_t> l = v.labels();
  CHECK_EQ(l[0], 3);
  CHECK_EQ(l[1], 7);
  CHECK_EQ(l[2], -1);
  CHECK_EQ(l[3], 9);
  CHECK_THROWS_WITH(v.add(4, 0), "out of range");
  CHECK_THROWS_WITH(v.add(0, -1), "out of range");
}

TEST_CASE("learning rate: lr * gamma^epoch, 1-based") {
  TrainingConfig t;
  CHECK_NEAR(learningRateOfEpoch(t, 1), 1e-3 * 0.9885, 1e-15);
  CHECK_NEAR(learningRateOfEpoch(t, 55), 1e-3 * std::pow(0.9885, 55), 1e-15);
}

TEST_CASE("epoch record: JSON and CSV carry every field, NaN as null / empty cell") {
  EpochRecord r;
  r.epoch = 4;
  r.loss = 2.5;
  r.emptyClusters = 3;
  r.secondPass = true;
  const EpochRecord back = EpochRecord::fromJson(r.toJson());
  CHECK_EQ(back.epoch, 4);
  CHECK_EQ(back.loss, 2.5);
  CHECK_EQ(back.emptyClusters, 3);
  CHECK(back.secondPass);
  CHECK(std::isnan(back.nmiPrevious));
  CHECK(r.toJson()["nmi_previous"].is_null());
  const std::string csv = epochLogCsv({r});
  CHECK(csv.find("epoch,learning_rate,loss") == 0);
  CHECK(csv.find("\n4,") != std::string::npos);
}

TEST_CASE("trainer: pseudo-labels cover every point, the log has each epoch, LR decays") {
  const EpochPair pair = tinyPair();
  TrainerOptions o = monitoredOptions(pair, 5);
  int calls = 0;
  o.onEpoch = [&](const std::vector<EpochRecord>& log) { CHECK_EQ(int(log.size()), ++calls); };
  const Run r = train(pair, o);
  REQUIRE(r.result.log.size() == 3);
  CHECK_EQ(calls, 3);
  std::int64_t points = 0;
  for (const auto& labels : r.result.pseudoLabels) {
    std::set<std::int32_t> used(labels.begin(), labels.end());
    CHECK(*used.begin() >= 0);
    CHECK(*used.rbegin() < 12);
    CHECK_EQ(12 - int(used.size()), r.result.log.back().emptyClusters);  // empties counted
    points += std::int64_t(labels.size());
  }
  CHECK(points > 100);
  for (const EpochRecord& e : r.result.log) {
    CHECK_NEAR(e.learningRate, learningRateOfEpoch(o.config.training, e.epoch), 1e-15);
    CHECK_EQ(e.steps, 3);  // 6 samples / batches of 2
    CHECK(std::isfinite(e.loss) && e.loss > 0);
    CHECK(e.featureRows >= points);  // every point at least once (25 m grid keeps them covered)
    CHECK(e.kmeansInitRows >= 12);
    CHECK(e.miouChange >= 0 && e.miouChange <= 1);  // monitoring ran
    CHECK(e.sizeEntropyRatio > 0 && e.sizeEntropyRatio <= 1.0 + 1e-9);
  }
  CHECK(std::isnan(r.result.log[0].nmiPrevious));
  CHECK(r.result.log[1].nmiPrevious > 0 && r.result.log[1].nmiPrevious <= 1.0 + 1e-9);
  CHECK(r.result.log[2].learningRate < r.result.log[0].learningRate);
}

TEST_CASE("trainer: same seed, same result; another seed, another") {
  const EpochPair pair = tinyPair();
  TrainerOptions o;
  o.config = tinyConfig();
  o.config.training.epochs = 2;
  o.seed = 11;
  const Run a = train(pair, o), b = train(pair, o);
  CHECK(a.result.pseudoLabels == b.result.pseudoLabels);
  CHECK(a.prototypes == b.prototypes);
  CHECK(a.features == b.features);
  o.seed = 12;
  const Run c = train(pair, o);
  CHECK(a.prototypes != c.prototypes);
}

TEST_CASE("sampled clustering pass: a bounded sample of the grid; points outside it left out; a bound above the grid changes nothing") {
  const EpochPair pair = tinyPair();
  TrainerOptions o = monitoredOptions(pair, 6);
  o.config.training.clusterCylinders = 0;  // every grid cylinder: the reference
  const Run all = train(pair, o);
  o.config.training.clusterCylinders = 1000;  // more than the grid holds: the same run
  const Run bounded = train(pair, o);
  CHECK(bounded.result.pseudoLabels == all.result.pseudoLabels);
  CHECK(bounded.prototypes == all.prototypes);
  CHECK(bounded.features == all.features);
  const std::int64_t grid = all.result.log[0].clusterCylinders;
  REQUIRE(grid > 6);
  CHECK_EQ(all.result.log[0].unlabelledPoints, 0);

  o.config.training.clusterCylinders = 4;
  const Run sampled = train(pair, o);
  REQUIRE(sampled.result.log.size() == 3);
  const std::int64_t points = std::int64_t(sampled.result.pseudoLabels[0].size());
  for (const EpochRecord& e : sampled.result.log) {
    CHECK_EQ(e.clusterCylinders, 4);
    CHECK(e.featureRows < all.result.log[0].featureRows);  // the pass saw the sample only
    CHECK(e.unlabelledPoints > 0 && e.unlabelledPoints < points);
    CHECK(std::isfinite(e.loss) && e.loss > 0);  // training learnt from the labelled points alone
    CHECK(e.miouChange >= 0 && e.miouChange <= 1);  // monitoring on the labelled points
  }
  CHECK(std::isfinite(sampled.result.log[1].nmiPrevious));  // over the points labelled both times
  std::int64_t unlabelled = 0;
  for (std::int32_t l : sampled.result.pseudoLabels[0]) unlabelled += l == -1;
  REQUIRE(sampled.result.closing);  // the cpu preset's closing clustering samples too
  CHECK_EQ(unlabelled, sampled.result.closing->unlabelledPoints);
  CHECK_EQ(sampled.result.closing->clusterCylinders, 4);
  // A fresh sample every epoch: the labelled points change from one epoch to the next.
  CHECK(sampled.result.log[0].unlabelledPoints != sampled.result.log[1].unlabelledPoints ||
        sampled.result.log[1].unlabelledPoints != sampled.result.log[2].unlabelledPoints);
  CHECK(train(pair, o).prototypes == sampled.prototypes);  // same seed, same sample
}

TEST_CASE("checkpoint: cancel mid-epoch keeps the last checkpoint; resume equals the uninterrupted run") {
  const EpochPair pair = tinyPair();
  const std::string dir = test::tempDir();
  TrainerOptions o;
  o.config = tinyConfig();
  o.seed = 3;
  o.checkpointPath = dir + "/straight.checkpoint";
  const Run straight = train(pair, o);

  o.checkpointPath = dir + "/resumed.checkpoint";
  CancelAt cancel("epoch 3/3 training: step 2");
  bool cancelled = false;
  try {
    train(pair, o, false, cancel);
  } catch (const Cancelled&) {
    cancelled = true;
  }
  CHECK(cancelled);
  REQUIRE(std::filesystem::exists(o.checkpointPath));
  for (const auto& e : std::filesystem::directory_iterator(dir))  // no temporary left behind
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  const Run resumed = train(pair, o, true);
  CHECK_EQ(resumed.result.resumedFromEpoch, 2);
  REQUIRE(resumed.result.log.size() == 3);
  CHECK(resumed.result.log[0].loss == straight.result.log[0].loss);  // epochs 1-2 from the checkpoint's log
  CHECK(resumed.result.log[2].loss == straight.result.log[2].loss);
  CHECK(resumed.result.log[2].nmiPrevious == straight.result.log[2].nmiPrevious);
  CHECK(resumed.result.pseudoLabels == straight.result.pseudoLabels);
  CHECK(resumed.prototypes == straight.prototypes);
  CHECK(resumed.features == straight.features);  // weights, BN statistics and momentum all restored

  // A checkpoint does not resume another configuration or seed.
  TrainerOptions other = o;
  other.seed = 4;
  CHECK_THROWS_WITH(train(pair, other, true), "seed");
  other = o;
  other.config.network.clusters = 10;
  CHECK_THROWS_WITH(train(pair, other, true), "another configuration");
  other = o;
  other.checkpointPath = dir + "/missing.checkpoint";
  CHECK_THROWS_WITH(train(pair, other, true), "cannot resume");
}

TEST_CASE("trainer: fewer features than K is a clear error") {
  const EpochPair pair = tinyPair();
  TrainerOptions o;
  o.config = tinyConfig();
  o.config.network.clusters = 60000;
  CHECK_THROWS_WITH(train(pair, o), "fewer than");
}

TEST_CASE("DC3DCD-V2: the contrastive term on unchanged points enters the loss; EFS only") {
  const EpochPair pair = tinyPair();
  TrainerOptions o;
  o.config = tinyConfig();
  o.config.training.epochs = 1;
  o.config.training.closingClustering = false;  // the prototypes stay those of the first clustering
  o.seed = 9;
  const Run plain = train(pair, o);
  CylinderDataset data(datasetOptionsFor(o.config), o.config.pyramidSpec());
  data.addTile(pair, "tiny");
  o.similarityPerTile = {std::vector<float>(data.tile(0).dl0Second.size(), 1.0f)};  // everything unchanged
  const Run v2 = train(pair, o);
  const EpochRecord& e = v2.result.log[0];
  REQUIRE(std::isfinite(e.contrastive));
  CHECK(e.contrastive > 0);
  CHECK(std::isnan(plain.result.log[0].contrastive));
  CHECK(v2.prototypes == plain.prototypes);  // the first clustering comes before any training step
  CHECK(v2.features != plain.features);      // the training step differs
  // Per step loss = 0.5 nll + 0.5 contrastive (no L2 penalty), so the means obey it too.
  CHECK_NEAR(e.loss, 0.5 * e.nll + 0.5 * e.contrastive, 1e-6 * std::max(1.0, e.loss));  // float32 sums
  // With y_sim = 0 everywhere the term vanishes: loss = nll / 2.
  o.similarityPerTile[0].assign(o.similarityPerTile[0].size(), 0.0f);
  const EpochRecord z = train(pair, o).result.log[0];
  CHECK_NEAR(z.contrastive, 0.0, 1e-12);
  CHECK_NEAR(z.loss, 0.5 * z.nll, 1e-6 * std::max(1.0, z.loss));
  o.config.network.backbone = Backbone::Siamese;
  CHECK_THROWS_WITH(train(pair, o), "efskpconv");
  o.config.network.backbone = Backbone::EncoderFusion;
  o.similarityPerTile[0].pop_back();
  CHECK_THROWS_WITH(train(pair, o), "similarity values");
}

TEST_CASE("closing clustering: the prototypes become centroids of the final features; the epochs are unchanged") {
  const EpochPair pair = tinyPair();
  const std::string dir = test::tempDir();
  TrainerOptions o = monitoredOptions(pair, 8);
  o.config.training.closingClustering = false;
  o.checkpointPath = dir + "/open.checkpoint";
  const Run open = train(pair, o);
  o.config.training.closingClustering = true;
  o.checkpointPath = dir + "/closed.checkpoint";
  const Run closed = train(pair, o);
  CHECK(!open.result.closing);
  REQUIRE(closed.result.closing);
  CHECK_EQ(closed.result.closing->epoch, 4);
  CHECK(closed.result.closing->steps == 0);  // no training after it
  CHECK(closed.result.closing->miouChange >= 0 && closed.result.closing->miouChange <= 1);
  REQUIRE(closed.result.log.size() == 3);
  for (std::size_t e = 0; e < 3; ++e) CHECK(closed.result.log[e].loss == open.result.log[e].loss);
  CHECK(closed.features == open.features);      // the network's weights are the same ...
  CHECK(closed.prototypes != open.prototypes);  // ... its prototypes come from one more clustering
  CHECK(closed.result.pseudoLabels != open.result.pseudoLabels);
  const int dim = o.config.network.headWidth;
  for (int k = 0; k < o.config.network.clusters; ++k) {  // still L2-normalised centroids (or 0: empty)
    double norm = 0;
    for (int d = 0; d < dim; ++d) norm += double(closed.prototypes[std::size_t(k * dim + d)]) * closed.prototypes[std::size_t(k * dim + d)];
    CHECK(std::fabs(norm - 1.0) < 1e-4 || norm == 0.0);
  }
  // Switching it on for a finished checkpoint closes it: the same model as a run with it on.
  o.checkpointPath = dir + "/open.checkpoint";
  const Run reopened = train(pair, o, true);
  CHECK_EQ(reopened.result.resumedFromEpoch, 3);
  CHECK(reopened.prototypes == closed.prototypes);
  CHECK(reopened.result.pseudoLabels == closed.result.pseudoLabels);
}

namespace {

// The tiny network with a classifier over the synthetic scene's 3 labels (0, 1, 2).
ModelConfig tinyClassifier() {
  ModelConfig c = tinyConfig();
  c.network.head = HeadKind::Classifier;
  c.network.clusters = 3;
  c.network.dropout = 0;
  c.training.epochs = 4;
  c.data.samplesPerEpoch = 10;
  c.training.learningRate = 1e-2;
  c.classes = R"({"name": "scene", "classes": [{"id": 0, "name": "unchanged"}, {"id": 1, "name": "new building"},
                  {"id": 2, "name": "demolition"}]})";
  return c;
}

}  // namespace

TEST_CASE("dl0 class labels: majority of the labelled raw points, -1 where none, mean weight of the winners") {
  DatasetTile tile;
  tile.name = "t";
  tile.dl0Second.resize(3);
  tile.voxelOfRaw2 = {0, 0, 0, 1, 1, 2};
  const std::vector<std::int32_t> raw{2, 2, 1, -1, 0, -1};
  const std::vector<float> w{1, 3, 9, 5, 4, 7};
  std::vector<float> dl0w;
  const std::vector<std::int32_t> l = dl0ClassLabels(tile, raw, w, &dl0w);
  CHECK(l == std::vector<std::int32_t>({2, 0, -1}));
  CHECK_NEAR(dl0w[0], 2.0, 1e-6);  // the two points of class 2
  CHECK_NEAR(dl0w[1], 4.0, 1e-6);
  CHECK_EQ(dl0w[2], 0.0f);
  CHECK_THROWS_WITH(dl0ClassLabels(tile, {0, 1}), "2 labels for 6");
}

TEST_CASE("supervised: the same trainer learns the classes; unlabelled points are never drawn; resume equals") {
  const EpochPair pair = tinyPair();
  const std::string dir = test::tempDir();
  TrainerOptions o;
  o.config = tinyClassifier();
  o.seed = 4;
  CylinderDataset data(datasetOptionsFor(o.config), o.config.pyramidSpec());
  data.addTile(pair, "tiny");
  // Half of the points keep their label: the left half of the tile.
  std::vector<std::int32_t> raw = truthOf(pair);
  const float* xyz = pair.epoch2().positions();
  for (std::size_t i = 0; i < raw.size(); ++i)
    if (xyz[3 * i] > 20) raw[i] = -1;
  o.classLabelsPerTile = {dl0ClassLabels(data.tile(0), raw)};
  o.truthPerTile = {truthOf(pair)};
  o.truthSchema = ClassSchema::fromJson(nlohmann::json::parse(o.config.classes));
  o.checkpointPath = dir + "/sup-straight.checkpoint";
  std::vector<double> loss;
  {
    DeepClusterTrainer trainer(data, o);
    const TrainingResult r = trainer.train(false);
    REQUIRE(r.log.size() == 4);
    for (const EpochRecord& e : r.log) {
      CHECK(e.trainAccuracy >= 0 && e.trainAccuracy <= 1);
      CHECK(e.miouChange >= 0 && e.miouChange <= 1);  // monitoring: the predicted classes scored
      CHECK_EQ(e.featureRows, 0);                     // no clustering pass
      loss.push_back(e.loss);
    }
    CHECK(loss.back() < loss.front());
    CHECK(r.log.back().trainAccuracy > r.log.front().trainAccuracy - 1e-9);
    // The cylinder draw holds the labelled classes only, from the labelled half.
    for (std::int32_t l : data.trainingDraw().labels()) CHECK(l >= 0 && l < 3);
    for (const CylinderCentre& c : data.trainingDraw().candidates()) CHECK(c.x <= 21);
  }
  // Resume after 2 epochs gives the uninterrupted run.
  TrainerOptions half = o;
  half.checkpointPath = dir + "/sup-resumed.checkpoint";
  half.config.training.epochs = 2;
  { DeepClusterTrainer(data, half).train(false); }
  half.config.training.epochs = 4;
  DeepClusterTrainer resumed(data, half);
  const TrainingResult r = resumed.train(true);
  CHECK_EQ(r.resumedFromEpoch, 2);
  CHECK(r.log[3].loss == loss[3]);
  // Other labels: refused by the checkpoint.
  TrainerOptions other = half;
  other.classLabelsPerTile[0][0] = other.classLabelsPerTile[0][0] == 0 ? 1 : 0;
  CHECK_THROWS_WITH(DeepClusterTrainer(data, other).train(true), "other labels");
  // A DC3DCD checkpoint is not a supervised one.
  TrainerOptions dc;
  dc.config = tinyConfig();
  dc.seed = 4;
  dc.checkpointPath = half.checkpointPath;
  CylinderDataset dcData(datasetOptionsFor(dc.config), dc.config.pyramidSpec());
  dcData.addTile(pair, "tiny");
  CHECK_THROWS_WITH(DeepClusterTrainer(dcData, dc).train(true), "cannot resume");
}

TEST_CASE("supervised: bad set-ups are clear errors") {
  const EpochPair pair = tinyPair();
  TrainerOptions o;
  o.config = tinyClassifier();
  CylinderDataset data(datasetOptionsFor(o.config), o.config.pyramidSpec());
  data.addTile(pair, "tiny");
  CHECK_THROWS_WITH((void)DeepClusterTrainer(data, o), "needs class labels");
  o.classLabelsPerTile = {std::vector<std::int32_t>(data.tile(0).dl0Second.size(), -1)};
  CHECK_THROWS_WITH((void)DeepClusterTrainer(data, o), "no epoch-2 point has a class label");
  o.classLabelsPerTile[0][0] = 3;
  CHECK_THROWS_WITH((void)DeepClusterTrainer(data, o), "class index 3");
  o.classLabelsPerTile[0][0] = 1;
  o.pointWeightsPerTile = {std::vector<float>(5, 1.0f)};
  CHECK_THROWS_WITH((void)DeepClusterTrainer(data, o), "point weights for");
  TrainerOptions dc;
  dc.config = tinyConfig();
  dc.classLabelsPerTile = o.classLabelsPerTile;
  CylinderDataset dcData(datasetOptionsFor(dc.config), dc.config.pyramidSpec());
  dcData.addTile(pair, "tiny");
  CHECK_THROWS_WITH((void)DeepClusterTrainer(dcData, dc), "classifier head");
}

TEST_CASE("change-balanced k-means: the asked share of the rows is fitted, every point still labelled; same seed, same result") {
  test::SceneOptions s;
  s.size = 40;
  s.density = 2;
  s.buildings = 6;
  s.handCrafted = true;
  EpochPair pair = test::syntheticCity(s);
  TrainerOptions o;
  o.config = tinyConfig();
  REQUIRE(ensureChangeContextChannels(pair, o.config.network.changeContextOptions()));
  o.config.network.inputFeatures = true;
  o.config.network.changeContext = true;
  o.config.training.epochs = 2;
  o.seed = 4;
  o.config.training.kmeansChangeBalance = 0;  // every row (the reference)
  const Run every = train(pair, o);
  o.config.training.kmeansChangeBalance = 0.5;
  const Run a = train(pair, o), b = train(pair, o);
  REQUIRE(a.result.log.size() == 2);
  for (std::size_t e = 0; e < 2; ++e) {
    CHECK_EQ(every.result.log[e].kmeansFitRows, every.result.log[e].featureRows);
    const EpochRecord& r = a.result.log[e];
    CHECK(r.featureRows > 1000);
    CHECK_NEAR(double(r.kmeansFitRows) / double(r.featureRows), 0.5, 0.05);
  }
  for (const auto& labels : a.result.pseudoLabels)
    for (std::int32_t l : labels) CHECK(l >= 0);  // the rows left out of the fit still vote
  CHECK(a.result.pseudoLabels == b.result.pseudoLabels);
  CHECK(a.prototypes == b.prototypes);
  CHECK(a.prototypes != every.prototypes);
  // Without the context as an input there is nothing to balance on: every row is fitted.
  o.config.network.changeContext = false;
  const Run plain = train(pair, o);
  for (const EpochRecord& r : plain.result.log) CHECK_EQ(r.kmeansFitRows, r.featureRows);
}
