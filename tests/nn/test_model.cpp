// ChangeSegmentationModel: both backbones forward + backward on small simulated cylinder pairs
// (output shapes n2 × 64 and n2 × K, the table's parameter shapes with the paper preset), a few SGD
// steps on a fixed target reduce the loss, prototypes are L2-normalised and frozen, the model
// saves and loads in one file (same eval outputs), and wrong-preset / corrupt / truncated files
// and bad batches are clear Errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "nn/change_segmentation_model.h"
#include "nn/model_internal.h"
#include "nn/prototype_loss.h"
#include "synthetic_batch.h"
#undef CHECK
#undef CHECK_EQ
#undef CHECK_NEAR
#include "testing.h"

using namespace dc3dcd;

namespace {

ModelConfig smallConfig(Backbone backbone) {
  ModelConfig c = ModelConfig::preset("cpu");
  c.name = "small-test";
  c.network.backbone = backbone;
  c.network.clusters = 8;
  c.network.encoderWidths = {16, 32, 64};
  c.network.simpleWidth = 8;
  c.network.decoderWidths = {8, 16};
  return c;
}

NetworkBatch batchFor(const ModelConfig& c, std::uint64_t seed, int cylinders = 2, float radius = 8) {
  return test::syntheticBatch(seed, cylinders, radius, c.pyramidSpec(), c.network.inputChannels(), c.network.clusters);
}

std::vector<float> randomCentroids(int k, int dim, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<float> c(std::size_t(k) * dim);
  for (float& v : c) v = float(standardNormal(rng));
  return c;
}

std::vector<float> uniformWeights(int k) { return std::vector<float>(k, 1.0f / k); }

double maxAbsDifference(const std::vector<float>& a, const std::vector<float>& b) {
  double m = a.size() == b.size() ? 0 : 1e30;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, double(std::fabs(a[i] - b[i])));
  return m;
}

void checkOutputShapes(ChangeSegmentationModel& model, const NetworkBatch& batch) {
  const ModelOutput out = model.forward(batch, false);
  const std::int64_t n2 = batch.epoch2.levels[0].size();
  CHECK_EQ(out.points, n2);
  CHECK_EQ(out.featureDim, 64);
  CHECK_EQ(out.clusters, model.config().network.clusters);
  CHECK_EQ(std::int64_t(out.features.size()), n2 * 64);
  CHECK_EQ(std::int64_t(out.logProbs.size()), n2 * out.clusters);
  // Rows of the log-softmax are normalised distributions.
  for (std::int64_t i = 0; i < n2; i += std::max<std::int64_t>(1, n2 / 7)) {
    double sum = 0;
    for (int k = 0; k < out.clusters; ++k) sum += std::exp(out.logProbs[std::size_t(i * out.clusters + k)]);
    CHECK_NEAR(sum, 1.0, 1e-4);
  }
  // The clustering features follow a LeakyReLU(0.2): negatives are allowed but features vary.
  double spread = 0;
  for (std::size_t i = 64; i < out.features.size(); ++i) spread += std::fabs(out.features[i] - out.features[i % 64]);
  CHECK(spread > 0);
}

}  // namespace

TEST_CASE("both backbones: output shapes and a few SGD steps on a fixed target reduce the loss") {
  for (Backbone b : {Backbone::Siamese, Backbone::EncoderFusion}) {
    ModelConfig c = smallConfig(b);
    c.network.dropout = 0;  // deterministic training-mode loss, so consecutive steps compare
    ChangeSegmentationModel model(c, 5);
    const NetworkBatch batch = batchFor(c, 17);
    REQUIRE(batch.epoch2.levels.size() == 3);
    checkOutputShapes(model, batch);
    const std::vector<float> centroids = randomCentroids(8, 64, 3);
    model.setPrototypes(centroids.data(), 8, 64);
    SgdSettings sgd;
    sgd.learningRate = 1e-2;  // ten steps must show progress
    std::vector<double> losses;
    for (int step = 0; step < 10; ++step) losses.push_back(model.trainStep(batch, {}, uniformWeights(8), sgd).loss);
    for (double l : losses) CHECK(std::isfinite(l));
    if (std::getenv("DC3DCD_DEBUG")) for (double l : losses) std::printf("loss %g\n", l);
    for (std::size_t i = 1; i < losses.size(); ++i) CHECK(losses[i] < losses[i - 1]);
    CHECK(losses.back() < 0.95 * losses.front());
    // The prototype layer stayed frozen.
    const std::vector<float> after = model.prototypes();
    double norm0 = 0;
    for (int d = 0; d < 64; ++d) norm0 += after[d] * after[d];
    CHECK_NEAR(norm0, 1.0, 1e-5);
    double dot = 0, cn = 0;
    for (int d = 0; d < 64; ++d) dot += after[d] * centroids[d], cn += centroids[d] * centroids[d];
    CHECK_NEAR(dot / std::sqrt(cn), 1.0, 1e-5);
  }
}

