#include "nn/model_config.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/resources.h"

namespace dc3dcd {
namespace {

using nlohmann::json;

// One key of a section: how to read it (with range check) and how to write it.
struct Field {
  std::function<void(const json&)> read;  // throws std::string (the reason) on a bad value
  std::function<json()> write;
};
using Section = std::map<std::string, Field>;

template <class T>
T as(const json& v) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) throw std::string("expected true or false");
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) throw std::string("expected an integer");
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!v.is_number()) throw std::string("expected a number");
  } else {
    if (!v.is_string()) throw std::string("expected a string");
  }
  return v.get<T>();
}

template <class T>
Field number(T& target, T lo, T hi) {
  return {[&target, lo, hi](const json& v) {
            const T x = as<T>(v);
            if (!(x >= lo && x <= hi)) {
              std::ostringstream s;
              s << "value " << x << " out of range [" << lo << ", " << hi << "]";
              throw s.str();
            }
            target = x;
          },
          [&target] { return json(target); }};
}

Field flag(bool& target) {
  return {[&target](const json& v) { target = as<bool>(v); }, [&target] { return json(target); }};
}

Field text(std::string& target) {
  return {[&target](const json& v) { target = as<std::string>(v); }, [&target] { return json(target); }};
}

Field intList(std::vector<int>& target, int lo, int hi) {
  return {[&target, lo, hi](const json& v) {
            if (!v.is_array()) throw std::string("expected an array of integers");
            std::vector<int> out;
            for (const json& e : v) {
              const int x = as<int>(e);
              if (x < lo || x > hi)
                throw "entry " + std::to_string(x) + " out of range [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]";
              out.push_back(x);
            }
            target = out;
          },
          [&target] { return json(target); }};
}

Field choice(std::string& target, std::vector<std::string> words) {
  return {[&target, words](const json& v) {
            const std::string w = as<std::string>(v);
            std::string known;
            for (const std::string& x : words) {
              if (w == x) {
                target = w;
                return;
              }
              known += (known.empty() ? "\"" : ", \"") + x + "\"";
            }
            throw "expected one of " + known + ", found \"" + w + "\"";
          },
          [&target] { return json(target); }};
}

// An enum spelt as one of a few words in the file.
template <class E>
Field wordField(E& target, std::vector<std::pair<std::string, E>> words) {
  return {[&target, words](const json& v) {
            const std::string w = as<std::string>(v);
            std::string known;
            for (const auto& [word, value] : words) {
              if (w == word) {
                target = value;
                return;
              }
              known += (known.empty() ? "\"" : " or \"") + word + "\"";
            }
            throw "expected " + known + ", found \"" + w + "\"";
          },
          [&target, words] {
            for (const auto& [word, value] : words)
              if (value == target) return json(word);
            return json();
          }};
}

Field headField(HeadKind& target) {
  return {[&target](const json& v) {
            const std::string w = as<std::string>(v);
            if (w == "prototypes") target = HeadKind::Prototypes;
            else if (w == "classifier") target = HeadKind::Classifier;
            else throw "expected \"prototypes\" or \"classifier\", found \"" + w + "\"";
          },
          [&target] { return json(target == HeadKind::Classifier ? "classifier" : "prototypes"); }};
}

struct Schema {
  Section top, network, data, training;
};

