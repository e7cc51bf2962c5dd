#include "eval/tile_eval.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace dc3dcd {

TiledEvalReport evaluateTiles(std::vector<TileLabels> tiles, const ClassSchema& schema, const EvalOptions& options) {
  if (tiles.empty()) throw Error("evaluation: no tile to evaluate");
  std::vector<std::int32_t> clusters, truthIds;
  std::vector<std::size_t> begin;
  for (TileLabels& t : tiles) {
    if (t.clusters.size() != t.truthIds.size())
      throw Error("tile '" + t.name + "': " + std::to_string(t.clusters.size()) + " predicted points but " +
                  std::to_string(t.truthIds.size()) + " ground-truth labels");
    if (t.clusters.empty()) throw Error("tile '" + t.name + "': no point to evaluate");
    begin.push_back(clusters.size());
    clusters.insert(clusters.end(), t.clusters.begin(), t.clusters.end());
    truthIds.insert(truthIds.end(), t.truthIds.begin(), t.truthIds.end());
    std::vector<std::int32_t>().swap(t.clusters);
    std::vector<std::int32_t>().swap(t.truthIds);
  }
  begin.push_back(clusters.size());

  TiledEvalReport r;
  r.cumulative = evaluateClustering(clusters, truthIds, schema, options);
  const std::vector<std::int32_t> truth = toClassIndices(truthIds, schema, "ground truth");
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    TileScore s{tiles[t].name, ConfusionMatrix(schema.size()), {}};
    for (std::size_t i = begin[t]; i < begin[t + 1]; ++i) s.confusion.add(truth[i], r.cumulative.mapping[clusters[i]]);
    s.metrics = computeMetrics(s.confusion);
    r.tiles.push_back(std::move(s));
  }
  return r;
}

std::string TiledEvalReport::table() const {
  std::ostringstream o;
  o << cumulative.table();
  if (tiles.size() < 2) return o.str();
  o << tiles.size() << " tiles, one cumulative confusion matrix; each tile under the common mapping:\n";
  std::size_t width = 4;
  for (const TileScore& t : tiles) width = std::max(width, t.name.size());
  char line[256];
  std::snprintf(line, sizeof line, "%-*s  %12s  %8s  %8s  %8s\n", int(width), "tile", "points", "mIoU_ch", "mAcc", "OA");
  o << line;
  for (const TileScore& t : tiles) {
    std::snprintf(line, sizeof line, "%-*s  %12lld  %7.2f%%  %7.2f%%  %7.2f%%\n", int(width), t.name.c_str(),
                  (long long)t.confusion.total(), 100 * t.metrics.mIoUChange, 100 * t.metrics.mAcc,
                  100 * t.metrics.overallAccuracy);
    o << line;
  }
  return o.str();
}

nlohmann::json TiledEvalReport::toJson() const {
  nlohmann::json j = cumulative.toJson();
  nlohmann::json list = nlohmann::json::array();
  for (const TileScore& t : tiles) {
    list.push_back({{"name", t.name}, {"points", t.confusion.total()}, {"mIoU_ch", t.metrics.mIoUChange},
                    {"mAcc", t.metrics.mAcc}, {"OA", t.metrics.overallAccuracy},
                    {"confusion", confusionToJson(t.confusion)}});
  }
  j["tiles"] = list;
  return j;
}

}  // namespace dc3dcd