// A model and its twin (the same weights), a batch, class weights W_k = k + 1, and the twin's
// training-mode output: the loss of a step is computed before the update, and a twin in training
// mode gives the same log-probabilities (dropout off, batch statistics), so the NLL can be
// recomputed by hand.
struct NllCase {
  ModelConfig config = [] {
    ModelConfig c = smallConfig(Backbone::EncoderFusion);
    c.network.dropout = 0;
    return c;
  }();
  ChangeSegmentationModel model{config, 9}, twin{config, 9};
  NetworkBatch batch = batchFor(config, 4, 1);
  std::vector<float> w = {1, 2, 3, 4, 5, 6, 7, 8};
  ModelOutput out = twin.forward(batch, true);

  // Σ W_y (−log p_y) / Σ W_y over the points whose label is not −1 (a label < 0: cluster 0).
  double handNll(const std::vector<std::int32_t>& labels, bool leaveOut = true) const {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (leaveOut && labels[i] == -1) continue;
      const int y = std::max(labels[i], 0);
      num += w[y] * -out.logProbs[i * 8 + y];
      den += w[y];
    }
    return num / den;
  }
};

TEST_CASE("weighted NLL: Σ W_y (−log p_y) / Σ W_y plus the L2 term") {
  NllCase t;
  const double nll = t.handNll(t.batch.labels2);
  SgdSettings sgd;
  const TrainStepResult r = t.model.trainStep(t.batch, {}, t.w, sgd);
  CHECK_NEAR(r.nll, nll, 1e-4 * std::fabs(nll));
  double l2 = 0;
  for (const torch::Tensor& p : nn::l2PenaltyParameters(*t.twin.impl().net)) l2 += p.pow(2).sum().item<double>();
  // The loss is a float32 sum (nll + λ·Σw²): its difference with the nll is good to a few of the
  // loss's ulps (~2.4e-7 at a loss of 2), against a term of ~3e-4 here.
  CHECK_NEAR(r.loss - r.nll, 1e-6 * l2, 8 * 1.2e-7 * std::max(1.0, std::fabs(r.loss)) + 1e-4 * 1e-6 * l2);
  // Bad targets are Errors, not NaNs.
  std::vector<float> zeros(8, 0.0f);
  CHECK_THROWS_WITH(t.model.trainStep(t.batch, {}, zeros, sgd), "class weight 0");
  CHECK_THROWS_WITH(t.model.trainStep(t.batch, {}, std::vector<float>(3, 1.0f), sgd), "expected 8 class weights");
  std::vector<std::int32_t> bad(t.batch.labels2.size(), 8);
  CHECK_THROWS_WITH(t.model.trainStep(t.batch, bad, t.w, sgd), "out of range [0, 7]");
  CHECK_THROWS_WITH(t.model.setPrototypes(zeros.data(), 8, 1), "8 prototypes of dimension 64");
}

TEST_CASE("weighted NLL: points labelled -1 are left out (a sampled clustering pass)") {
  NllCase t;
  std::vector<std::int32_t> labels = t.batch.labels2;
  for (std::size_t i = 0; i < labels.size(); i += 3) labels[i] = -1;  // every third point without a label
  const double nll = t.handNll(labels);
  const TrainStepResult r = t.model.trainStep(t.batch, labels, t.w, SgdSettings{});
  CHECK_NEAR(r.nll, nll, 1e-4 * std::fabs(nll));
  CHECK(std::fabs(r.nll - t.handNll(labels, false)) > 1e-3 * std::fabs(nll));  // not as if in cluster 0
  CHECK_THROWS_WITH(t.model.trainStep(t.batch, std::vector<std::int32_t>(labels.size(), -2), t.w, SgdSettings{}),
                    "out of range [0, 7]");
}

