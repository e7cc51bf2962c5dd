// The DSM baselines (FC-Siam-conc, FC-EF) on a small synthetic scene: pixel classes by majority,
// a network trained on one scene finds the new buildings of another (a change it can only see
// in the DSMs) far beyond chance, a saved network predicts the same classes after loading, and a
// file that is not a DSM network is refused naming it.
#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/rng.h"
#include "dl_workflow/dsm_network_job.h"
#include "testing.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

namespace {

struct Scene {
  PointCloud e1, e2;
  std::vector<std::int32_t> truth;  // urb3dcd ids: 0 unchanged, 1 new building, 2 demolition
};

struct Block {
  double x0, y0, size, height;
  bool contains(double x, double y) const { return x >= x0 && x < x0 + size && y >= y0 && y < y0 + size; }
};

PointCloud cloudFrom(const std::vector<float>& xyz) {
  PointCloud c;
  c.setOrigin({500000, 6000000, 0});
  c.resize(xyz.size() / 3);
  std::copy(xyz.begin(), xyz.end(), c.positions());
  return c;
}

// 48 × 48 m of gently sloped ground; blocks 5-8 m wide, 4-12 m high. Epoch 2 adds three blocks
// (new buildings) and removes one of epoch 1's two (demolition).
Scene makeScene(std::uint64_t seed) {
  Rng rng(seed);
  const auto block = [&](double lo, double hi) {
    return Block{lo + (hi - lo) * uniform01(rng), 4 + 40 * uniform01(rng), 5 + 3 * uniform01(rng), 4 + 8 * uniform01(rng)};
  };
  const Block kept = block(2, 10), removed = block(14, 20);
  const Block added[3] = {block(24, 28), block(32, 36), block(38, 41)};
  Scene s;
  std::vector<float> a, b;
  for (int e = 0; e < 2; ++e)
    for (double x = 0; x < 48; x += 0.35)
      for (double y = 0; y < 48; y += 0.35) {
        const double px = x + 0.1 * uniform01(rng), py = y + 0.1 * uniform01(rng);
        double z = 0.02 * px + 0.01 * py + 0.03 * standardNormal(rng);
        int label = 0;
        if (kept.contains(px, py)) z += kept.height;
        if (e == 0 && removed.contains(px, py)) z += removed.height;
        if (e == 1 && removed.contains(px, py)) label = 2;
        for (const Block& n : added)
          if (e == 1 && n.contains(px, py)) z += n.height, label = 1;
        (e == 0 ? a : b).insert((e == 0 ? a : b).end(), {float(px), float(py), float(z)});
        if (e == 1) s.truth.push_back(label);
      }
  s.e1 = cloudFrom(a);
  s.e2 = cloudFrom(b);
  return s;
}

double iouOf(int cls, const std::vector<int>& pred, const std::vector<std::int32_t>& truth) {
  double inter = 0, uni = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    inter += pred[i] == cls && truth[i] == cls;
    uni += pred[i] == cls || truth[i] == cls;
  }
  return uni > 0 ? inter / uni : 0;
}

DsmNetworkOptions quick(DsmArchitecture a) {
  DsmNetworkOptions o;
  o.architecture = a;
  o.tile = 48;
  o.steps = 120;
  o.batch = 4;
  o.seed = 3;
  return o;
}

}  // namespace

TEST_CASE("pixel classes: the majority of the labelled points of a pixel, ties to the smaller class, -1 without") {
  const std::vector<std::int64_t> cell{0, 0, 0, 1, 1, 2, 3, -1};
  const std::vector<std::int32_t> cls{2, 1, 2, 3, 1, -1, 0, 2};
  const std::vector<std::int64_t> p = pixelClasses(cell, cls, 5, 4);
  CHECK((p == std::vector<std::int64_t>{2, 1, -1, 0, -1}));
  CHECK_THROWS_WITH(pixelClasses(cell, {1}, 5, 4), "labels");
}

TEST_CASE("FC-Siam-conc and FC-EF learn new buildings from one scene and find them in another; save/load round trip") {
  const std::string dir = test::tempDir();
  Scene train = makeScene(11), test = makeScene(12);
  writePerPointValues(dir + "/train_truth.txt", train.truth);
  std::vector<std::int32_t> testTruth = test.truth;
  const EpochPair trainPair(std::move(train.e1), std::move(train.e2), "train e1", "train e2");
  const EpochPair testPair(std::move(test.e1), std::move(test.e2), "test e1", "test e2");
  LabelOptions labels;
  labels.labels = dir + "/train_truth.txt";
  for (DsmArchitecture a : {DsmArchitecture::Siamese, DsmArchitecture::EarlyFusion}) {
    DsmTrainResult r = trainDsmNetwork({&trainPair}, {{"a.las", "b.las", "train"}}, labels, quick(a));
    const DsmPrediction p = predictDsmNetwork(r.model, testPair);
    REQUIRE(p.code.size() == testTruth.size());
    // Chance for "new building" (~10 % of the points) is an IoU near 0.1; a constant "unchanged" is 0.
    const double iou = iouOf(1, p.code, testTruth);
    CHECK(iou > 0.5);
    double unchangedRight = 0, unchanged = 0;
    for (std::size_t i = 0; i < testTruth.size(); ++i)
      if (testTruth[i] == 0) unchanged += 1, unchangedRight += p.code[i] == 0;
    CHECK(unchangedRight / unchanged > 0.9);
    const std::string path = dir + "/" + dsmArchitectureName(a) + ".net";
    r.model.save(path);
    CHECK(DsmChangeNetwork::isDsmNetworkFile(path));
    DsmNetworkModel back = DsmNetworkModel::load(path);
    CHECK(back.options.architecture == a);
    CHECK_EQ(back.schema.size(), 7);
    const DsmPrediction q = predictDsmNetwork(back, testPair);
    CHECK(q.code == p.code);
    std::size_t sameConfidence = 0;
    for (std::size_t i = 0; i < q.confidence.size(); ++i) sameConfidence += q.confidence[i] == p.confidence[i];
    CHECK_EQ(sameConfidence, q.confidence.size());
  }
  std::ofstream(dir + "/not_a_net") << "hello";
  CHECK(!DsmChangeNetwork::isDsmNetworkFile(dir + "/not_a_net"));
  CHECK_THROWS_WITH(DsmNetworkModel::load(dir + "/not_a_net"), "not_a_net");
}
