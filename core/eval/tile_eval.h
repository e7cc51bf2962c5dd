// Scoring a clustering over several tiles as the paper does (reference-method.md §6): ONE
// cumulative confusion matrix over every point of every tile, the majority mapping fitted on all
// tiles together (the clusters of one model mean the same on every tile), and each tile's own
// matrix and scores under that common mapping. The tiles' matrices add up to the cumulative one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "eval/eval_report.h"

namespace dc3dcd {

// One tile's cluster ids and ground-truth label ids (schema ids), per point.
struct TileLabels {
  std::string name;
  std::vector<std::int32_t> clusters, truthIds;
};

struct TileScore {
  std::string name;
  ConfusionMatrix confusion;  // under the common mapping
  ClassMetrics metrics;
};

struct TiledEvalReport {
  EvalReport cumulative;  // every point of every tile, one mapping
  std::vector<TileScore> tiles;

  // The cumulative table, then one line per tile (points, mIoU_ch, mAcc, OA) when there are several.
  std::string table() const;
  // The cumulative report's JSON plus "tiles": [{name, points, mIoU_ch, mAcc, OA, confusion}].
  nlohmann::json toJson() const;
};

// Throws Error naming the tile whose clusters and labels differ in length (evaluateClustering's
// errors otherwise). The tiles' vectors are released as they are gathered.
TiledEvalReport evaluateTiles(std::vector<TileLabels> tiles, const ClassSchema& schema, const EvalOptions& options = {});

}  // namespace dc3dcd