TEST_CASE("tiled prototype NLL = log_softmax + weighted nll_loss, value and feature gradient") {
  at::set_num_threads(2);
  torch::manual_seed(3);
  for (std::int64_t n : {7, 300, 1000}) {  // below, at and across several 256-row tiles
    const torch::Tensor f0 = torch::randn({n, 64}) * 3;
    torch::Tensor p = torch::randn({50, 64});
    p = p / p.norm(2, 1, true);
    const torch::Tensor y = torch::randint(0, 50, {n}, torch::kLong);
    const torch::Tensor w = torch::rand({50}) + 0.1;
    torch::Tensor fa = f0.clone().requires_grad_(true), fb = f0.clone().requires_grad_(true);
    const torch::Tensor a = nn::prototypeWeightedNll(fa, p, y, w);
    const torch::Tensor b = torch::nll_loss(torch::log_softmax(fb.mm(p.t()), 1), y, w);
    CHECK_NEAR(a.item<double>(), b.item<double>(), 1e-5 * std::fabs(b.item<double>()));
    (a * 2).backward();
    (b * 2).backward();
    CHECK(torch::allclose(fa.grad(), fb.grad(), 1e-4, 1e-6));
  }
}

TEST_CASE("paper preset: the table's shapes, forward + backward on a small pair") {
  for (Backbone b : {Backbone::Siamese, Backbone::EncoderFusion}) {
    ModelConfig c = ModelConfig::preset("paper");
    c.network.backbone = b;
    c.network.clusters = 16;
    ChangeSegmentationModel model(c, 1);
    std::map<std::string, std::vector<std::int64_t>> shapes;
    for (const auto& p : model.impl().net->named_parameters(true)) shapes[p.key()] = p.value().sizes().vec();
    for (const auto& p : model.impl().net->named_buffers(true)) shapes[p.key()] = p.value().sizes().vec();
    const std::string enc = b == Backbone::Siamese ? "encoder" : "encoderB";
    const int fuse = b == Backbone::Siamese ? 1 : 2;
    using V = std::vector<std::int64_t>;
    // Level 0: Simple 11 → 64 (25 kernel points), ResnetB 64 → 128 (d2 = 32).
    CHECK(shapes[enc + ".first.conv.weight"] == V({25, 11, 64}));
    CHECK(shapes[enc + ".first.conv.kernel_points"] == V({25, 3}));
    CHECK(shapes[enc + ".block0b.unary1.linear.weight"] == V({32, 64}));
    CHECK(shapes[enc + ".block0b.simple.conv.weight"] == V({25, 32, 32}));
    CHECK(shapes[enc + ".block0b.unary2.linear.weight"] == V({128, 32}));
    CHECK(shapes[enc + ".block0b.shortcut.linear.weight"] == V({128, 64}));
    // Level 1 a: strided, (fuse·128) → 128 (d2 = 32); level 4 b: 1024 → 2048 (d2 = 512).
    CHECK(shapes[enc + ".block1a.unary1.linear.weight"] == V({32, 128 * fuse}));
    CHECK((shapes.count(enc + ".block1a.shortcut.linear.weight") == 1) == (fuse == 2));
    CHECK(shapes[enc + ".block4a.unary2.linear.weight"] == V({1024, 256}));
    CHECK(shapes[enc + ".block4b.simple.conv.weight"] == V({25, 512, 512}));
    CHECK(shapes[enc + ".block4b.shortcut.linear.weight"] == V({2048, 1024}));
    // Decoder [up ‖ skip] → 512, 256, 128, 64; head 64 → 64; prototypes K × 64.
    CHECK(shapes["decoder.up3.linear.weight"] == V({512, fuse * (2048 + 1024)}));
    CHECK(shapes["decoder.up2.linear.weight"] == V({256, 512 + fuse * 512}));
    CHECK(shapes["decoder.up0.linear.weight"] == V({64, 128 + fuse * 128}));
    CHECK(shapes["head.fc.linear.weight"] == V({64, 64}));
    CHECK(shapes["head.prototypes"] == V({16, 64}));
    // Kernel radius 1.5σ with σ = the support grid: level-4 b (σ = 16 m) → mean radius ≈ 24 m.
    const torch::Tensor kp = model.impl().net->named_buffers(true)[enc + ".block4b.simple.conv.kernel_points"];
    CHECK_NEAR(kp.slice(0, 1).norm(2, 1).mean().item<double>(), 24.0, 0.5);
    const NetworkBatch batch = batchFor(c, 8, 2, 12);
    checkOutputShapes(model, batch);
    const TrainStepResult r = model.trainStep(batch, std::vector<std::int32_t>(batch.labels2.size(), 3),
                                              uniformWeights(16), SgdSettings::from(c.training));
    CHECK(std::isfinite(r.loss));
  }
}