Schema schemaOf(ModelConfig& c) {
  Schema s;
  s.top["name"] = text(c.name);
  s.top["description"] = text(c.description);
  NetworkConfig& n = c.network;
  s.network["backbone"] = wordField(n.backbone, {{"siamkpconv", Backbone::Siamese}, {"efskpconv", Backbone::EncoderFusion}});
  s.network["inputFeatures"] = flag(n.inputFeatures);
  s.network["changeContext"] = flag(n.changeContext);
  s.network["contextRadius"] = number(n.contextRadius, 0.05f, 100.f);
  s.network["contextOwnTop"] = number(n.contextOwnTop, 0.f, 100.f);
  s.network["blocks"] = wordField(n.blocks, {{"bottleneck", EncoderBlocks::Bottleneck}, {"plain", EncoderBlocks::Plain}});
  s.network["levels"] = number(n.levels, 1, 8);
  s.network["encoderWidths"] = intList(n.encoderWidths, 4, 1 << 16);
  s.network["simpleWidth"] = number(n.simpleWidth, 1, 1 << 16);
  s.network["decoderWidths"] = intList(n.decoderWidths, 1, 1 << 16);
  s.network["headWidth"] = number(n.headWidth, 1, 1 << 16);
  s.network["head"] = headField(n.head);
  s.network["clusters"] = number(n.clusters, 1, 1 << 20);
  s.network["kernelPoints"] = number(n.kernelPoints, 2, 200);
  s.network["maxNeighbours"] = intList(n.maxNeighbours, 1, 1000);
  s.network["kpExtentFactor"] = number(n.kpExtentFactor, 1e-3f, 100.f);
  s.network["kernelRadiusFactor"] = number(n.kernelRadiusFactor, 1e-3f, 100.f);
  s.network["searchRadiusFactor"] = number(n.searchRadiusFactor, 1e-3f, 100.f);
  s.network["bnMomentum"] = number(n.bnMomentum, 0.0, 1.0);
  s.network["bnEps"] = number(n.bnEps, 0.0, 1.0);
  s.network["encoderSlope"] = number(n.encoderSlope, 0.f, 1.f);
  s.network["decoderSlope"] = number(n.decoderSlope, 0.f, 1.f);
  s.network["dropout"] = number(n.dropout, 0.f, 0.99f);
  DataConfig& d = c.data;
  s.data["firstGridSize"] = number(d.firstGridSize, 1e-3f, 1e3f);
  s.data["cylinderRadius"] = number(d.cylinderRadius, 1e-2f, 1e5f);
  s.data["batchSize"] = number(d.batchSize, 1, 1 << 12);
  s.data["samplesPerEpoch"] = number(d.samplesPerEpoch, 1, 1 << 30);
  s.data["gridCentres"] = choice(d.gridCentres, {"voxel3d", "column2d"});
  s.data["gridSpacing"] = number(d.gridSpacing, 0.f, 1e5f);
  s.data["augmentMinKeep"] = number(d.augmentMinKeep, 0.05f, 1.f);
  s.data["supervisedAugmentMinKeep"] = number(d.supervisedAugmentMinKeep, 0.f, 1.f);
  TrainingConfig& t = c.training;
  s.training["epochs"] = number(t.epochs, 0, 1 << 20);
  s.training["supervisedEpochs"] = number(t.supervisedEpochs, 0, 1 << 20);
  s.training["learningRate"] = number(t.learningRate, 0.0, 10.0);
  s.training["momentum"] = number(t.momentum, 0.0, 1.0);
  s.training["weightDecay"] = number(t.weightDecay, 0.0, 1.0);
  s.training["gradClipValue"] = number(t.gradClipValue, 0.0, 1e12);
  s.training["l2Penalty"] = number(t.l2Penalty, 0.0, 1.0);
  s.training["lrDecay"] = number(t.lrDecay, 0.0, 1.0);
  s.training["kmeansInitBatches"] = number(t.kmeansInitBatches, 1, 1 << 20);
  s.training["kmeansChunkBatches"] = number(t.kmeansChunkBatches, 1, 1 << 20);
  s.training["kmeansIterations"] = number(t.kmeansIterations, 1, 1 << 20);
  s.training["closingClustering"] = flag(t.closingClustering);
  s.training["clusterCylinders"] = number(t.clusterCylinders, 0, 1 << 30);
  s.training["kmeansChangeBalance"] = number(t.kmeansChangeBalance, 0.0, 1.0);
  return s;
}

void readSection(const json& j, const Section& section, const std::string& prefix,
                 const std::string& source) {
  if (!j.is_object()) throwFileError(source, "'" + prefix + "' must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    auto f = section.find(it.key());
    if (f == section.end()) throwFileError(source, "unknown key '" + key + "'");
    try {
      f->second.read(it.value());
    } catch (const std::string& why) {
      throwFileError(source, "key '" + key + "': " + why);
    }
  }
}

json writeSection(const Section& section) {
  json j = json::object();
  for (const auto& [k, f] : section) j[k] = f.write();
  return j;
}

