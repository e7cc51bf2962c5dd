#include "workflow/forest_job.h"

#include <chrono>
#include <cmath>

#include "common/error.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "workflow/baseline_job.h"

namespace dc3dcd {

namespace {

constexpr const char* kForestFormat = "dc3dcd-forest";

// f0..f9 of epoch 2, one row per point; a non-finite value (none expected) becomes 0, counted.
std::vector<float> featureRows(const PointCloud& epoch2, const std::string& name) {
  std::vector<float> rows = featuresFromChannels(epoch2).values;
  std::size_t bad = 0;
  for (float& v : rows)
    if (!std::isfinite(v)) v = 0, ++bad;
  if (bad) logWarning(name + ": " + std::to_string(bad) + " non-finite feature values taken as 0 by the random forest");
  return rows;
}

nlohmann::json featureJson(const FeatureOptions& f) { return {{"knn", f.knn}, {"radius_m", f.radius}}; }

}  // namespace

void ForestModel::save(const std::string& path) const { forest.save(path, header); }

ForestModel ForestModel::load(const std::string& path) {
  ForestModel m;
  m.forest = RandomForest::load(path, &m.header);
  if (m.header.value("format", std::string()) != kForestFormat || !m.header.contains("schema") ||
      !m.header.contains("features") || !m.header["features"].is_object())
    throwFileError(path, "corrupt random-forest header (format, schema, features)");
  m.schema = ClassSchema::fromJson(m.header["schema"], path + " (schema)");
  if (m.schema.size() != m.forest.classes() || m.forest.dims() != kHandCraftedFeatures)
    throwFileError(path, "the forest's classes or features do not match its header");
  const nlohmann::json& f = m.header["features"];
  if (!f.value("knn", nlohmann::json()).is_number_unsigned() || !f.value("radius_m", nlohmann::json()).is_number())
    throwFileError(path, "corrupt random-forest header (features.knn, features.radius_m)");
  m.features.knn = f["knn"].get<std::size_t>();
  m.features.radius = f["radius_m"].get<float>();
  return m;
}

ForestTrainResult trainForestBaseline(const std::vector<EpochPair*>& pairs, const std::vector<PairFiles>& files,
                                      const LabelOptions& labels, const ForestOptions& options,
                                      const FeatureOptions& features, Progress& progress) {
  ForestTrainResult r;
  if (std::string why; !RandomForest::available(&why)) throw Error("random forest: " + why);  // before minutes of features
  auto t0 = std::chrono::steady_clock::now();
  SubProgress featuring(progress, 0.0, 0.6);
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    SubProgress one(featuring, double(t) / double(pairs.size()), double(t + 1) / double(pairs.size()));
    ensureFeatureChannels(*pairs[t], features, one);
  }
  r.featureSeconds = secondsSince(t0);
  std::vector<const EpochPair*> constPairs(pairs.begin(), pairs.end());
  r.labels = readTrainingLabels(labels, files, constPairs);
  std::vector<float> rows;
  std::vector<std::int32_t> label;
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const std::vector<float> f = featureRows(pairs[t]->epoch2(), files[t].epoch2);
    rows.insert(rows.end(), f.begin(), f.end());
    label.insert(label.end(), r.labels.tiles[t].classIndex.begin(), r.labels.tiles[t].classIndex.end());
  }
  t0 = std::chrono::steady_clock::now();
  SubProgress growing(progress, 0.6, 1.0);
  ForestModel& m = r.model;
  m.forest = RandomForest::train(rows, kHandCraftedFeatures, label, r.labels.schema.size(), options, growing);
  r.trainSeconds = secondsSince(t0);
  m.schema = r.labels.schema;
  m.features = features;
  nlohmann::json inputs = nlohmann::json::array();
  for (const PairFiles& f : files) inputs.push_back({{"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"name", f.name}});
  m.header = {{"format", kForestFormat}, {"schema", m.schema.toJson()}, {"features", featureJson(features)},
              {"forest", options.toJson()}, {"labels", r.labels.record}, {"inputs", inputs}};
  return r;
}

ForestPrediction predictForest(const ForestModel& model, EpochPair& pair, Progress& progress) {
  ForestPrediction p;
  auto t0 = std::chrono::steady_clock::now();
  SubProgress featuring(progress, 0.0, 0.7), predicting(progress, 0.7, 1.0);
  ensureFeatureChannels(pair, model.features, featuring);
  p.featureSeconds = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<std::int32_t> cls;
  model.forest.predict(featureRows(pair.epoch2(), pair.name2()), cls, p.confidence, predicting);
  p.code.resize(cls.size());
  for (std::size_t i = 0; i < cls.size(); ++i) p.code[i] = model.schema.ids[std::size_t(cls[i])];
  p.predictSeconds = secondsSince(t0);
  return p;
}

}  // namespace dc3dcd