TEST_CASE("save / load round trip: same eval outputs, prototypes and BN statistics") {
  ModelConfig c = smallConfig(Backbone::EncoderFusion);
  ChangeSegmentationModel model(c, 21);
  const NetworkBatch batch = batchFor(c, 2);
  const std::vector<float> centroids = randomCentroids(8, 64, 5);
  model.setPrototypes(centroids.data(), 8, 64);
  model.trainStep(batch, {}, uniformWeights(8), SgdSettings());  // moves weights and BN stats
  const ModelOutput before = model.forward(batch, false);
  const std::string path = test::tempDir() + "/model.dc3dcd";
  model.save(path);
  ChangeSegmentationModel loaded = ChangeSegmentationModel::load(path, ComputeDevice::Cpu, &c);
  CHECK_EQ(loaded.seed(), std::uint64_t(21));
  CHECK_EQ(loaded.config().name, c.name);
  CHECK_EQ(loaded.parameterCount(), model.parameterCount());
  const ModelOutput after = loaded.forward(batch, false);
  CHECK_EQ(maxAbsDifference(before.features, after.features), 0.0);
  CHECK_EQ(maxAbsDifference(before.logProbs, after.logProbs), 0.0);
  CHECK(loaded.prototypes() == model.prototypes());
  // A fresh model of the same seed differs (the file, not the seed, carried the state).
  ChangeSegmentationModel fresh(c, 21);
  CHECK(maxAbsDifference(fresh.forward(batch, false).logProbs, before.logProbs) > 0);
}

TEST_CASE("load errors: another preset, corrupt, truncated, missing, not a model") {
  ModelConfig c = smallConfig(Backbone::Siamese);
  const std::string dir = test::tempDir();
  const std::string path = dir + "/m.dc3dcd";
  ChangeSegmentationModel(c, 1).save(path);
  ModelConfig other = c;
  other.name = "wider";
  other.network.encoderWidths = {16, 32, 128};
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(path, ComputeDevice::Cpu, &other), "network.encoderWidths");
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(path, ComputeDevice::Cpu, &other), "m.dc3dcd: ");
  ModelConfig efs = c;
  efs.network.backbone = Backbone::EncoderFusion;
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(path, ComputeDevice::Cpu, &efs), "network.backbone");
  // Truncated to half, garbage, empty.
  const auto size = std::filesystem::file_size(path);
  std::string bytes(size, '\0');
  { std::ifstream(path, std::ios::binary).read(bytes.data(), std::streamsize(size)); }
  const std::string truncated = dir + "/truncated.dc3dcd";
  { std::ofstream(truncated, std::ios::binary).write(bytes.data(), std::streamsize(size / 2)); }
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(truncated), "truncated.dc3dcd: not a dc3dcd model, or the file is truncated/corrupt");
  std::string corrupt = bytes;
  for (std::size_t i = corrupt.size() / 3; i < corrupt.size() / 3 + 4096 && i < corrupt.size(); ++i) corrupt[i] = char(i * 31);
  const std::string corruptPath = dir + "/corrupt.dc3dcd";
  { std::ofstream(corruptPath, std::ios::binary).write(corrupt.data(), std::streamsize(corrupt.size())); }
  bool threwError = false;
  try {
    ChangeSegmentationModel::load(corruptPath);
  } catch (const Error& e) {
    threwError = std::string(e.what()).find("corrupt.dc3dcd") != std::string::npos;
    if (std::getenv("DC3DCD_DEBUG")) std::printf("%s\n", e.what());
  } catch (const std::exception& e) {
    if (std::getenv("DC3DCD_DEBUG")) std::printf("other: %s\n", e.what());
  }
  CHECK(threwError);
  // One flipped byte inside a tensor's payload (the archive stores tensors uncompressed; Torch's
  // reader skips the zip CRC): found by searching the prototypes' bytes.
  {
    ChangeSegmentationModel m(c, 1);
    const std::vector<float> proto = m.prototypes();
    const std::string needle(reinterpret_cast<const char*>(proto.data()), proto.size() * sizeof(float));
    const std::size_t at = bytes.find(needle);
    REQUIRE(at != std::string::npos);
    std::string flipped = bytes;
    flipped[at + 17] = char(flipped[at + 17] ^ 0x40);
    const std::string flippedPath = dir + "/flipped.dc3dcd";
    { std::ofstream(flippedPath, std::ios::binary).write(flipped.data(), std::streamsize(flipped.size())); }
    CHECK_THROWS_WITH(ChangeSegmentationModel::load(flippedPath), "checksum mismatch in tensor 'buffer/head.prototypes'");
  }
  const std::string garbage = dir + "/garbage.dc3dcd";
  { std::ofstream(garbage) << "this is not a model"; }
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(garbage), "garbage.dc3dcd: not a dc3dcd model");
  CHECK_THROWS_WITH(ChangeSegmentationModel::load(dir + "/absent.dc3dcd"), "absent.dc3dcd: no such model file");
}

