// Presets: paper.json reproduces the reference's numbers, cpu.json the small network; both yield
// the data pipeline's PyramidSpec; parsing is strict (unknown key, wrong type, out-of-range value,
// inconsistent list lengths → Error naming the file and key); JSON round trip.
#include <fstream>

#include "common/error.h"
#include "nn/model_config.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = test::tempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_CASE("paper preset = the reference's numbers") {
  const ModelConfig c = ModelConfig::preset("paper");
  const NetworkConfig& n = c.network;
  CHECK_EQ(c.name, std::string("paper"));
  CHECK(n.backbone == Backbone::EncoderFusion);
  CHECK(n.inputFeatures);
  CHECK_EQ(n.inputChannels(), 11);
  CHECK_EQ(n.levels, 5);
  CHECK(n.encoderWidths == std::vector<int>({128, 256, 512, 1024, 2048}));
  CHECK(n.decoderWidths == std::vector<int>({64, 128, 256, 512}));
  CHECK_EQ(n.simpleWidth, 64);
  CHECK_EQ(n.headWidth, 64);
  CHECK_EQ(n.clusters, 1000);
  CHECK_EQ(n.kernelPoints, 25);
  CHECK(n.maxNeighbours == std::vector<int>({25, 30, 38, 38, 38}));
  CHECK_EQ(n.bnMomentum, 0.02);
  CHECK_EQ(n.dropout, 0.5f);
  CHECK_EQ(c.data.firstGridSize, 1.0f);
  CHECK_EQ(c.data.cylinderRadius, 50.0f);
  CHECK_EQ(c.data.batchSize, 10);
  CHECK_EQ(c.training.learningRate, 1e-3);
  CHECK_EQ(c.training.momentum, 0.98);
  CHECK_EQ(c.training.weightDecay, 1e-3);
  CHECK_EQ(c.training.gradClipValue, 100.0);
  CHECK_EQ(c.training.l2Penalty, 1e-6);
  const PyramidSpec s = c.pyramidSpec();
  CHECK_EQ(s.levels, 5);
  CHECK_EQ(s.firstGridSize, 1.0f);
  CHECK_EQ(s.radiusFactor, 2.5f);
  CHECK(s.maxNeighbours == n.maxNeighbours);
  CHECK_EQ(c.gridSize(4), 16.0f);
  // The defaults of an empty preset are the paper's.
  const ModelConfig empty = ModelConfig::fromJson("{}", "<empty>");
  CHECK(empty.firstArchitectureDifference(c).empty());
}

TEST_CASE("cpu preset: 3 levels of plain blocks, 32/64/128, 15 kernel points, 20 m cylinders, batches of 4") {
  const ModelConfig c = ModelConfig::preset("cpu");
  CHECK(c.network.blocks == EncoderBlocks::Plain);
  CHECK(ModelConfig::preset("paper").network.blocks == EncoderBlocks::Bottleneck);
  CHECK_EQ(c.network.levels, 3);
  CHECK(c.network.encoderWidths == std::vector<int>({32, 64, 128}));
  CHECK_EQ(c.network.kernelPoints, 15);
  CHECK_EQ(c.data.cylinderRadius, 20.0f);
  CHECK_EQ(c.data.batchSize, 4);
  CHECK(c.data.samplesPerEpoch > 0);
  CHECK_EQ(c.training.epochs, 18);
  CHECK_EQ(c.training.supervisedEpochs, 54);  // supervised training's own, longer schedule
  CHECK_EQ(c.data.augmentMinKeep, 1.0f);      // DC3DCD: no density augmentation
  CHECK_EQ(c.data.supervisedAugmentMinKeep, 0.5f);
  CHECK_EQ(c.training.kmeansChangeBalance, 0.5);  // the k-means fitted to a change-balanced half of the rows
  CHECK_EQ(ModelConfig::preset("paper").training.kmeansChangeBalance, 0.0);  // the reference: every row
  CHECK_EQ(ModelConfig::fromJson("{}", "<old model>").training.kmeansChangeBalance, 0.0);
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"training": {"kmeansChangeBalance": 1.5}})", "b.json"),
                    "b.json: key 'training.kmeansChangeBalance': value 1.5 out of range");
  CHECK_EQ(c.pyramidSpec().levels, 3);
  CHECK_EQ(c.firstArchitectureDifference(ModelConfig::preset("paper")), std::string("network.blocks"));  // first in key order
}