void checkConsistency(const ModelConfig& c, const std::string& source) {
  const NetworkConfig& n = c.network;
  auto fail = [&](const std::string& key, const std::string& why) {
    throwFileError(source, "key '" + key + "': " + why);
  };
  const std::string levels = std::to_string(n.levels);
  if (int(n.encoderWidths.size()) != n.levels)
    fail("network.encoderWidths", "expected " + levels + " entries (network.levels), found " +
                                      std::to_string(n.encoderWidths.size()));
  for (int w : n.encoderWidths)
    if (n.blocks == EncoderBlocks::Bottleneck && w % 4 != 0) fail("network.encoderWidths", "width " + std::to_string(w) + " is not a multiple of 4 (bottleneck = width/4)");
  if (int(n.decoderWidths.size()) != n.levels - 1)
    fail("network.decoderWidths", "expected " + std::to_string(n.levels - 1) +
                                      " entries (network.levels - 1), found " + std::to_string(n.decoderWidths.size()));
  if (n.head == HeadKind::Classifier && c.classes.empty())
    fail("classes", "a classifier head needs its classes (the class schema)");
  if (n.head == HeadKind::Prototypes && !c.classes.empty())
    fail("classes", "only a classifier head has classes");
  if (int(n.maxNeighbours.size()) != n.levels)
    fail("network.maxNeighbours", "expected " + levels + " entries (network.levels), found " +
                                      std::to_string(n.maxNeighbours.size()));
}

}  // namespace

std::string backboneName(Backbone b) { return b == Backbone::Siamese ? "siamkpconv" : "efskpconv"; }

Backbone parseBackbone(const std::string& word) {
  if (word == "siamkpconv") return Backbone::Siamese;
  if (word == "efskpconv") return Backbone::EncoderFusion;
  throw UsageError("--backbone: expected siamkpconv or efskpconv, found '" + word + "'");
}

float ModelConfig::gridSize(int level) const { return data.firstGridSize * std::ldexp(1.0f, level); }

PyramidSpec ModelConfig::pyramidSpec() const {
  PyramidSpec s;
  s.firstGridSize = data.firstGridSize;
  s.levels = network.levels;
  // The search radius is searchRadiusFactor × σ, and σ = kpExtentFactor × support grid size.
  s.radiusFactor = network.searchRadiusFactor * network.kpExtentFactor;
  s.maxNeighbours = network.maxNeighbours;
  return s;
}

std::string ModelConfig::toJson() const {
  ModelConfig copy = *this;
  Schema s = schemaOf(copy);
  json j = writeSection(s.top);
  j["network"] = writeSection(s.network);
  j["data"] = writeSection(s.data);
  j["training"] = writeSection(s.training);
  if (!classes.empty()) j["classes"] = json::parse(classes);
  return j.dump(2);
}

ModelConfig ModelConfig::fromJson(const std::string& textIn, const std::string& source) {
  json j;
  try {
    j = json::parse(textIn);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number too big
    throwFileError(source, std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object()) throwFileError(source, "expected a JSON object");
  ModelConfig c;
  Schema s = schemaOf(c);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    if (key == "network") readSection(it.value(), s.network, "network", source);
    else if (key == "data") readSection(it.value(), s.data, "data", source);
    else if (key == "training") readSection(it.value(), s.training, "training", source);
    else if (key == "classes") {
      if (!it.value().is_object()) throwFileError(source, "key 'classes': expected a class schema object");
      c.classes = it.value().dump();
    }
    else if (s.top.count(key)) readSection(json{{key, it.value()}}, s.top, "", source);
    else throwFileError(source, "unknown key '" + key + "'");
  }
  checkConsistency(c, source);
  return c;
}

ModelConfig ModelConfig::fromFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "cannot open preset");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return fromJson(buffer.str(), path);
}

std::string defaultPresetDir() { return resourcePath("presets"); }

ModelConfig ModelConfig::preset(const std::string& nameOrPath) {
  const bool isPath = nameOrPath.find('/') != std::string::npos ||
                      (nameOrPath.size() > 5 && nameOrPath.substr(nameOrPath.size() - 5) == ".json");
  if (isPath) return fromFile(nameOrPath);
  const std::string path = (std::filesystem::path(defaultPresetDir()) / (nameOrPath + ".json")).string();
  if (!std::filesystem::exists(path))
    throw UsageError("--preset: unknown preset '" + nameOrPath + "' (no " + path + ")");
  return fromFile(path);
}

std::string ModelConfig::firstArchitectureDifference(const ModelConfig& other) const {
  const json a = json::parse(toJson()), b = json::parse(other.toJson());
  for (auto it = a["network"].begin(); it != a["network"].end(); ++it)
    if (b["network"][it.key()] != it.value()) return "network." + it.key();
  if (a["data"]["firstGridSize"] != b["data"]["firstGridSize"]) return "data.firstGridSize";
  if (a.value("classes", json()) != b.value("classes", json())) return "classes";
  return {};
}

}  // namespace dc3dcd
