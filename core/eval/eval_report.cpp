#include "eval/eval_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace dc3dcd {

namespace {

std::string percent(double v) {
  if (std::isnan(v)) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f%%", 100 * v);
  return buf;
}

std::string padRight(const std::string& s, std::size_t width) {
  // Width in characters, counting UTF-8 continuation bytes as nothing (for "—").
  std::size_t chars = 0;
  for (unsigned char ch : s) chars += (ch & 0xC0) != 0x80;
  return s + std::string(chars < width ? width - chars : 0, ' ');
}

std::string padLeft(const std::string& s, std::size_t width) {
  std::size_t chars = 0;
  for (unsigned char ch : s) chars += (ch & 0xC0) != 0x80;
  return std::string(chars < width ? width - chars : 0, ' ') + s;
}

nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

std::vector<std::int32_t> toClassIndices(const std::vector<std::int32_t>& ids, const ClassSchema& schema,
                                         const char* what) {
  const int maxId = schema.ids.empty() ? -1 : *std::max_element(schema.ids.begin(), schema.ids.end());
  std::vector<std::int32_t> lookup(std::size_t(maxId + 1), -1);
  for (int c = 0; c < schema.size(); ++c) lookup[schema.ids[c]] = c;
  std::vector<std::int32_t> out(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::int32_t id = ids[i];
    const std::int32_t c = id >= 0 && id <= maxId ? lookup[id] : -1;
    if (c < 0)
      throw Error(std::string(what) + ": label " + std::to_string(id) + " at point " + std::to_string(i) +
                  " is not a class of schema '" + schema.name + "' (ids " + schema.idList() + ")");
    out[i] = c;
  }
  return out;
}

nlohmann::json confusionToJson(const ConfusionMatrix& confusion) {
  nlohmann::json rows = nlohmann::json::array();
  for (int t = 0; t < confusion.classes(); ++t) {
    nlohmann::json row = nlohmann::json::array();
    for (int p = 0; p < confusion.classes(); ++p) row.push_back(confusion.at(t, p));
    rows.push_back(row);
  }
  return {{"rows", "truth"}, {"columns", "prediction"}, {"counts", rows}};
}

EvalReport evaluateClustering(const std::vector<std::int32_t>& clusters,
                              const std::vector<std::int32_t>& truthIds, const ClassSchema& schema,
                              const EvalOptions& options) {
  if (clusters.size() != truthIds.size())
    throw Error("evaluation: " + std::to_string(clusters.size()) + " predicted points but " +
                std::to_string(truthIds.size()) + " ground-truth labels");
  if (clusters.empty()) throw Error("evaluation: no point to evaluate");
  if (schema.size() == 0) throw Error("evaluation: the class schema has no class");
  const std::int64_t n = std::int64_t(clusters.size());
  const std::vector<std::int32_t> truth = toClassIndices(truthIds, schema, "ground truth");
  const int K = options.clusters > 0 ? options.clusters
                                     : 1 + std::max(0, *std::max_element(clusters.begin(), clusters.end()));
  const ContingencyTable table(clusters.data(), truth.data(), n, K, schema.size());

  EvalReport r;
  r.schema = schema;
  r.points = n;
  if (options.mapping.empty()) {
    r.mapping = majorityMapping(table);
  } else {
    if (int(options.mapping.size()) < K)
      throw Error("evaluation: the mapping covers " + std::to_string(options.mapping.size()) +
                  " clusters, the prediction has cluster ids up to " + std::to_string(K - 1));
    const std::vector<std::int32_t> mapped = toClassIndices(
        std::vector<std::int32_t>(options.mapping.begin(), options.mapping.end()), schema, "mapping");
    r.mapping.assign(mapped.begin(), mapped.begin() + K);
    r.majorityMapping = false;
  }
  r.confusion = ConfusionMatrix(schema.size());
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < schema.size(); ++c)
      if (table.at(k, c)) r.confusion.add(c, r.mapping[k], table.at(k, c));
  r.metrics = computeMetrics(r.confusion);
  r.clusters = clusterStatistics(table);