TEST_CASE("bad batches and devices are clear Errors") {
  ModelConfig c = smallConfig(Backbone::EncoderFusion);
  ChangeSegmentationModel model(c, 1);
  NetworkBatch batch = batchFor(c, 3, 1);
  NetworkBatch b1 = batch;
  b1.epoch2.levels[1].neighbours.index[5] = b1.epoch2.levels[1].size() + 1;
  CHECK_THROWS_WITH(model.forward(b1), "network batch: epoch 2 level 1 neighbours: entry 5");
  NetworkBatch b2 = batch;
  b2.epoch1.levels.pop_back();
  CHECK_THROWS_WITH(model.forward(b2), "epoch 1: expected 3 levels, found 2");
  NetworkBatch b3 = batch;
  b3.crossNearest[2].index[0] = -1;
  CHECK_THROWS_WITH(model.forward(b3), "crossNearest level 2");
  ModelConfig plain = c;
  plain.network.inputFeatures = false;
  ChangeSegmentationModel plainModel(plain, 1);
  CHECK_THROWS_WITH(plainModel.forward(batch), "expected 1 input feature channels");
  CHECK_THROWS_WITH(parseComputeDevice("gpu"), "--device: expected cpu or cuda");
  if (!cudaAvailable()) CHECK_THROWS_WITH(ChangeSegmentationModel(c, 1, ComputeDevice::Cuda), "--device cuda: no CUDA device");
}

namespace {

ModelConfig classifierConfig(int classes) {
  ModelConfig c = smallConfig(Backbone::EncoderFusion);
  c.network.dropout = 0;
  c.network.head = HeadKind::Classifier;
  c.network.clusters = classes;
  c.classes = R"({"name": "three", "classes": [{"id": 0, "name": "a"}, {"id": 4, "name": "b"}, {"id": 9, "name": "c"}]})";
  return c;
}

}  // namespace

