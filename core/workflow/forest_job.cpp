#include "workflow/forest_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/error.h"
#include "common/log.h"
#include "common/parallel_chunks.h"
#include "common/stopwatch.h"
#include "geometry/kd_tree.h"
#include "workflow/baseline_job.h"

namespace dc3dcd {

namespace {

constexpr const char* kForestFormat = "dc3dcd-forest";

// The forest's rows, one per epoch-2 point: f0..f9, then the change context where the forest
// takes it; a non-finite value (none expected) becomes 0, counted.
std::vector<float> featureRows(const EpochPair& pair, bool changeContext, const ChangeContextOptions& contextOptions,
                               Progress& progress) {
  std::vector<float> rows = featuresFromChannels(pair.epoch2(), pair.name2()).values;
  if (changeContext) {
    const std::vector<float> context = changeContextFeatures(pair, contextOptions, progress);
    const std::size_t n = pair.epoch2().size(), a = kHandCraftedFeatures, b = kChangeContextFeatures;
    rows.resize(n * (a + b));
    for (std::size_t i = n; i-- > 0;) {  // in place, last row first: row i moves only to higher addresses
      std::copy_backward(rows.begin() + std::ptrdiff_t(i * a), rows.begin() + std::ptrdiff_t(i * a + a),
                         rows.begin() + std::ptrdiff_t(i * (a + b) + a));
      std::copy_n(context.data() + i * b, b, rows.data() + i * (a + b) + a);
    }
  }
  std::size_t bad = 0;
  for (float& v : rows)
    if (!std::isfinite(v)) v = 0, ++bad;
  if (bad) logWarning(pair.name2() + ": " + std::to_string(bad) + " non-finite feature values taken as 0 by the random forest");
  return rows;
}

// Per class, its share of the labelled points (the forest's rows are drawn class-balanced, so its
// votes know nothing of how rare a class is: the prior weighting below puts that back).
std::vector<double> labelShares(const std::vector<std::int32_t>& label, int classes) {
  std::vector<double> share(std::size_t(std::max(classes, 0)), 0.0);
  std::size_t labelled = 0;
  for (std::int32_t l : label)
    if (l >= 0 && l < classes) share[std::size_t(l)] += 1, ++labelled;
  for (double& s : share) s /= double(std::max<std::size_t>(labelled, 1));
  return share;
}

nlohmann::json featureJson(const FeatureOptions& f) { return {{"knn", f.knn}, {"radius_m", f.radius}}; }

}  // namespace

int ForestModel::inputCount() const { return kHandCraftedFeatures + (changeContext ? kChangeContextFeatures : 0); }

void ForestModel::save(const std::string& path) const { forest.save(path, header); }

ForestModel ForestModel::load(const std::string& path) {
  ForestModel m;
  m.forest = RandomForest::load(path, &m.header);
  if (m.header.value("format", std::string()) != kForestFormat || !m.header.contains("schema") ||
      !m.header.contains("features") || !m.header["features"].is_object())
    throwFileError(path, "corrupt random-forest header (format, schema, features)");
  m.schema = ClassSchema::fromJson(m.header["schema"], path + " (schema)");
  const nlohmann::json& f = m.header["features"];
  if (!f.value("knn", nlohmann::json()).is_number_unsigned() || !f.value("radius_m", nlohmann::json()).is_number())
    throwFileError(path, "corrupt random-forest header (features.knn, features.radius_m)");
  m.features.knn = f["knn"].get<std::size_t>();
  m.features.radius = f["radius_m"].get<float>();
  // Forests saved before the vote's settings were kept predicted with neither: they still do.
  const nlohmann::json forest = m.header.value("forest", nlohmann::json::object());
  const nlohmann::json radius = forest.value("vote_radius_m", nlohmann::json(0.0)),
                       weight = forest.value("prior_weight", nlohmann::json(0.0));
  const auto finiteAtLeast0 = [](const nlohmann::json& v) { return v.is_number() && v.get<double>() >= 0 && std::isfinite(v.get<double>()); };
  if (!finiteAtLeast0(radius) || !finiteAtLeast0(weight))
    throwFileError(path, "corrupt random-forest header (forest.vote_radius_m, forest.prior_weight)");
  m.voteRadius = radius.get<float>();
  m.priorWeight = weight.get<double>();
  // Forests saved before the change context took the hand-crafted features alone.
  const nlohmann::json inputs = forest.value("inputs", nlohmann::json("hand-crafted")),
                       reach = forest.value("context_radius_m", nlohmann::json(0.0));
  if (!inputs.is_string() || (inputs != "hand-crafted" && inputs != "hand-crafted+change") || !finiteAtLeast0(reach))
    throwFileError(path, "corrupt random-forest header (forest.inputs, forest.context_radius_m)");
  m.changeContext = inputs == "hand-crafted+change";
  m.contextRadius = reach.get<float>();
  // Forests saved before the own epoch's top took the local stability (0).
  const nlohmann::json ownTop = forest.value("context_own_top_m", nlohmann::json(0.0));
  if (!finiteAtLeast0(ownTop)) throwFileError(path, "corrupt random-forest header (forest.context_own_top_m)");
  m.contextOwnTop = ownTop.get<float>();
  if (m.changeContext && !(m.contextRadius > 0)) throwFileError(path, "corrupt random-forest header (forest.context_radius_m)");
  if (m.schema.size() != m.forest.classes() || m.forest.dims() != m.inputCount())
    throwFileError(path, "the forest's classes or features do not match its header");
  const nlohmann::json shares = m.header.value("class_shares", nlohmann::json::array());
  if (m.priorWeight > 0 && (!shares.is_array() || shares.size() != std::size_t(m.schema.size())))
    throwFileError(path, "corrupt random-forest header (class_shares: one per class)");
  for (const nlohmann::json& v : shares) {
    if (!finiteAtLeast0(v)) throwFileError(path, "corrupt random-forest header (class_shares)");
    m.classShares.push_back(v.get<double>());
  }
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
  if (options.changeContext && !(options.contextRadius > 0))
    throw Error("random forest: the change context needs a radius > 0 m");
  std::vector<float> rows;
  std::vector<std::int32_t> label;
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const std::vector<float> f =
        featureRows(*pairs[t], options.changeContext, {options.contextRadius, options.contextOwnTop}, noProgress());
    rows.insert(rows.end(), f.begin(), f.end());
    label.insert(label.end(), r.labels.tiles[t].classIndex.begin(), r.labels.tiles[t].classIndex.end());
  }
  t0 = std::chrono::steady_clock::now();
  SubProgress growing(progress, 0.6, 1.0);
  ForestModel& m = r.model;
  m.changeContext = options.changeContext;
  m.contextRadius = options.changeContext ? options.contextRadius : 0.0f;
  m.contextOwnTop = options.changeContext ? options.contextOwnTop : 0.0f;
  m.forest = RandomForest::train(rows, m.inputCount(), label, r.labels.schema.size(), options, growing);
  r.trainSeconds = secondsSince(t0);
  m.schema = r.labels.schema;
  m.features = features;
  m.voteRadius = options.voteRadius;
  m.priorWeight = options.priorWeight;
  m.classShares = labelShares(label, m.schema.size());
  nlohmann::json inputs = nlohmann::json::array();
  for (const PairFiles& f : files) inputs.push_back({{"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"name", f.name}});
  m.header = {{"format", kForestFormat}, {"schema", m.schema.toJson()}, {"features", featureJson(features)},
              {"forest", options.toJson()}, {"class_shares", m.classShares}, {"labels", r.labels.record},
              {"inputs", inputs}};
  return r;
}

ForestPrediction predictForest(const ForestModel& model, EpochPair& pair, Progress& progress) {
  ForestPrediction p;
  auto t0 = std::chrono::steady_clock::now();
  SubProgress featuring(progress, 0.0, 0.6), context(progress, 0.6, 0.75), predicting(progress, 0.75, 1.0);
  ensureFeatureChannels(pair, model.features, featuring);
  p.featureSeconds = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<float> shares = model.forest.voteShares(featureRows(pair, model.changeContext, model.contextOptions(), context), predicting);
  if (model.voteRadius > 0)
    shares = neighbourhoodVotes(pair.epoch2(), shares, model.forest.classes(), model.voteRadius, predicting);
  if (model.priorWeight > 0) weighVotesByPrior(shares, model.classShares, model.priorWeight);
  std::vector<std::int32_t> cls;
  winningClasses(shares, model.forest.classes(), cls, p.confidence);
  p.code.resize(cls.size());
  for (std::size_t i = 0; i < cls.size(); ++i) p.code[i] = model.schema.ids[std::size_t(cls[i])];
  p.predictSeconds = secondsSince(t0);
  return p;
}

std::vector<float> neighbourhoodVotes(const PointCloud& cloud, const std::vector<float>& shares, int classes,
                                      float radius, Progress& progress) {
  const std::size_t n = cloud.size(), c = std::size_t(classes);
  if (shares.size() != n * c) throw Error("neighbourhood votes: " + std::to_string(shares.size()) + " shares for " +
                                          std::to_string(n) + " points of " + std::to_string(c) + " classes");
  constexpr std::size_t kMaxNeighbours = 64, kChunk = 1 << 14;  // a chunk's table: 1 MB of neighbours
  const KdTree tree(cloud);
  std::vector<float> mean(n * c, 0.0f);
  parallelForChunks((n + kChunk - 1) / kChunk, progress, [&](std::size_t chunk, NoChunkState&) {
    const std::size_t begin = chunk * kChunk, rows = std::min(kChunk, n - begin);
    const NeighbourTable near = tree.radiusBatch(cloud.positions() + 3 * begin, rows, radius, kMaxNeighbours);
    for (std::size_t r = 0; r < rows; ++r) {
      float* out = mean.data() + (begin + r) * c;
      const std::size_t count = near.count(r);
      for (std::size_t k = 0; k < count; ++k) {
        const float* s = shares.data() + std::size_t(near.at(r, k)) * c;
        for (std::size_t j = 0; j < c; ++j) out[j] += s[j];
      }
      for (std::size_t j = 0; j < c && count; ++j) out[j] /= float(count);
    }
  }, 1);
  return mean;
}

void weighVotesByPrior(std::vector<float>& shares, const std::vector<double>& classShare, double weight) {
  const std::size_t c = classShare.size();
  if (c == 0 || shares.size() % c) throw Error("prior weighting: " + std::to_string(shares.size()) + " votes are not rows of " +
                                               std::to_string(c) + " classes");
  std::vector<float> factor(c);
  for (std::size_t j = 0; j < c; ++j) factor[j] = float(std::pow(std::max(classShare[j], 1e-6), weight));
  for (std::size_t i = 0; i + c <= shares.size(); i += c) {
    float sum = 0;
    for (std::size_t j = 0; j < c; ++j) sum += shares[i + j] *= factor[j];
    for (std::size_t j = 0; j < c && sum > 0; ++j) shares[i + j] /= sum;
  }
}

}  // namespace dc3dcd