TEST_CASE("JSON round trip") {
  ModelConfig c = ModelConfig::preset("cpu");
  c.network.backbone = Backbone::Siamese;
  c.network.clusters = 37;
  const ModelConfig back = ModelConfig::fromJson(c.toJson(), "<round trip>");
  CHECK_EQ(back.toJson(), c.toJson());
  CHECK(back.network.backbone == Backbone::Siamese);
}

TEST_CASE("encoder blocks: 'plain' or 'bottleneck'; a configuration without the key (older models) is bottleneck") {
  CHECK(ModelConfig::fromJson("{}", "<old model>").network.blocks == EncoderBlocks::Bottleneck);
  CHECK(ModelConfig::fromJson(R"({"network": {"blocks": "plain"}})", "<s>").network.blocks == EncoderBlocks::Plain);
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"blocks": "wide"}})", "p.json"),
                    "p.json: key 'network.blocks': expected \"bottleneck\" or \"plain\", found \"wide\"");
  // Widths need not be multiples of 4 with plain blocks (no width/4 bottleneck).
  CHECK(ModelConfig::fromJson(R"({"network": {"blocks": "plain", "levels": 2, "encoderWidths": [10, 22],
        "decoderWidths": [10], "maxNeighbours": [16, 16]}})", "<s>").network.encoderWidths[1] == 22);
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"levels": 2, "encoderWidths": [12, 22],
        "decoderWidths": [10], "maxNeighbours": [16, 16]}})", "q.json"),
                    "q.json: key 'network.encoderWidths': width 22 is not a multiple of 4 (bottleneck = width/4)");
}

TEST_CASE("strict parsing: errors name the file and the key") {
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("a.json", R"({"network": {"levls": 3}})")),
                    "a.json: unknown key 'network.levls'");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("b.json", R"({"colour": 1})")), "b.json: unknown key 'colour'");
  // A number too big for a double is JSON's out_of_range, not a parse_error (found by fuzz_json_preset).
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("huge.json", R"({"epochs": 6353e63033})")), "huge.json: invalid JSON");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("c.json", R"({"network": {"levels": "five"}})")),
                    "c.json: key 'network.levels': expected an integer");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("d.json", R"({"data": {"firstGridSize": -1}})")),
                    "d.json: key 'data.firstGridSize': value -1 out of range");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("e.json", R"({"network": {"backbone": "unet"}})")),
                    "key 'network.backbone': expected \"siamkpconv\" or \"efskpconv\"");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("f.json", R"({"network": {"levels": 3}})")),
                    "f.json: key 'network.encoderWidths': expected 3 entries (network.levels), found 5");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("g.json", R"({"network": {"encoderWidths": [128, 256, 510, 1024, 2048]}})")),
                    "not a multiple of 4");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("h.json", R"({"network": {"maxNeighbours": [25, 0, 38, 38, 38]}})")),
                    "key 'network.maxNeighbours': entry 0 out of range");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("i.json", "{ not json")), "i.json: invalid JSON");
  CHECK_THROWS_WITH(ModelConfig::fromFile(writeTemp("j.json", R"({"network": 3})")), "'network' must be a JSON object");
  CHECK_THROWS_WITH(ModelConfig::fromFile(test::tempDir() + "/absent.json"), "absent.json: cannot open preset");
  CHECK_THROWS_WITH(ModelConfig::preset("laptop"), "--preset: unknown preset 'laptop'");
  CHECK_THROWS_WITH(parseBackbone("kpconv"), "--backbone: expected siamkpconv or efskpconv");
}