TEST_CASE("classifier head: weighted NLL over labelled points, -1 left out, point weights, accuracy") {
  const ModelConfig c = classifierConfig(3);
  ChangeSegmentationModel model(c, 9), twin(c, 9);
  CHECK(model.prototypes().empty());
  CHECK_THROWS_WITH(model.setPrototypes(randomCentroids(3, 64, 1).data(), 3, 64), "classifier head");
  const NetworkBatch batch = batchFor(c, 4, 1);
  const std::size_t n = batch.labels2.size();
  std::vector<std::int32_t> labels(n);
  std::vector<float> pointWeight(n);
  for (std::size_t i = 0; i < n; ++i) {
    labels[i] = i % 4 == 3 ? -1 : std::int32_t(i % 3);  // a quarter without a label
    pointWeight[i] = 0.5f + float(i % 5);
  }
  const std::vector<float> w{0.2f, 0.3f, 0.5f};
  const ModelOutput out = twin.forward(batch, true);
  CHECK_EQ(out.clusters, 3);
  double num = 0, den = 0;
  std::int64_t labelled = 0, correct = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (labels[i] < 0) continue;
    const int y = labels[i];
    const double rw = double(w[y]) * pointWeight[i];
    num += rw * -out.logProbs[i * 3 + y];
    den += rw;
    ++labelled;
    const float* p = &out.logProbs[i * 3];
    correct += int(std::max_element(p, p + 3) - p) == y;
  }
  SgdSettings sgd;
  const TrainStepResult r = model.trainStep(batch, labels, w, sgd, nullptr, &pointWeight);
  CHECK_NEAR(r.nll, num / den, 1e-4 * std::fabs(num / den));
  CHECK_EQ(r.labelled, labelled);
  CHECK_EQ(r.correct, correct);
  // A few steps on these labels raise the training accuracy.
  sgd.learningRate = 1e-2;
  TrainStepResult last = r;
  for (int step = 0; step < 15; ++step) last = model.trainStep(batch, labels, w, sgd, nullptr, &pointWeight);
  CHECK(last.nll < 0.8 * r.nll);
  CHECK(last.correct > r.correct);
  // Bad labels and weights.
  std::vector<std::int32_t> bad = labels;
  bad[0] = 3;
  CHECK_THROWS_WITH(model.trainStep(batch, bad, w, sgd), "out of range");
  std::vector<float> negative = pointWeight;
  negative[1] = -1;
  CHECK_THROWS_WITH(model.trainStep(batch, labels, w, sgd, nullptr, &negative), "point weights");
  std::vector<std::int32_t> none(n, -1);
  CHECK_THROWS_WITH(model.trainStep(batch, none, w, sgd), "weight 0");
}

TEST_CASE("prototype head: no point weights") {  // -1 labels: "points labelled -1 are left out"
  ModelConfig c = smallConfig(Backbone::Siamese);
  ChangeSegmentationModel model(c, 2);
  const NetworkBatch batch = batchFor(c, 6, 1);
  const std::vector<float> ones(batch.labels2.size(), 1.0f);
  CHECK_THROWS_WITH(model.trainStep(batch, {}, uniformWeights(8), SgdSettings(), nullptr, &ones), "classifier head");
}

TEST_CASE("withClassifier: the DC3DCD model's features, logits f·W; saved and loaded with its classes") {
  ModelConfig c = smallConfig(Backbone::EncoderFusion);
  ChangeSegmentationModel dc(c, 3);
  dc.setPrototypes(randomCentroids(8, 64, 5).data(), 8, 64);
  const ModelConfig target = classifierConfig(3);
  const std::vector<float> rows = randomCentroids(3, 64, 7);
  ChangeSegmentationModel refined = dc.withClassifier(3, target.classes, rows);
  CHECK(refined.config().network.head == HeadKind::Classifier);
  CHECK_EQ(refined.config().network.clusters, 3);
  const NetworkBatch batch = batchFor(c, 8, 1);
  const ModelOutput a = dc.forward(batch, false), b = refined.forward(batch, false);
  CHECK(maxAbsDifference(a.features, b.features) < 1e-6);
  // logits = f · W (bias 0): the log-softmax of that.
  for (std::int64_t i = 0; i < b.points; i += 17) {
    double l[3], mx = -1e30, s = 0;
    for (int k = 0; k < 3; ++k) {
      l[k] = 0;
      for (int d = 0; d < 64; ++d) l[k] += double(b.features[std::size_t(i) * 64 + d]) * rows[std::size_t(k) * 64 + d];
      mx = std::max(mx, l[k]);
    }
    for (double x : l) s += std::exp(x - mx);
    for (int k = 0; k < 3; ++k) CHECK_NEAR(b.logProbs[std::size_t(i) * 3 + k], l[k] - mx - std::log(s), 1e-4);
  }
  const std::string path = test::tempDir() + "/classifier.dc3dcd";
  refined.save(path);
  ChangeSegmentationModel back = ChangeSegmentationModel::load(path);
  CHECK(back.config().classes == refined.config().classes);
  CHECK(maxAbsDifference(back.forward(batch, false).logProbs, b.logProbs) < 1e-6);
  // A model file's config without its classes is refused (a classifier head needs them).
  ModelConfig noClasses = refined.config();
  noClasses.classes.clear();
  CHECK_THROWS_WITH(ModelConfig::fromJson(noClasses.toJson(), "x.json"), "classes");
  CHECK_THROWS_WITH(dc.withClassifier(3, target.classes, std::vector<float>(5)), "initial weights");
}