  r.nmiClassBalanced = options.classBalancedNmi;
  if (options.classBalancedNmi) {
    Rng rng(options.seed);
    const std::vector<std::int64_t> sample = classBalancedSample(truth.data(), n, schema.size(), rng);
    std::vector<std::int32_t> a(sample.size()), b(sample.size());
    for (std::size_t i = 0; i < sample.size(); ++i) {
      a[i] = clusters[sample[i]];
      b[i] = truth[sample[i]];
    }
    r.nmi = nmi(a, b);
    r.nmiPoints = std::int64_t(sample.size());
  } else {
    r.nmi = nmi(clusters, truth);
    r.nmiPoints = n;
  }
  return r;
}

std::string EvalReport::table() const {
  std::size_t nameWidth = 5;
  for (const std::string& s : schema.names) nameWidth = std::max(nameWidth, s.size());
  std::ostringstream o;
  o << padRight("class", nameWidth) << "  " << padLeft("IoU", 8) << "  " << padLeft("recall", 8) << "  "
    << padLeft("support", 12) << "\n";
  for (int c = 0; c < schema.size(); ++c)
    o << padRight(schema.names[c], nameWidth) << "  " << padLeft(percent(metrics.iou[c]), 8) << "  "
      << padLeft(percent(metrics.recall[c]), 8) << "  " << padLeft(std::to_string(metrics.support[c]), 12)
      << "\n";
  char nmiText[32];
  std::snprintf(nmiText, sizeof nmiText, "%.4f", nmi);
  o << "mIoU_ch " << percent(metrics.mIoUChange) << "   mAcc " << percent(metrics.mAcc) << "   OA "
    << percent(metrics.overallAccuracy) << "   NMI " << nmiText << " ("
    << (nmiClassBalanced ? "class-balanced, " : "") << nmiPoints << " points)\n";
  char entropyText[32];
  std::snprintf(entropyText, sizeof entropyText, "%.3f", clusters.meanEntropy);
  o << "clusters: " << clusters.sizes.size() << " (" << clusters.empty << " empty), sizes "
    << clusters.smallest << ".." << clusters.largest << ", median " << clusters.medianSize
    << ", mean class entropy " << entropyText << " (nats)\n";
  o << "mapping: " << (majorityMapping ? "majority vote on the evaluated points" : "given") << ", "
    << points << " points\n";
  return o.str();
}

nlohmann::json EvalReport::toJson() const {
  nlohmann::json classes = nlohmann::json::array();
  for (int c = 0; c < schema.size(); ++c)
    classes.push_back({{"id", schema.ids[c]}, {"name", schema.names[c]}, {"iou", metrics.iou[c]},
                       {"recall", numberOrNull(metrics.recall[c])}, {"support", metrics.support[c]},
                       {"predicted", metrics.predicted[c]}});
  nlohmann::json mappingIds = nlohmann::json::array();
  for (int c : mapping) mappingIds.push_back(schema.ids[c]);
  nlohmann::json entropy = nlohmann::json::array();
  for (double h : clusters.entropy) entropy.push_back(numberOrNull(h));
  return {
      {"schema", schema.toJson()},
      {"points", points},
      {"classes", classes},
      {"mIoU_ch", numberOrNull(metrics.mIoUChange)},
      {"mIoU", metrics.mIoU},
      {"mAcc", metrics.mAcc},
      {"OA", metrics.overallAccuracy},
      {"nmi", {{"value", nmi}, {"class_balanced", nmiClassBalanced}, {"points", nmiPoints}}},
      {"confusion", confusionToJson(confusion)},
      {"mapping", {{"source", majorityMapping ? "majority" : "given"}, {"class_id", mappingIds}}},
      {"clusters",
       {{"k", clusters.sizes.size()}, {"non_empty", clusters.nonEmpty}, {"empty", clusters.empty},
        {"smallest", clusters.smallest}, {"largest", clusters.largest},
        {"mean_size", clusters.meanSize}, {"median_size", clusters.medianSize},
        {"mean_entropy", clusters.meanEntropy}, {"sizes", clusters.sizes}, {"entropy", entropy}}},
  };
}

}  // namespace dc3dcd