TEST_CASE("change context: off in older models and the paper preset, on in cpu, 16 input channels when on, only with the features") {
  CHECK(!ModelConfig::fromJson("{}", "<old model>").network.changeContext);
  CHECK(!ModelConfig::preset("paper").network.changeContext);  // the reference's inputs
  CHECK(ModelConfig::preset("cpu").network.changeContext);
  CHECK_EQ(ModelConfig::preset("cpu").network.contextRadius, 0.75f);  // the own epoch's top in 3 m in place of f9's mean
  CHECK_EQ(ModelConfig::preset("cpu").network.contextOwnTop, 3.0f);
  const ModelConfig c = ModelConfig::fromJson(R"({"network": {"changeContext": true}})", "<c>");
  CHECK_EQ(c.network.inputChannels(), 16);
  CHECK_EQ(ModelConfig::fromJson("{}", "<old>").network.inputChannels(), 11);
  CHECK_EQ(c.firstArchitectureDifference(ModelConfig::fromJson("{}", "<old>")), "network.changeContext");
  // It follows f0..f9: without the features, not taken (the cpu preset with --no-features).
  const ModelConfig bare = ModelConfig::fromJson(R"({"network": {"changeContext": true, "inputFeatures": false}})", "x.json");
  CHECK(!bare.network.takesChangeContext());
  CHECK_EQ(bare.network.inputChannels(), 1);
}

TEST_CASE("change context options: older models 1.5 m and the stability; a range check; part of the architecture") {
  const ModelConfig old = ModelConfig::fromJson("{}", "<old model>");
  CHECK_EQ(old.network.contextRadius, 1.5f);
  CHECK_EQ(old.network.contextOwnTop, 0.0f);
  const ModelConfig c = ModelConfig::fromJson(R"({"network": {"changeContext": true, "contextRadius": 0.75, "contextOwnTop": 3}})", "<c>");
  CHECK_EQ(c.network.changeContextOptions().radius, 0.75f);
  CHECK_EQ(c.network.changeContextOptions().ownTopRadius, 3.0f);
  CHECK_EQ(c.network.inputChannels(), 16);  // c4' takes c4's place
  CHECK_EQ(ModelConfig::fromJson(c.toJson(), "<again>").network.contextOwnTop, 3.0f);
  CHECK_EQ(c.firstArchitectureDifference(ModelConfig::fromJson(R"({"network": {"changeContext": true, "contextRadius": 0.75}})", "<d>")),
           "network.contextOwnTop");
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"contextRadius": 0}})", "r.json"),
                    "r.json: key 'network.contextRadius': value 0 out of range");
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"contextOwnTop": -1}})", "o.json"),
                    "o.json: key 'network.contextOwnTop': value -1 out of range");
}

TEST_CASE("head: 'prototypes' (older models: no key) or 'classifier' with its classes; architecture includes both") {
  CHECK(ModelConfig::fromJson("{}", "<old model>").network.head == HeadKind::Prototypes);
  const std::string classifier = R"({"network": {"head": "classifier", "clusters": 2},
      "classes": {"name": "two", "classes": [{"id": 0, "name": "same"}, {"id": 1, "name": "other"}]}})";
  const ModelConfig c = ModelConfig::fromJson(classifier, "<s>");
  CHECK(c.network.head == HeadKind::Classifier);
  CHECK(c.classes.find("\"other\"") != std::string::npos);
  CHECK_EQ(ModelConfig::fromJson(c.toJson(), "<round trip>").toJson(), c.toJson());
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"head": "classifier"}})", "h.json"),
                    "h.json: key 'classes': a classifier head needs its classes");
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"network": {"head": "linear"}})", "h.json"),
                    "key 'network.head': expected \"prototypes\" or \"classifier\"");
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"classes": {"name": "x"}})", "h.json"), "only a classifier head");
  CHECK_THROWS_WITH(ModelConfig::fromJson(R"({"classes": 3})", "h.json"), "expected a class schema object");
  ModelConfig other = c;
  other.classes = R"({"name": "two", "classes": [{"id": 0, "name": "same"}, {"id": 2, "name": "other"}]})";
  CHECK_EQ(c.firstArchitectureDifference(other), std::string("classes"));
  CHECK_EQ(c.firstArchitectureDifference(ModelConfig::fromJson("{}", "<s>")).substr(0, 8), std::string("network."));
}
