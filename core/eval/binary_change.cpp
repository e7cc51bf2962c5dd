#include "eval/binary_change.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace dc3dcd {

ClassSchema binarySchema() {
  ClassSchema s;
  s.name = "binary";
  s.ids = {0, 1};
  s.names = {"Unchanged", "Changed"};
  return s;
}

std::vector<std::int32_t> binaryIds(const std::vector<std::int32_t>& ids, const ClassSchema& schema, const char* what) {
  std::vector<std::int32_t> b = toClassIndices(ids, schema, what);
  for (std::int32_t& v : b) v = v == 0 ? 0 : 1;
  return b;
}

nlohmann::json binaryScores(const EvalReport& report) {
  if (report.schema.size() != 2) throw Error("binary scores: the report has " + std::to_string(report.schema.size()) + " classes");
  return {{"mAcc", report.metrics.mAcc}, {"IoU_unchanged", report.metrics.iou[0]}, {"IoU_changed", report.metrics.iou[1]}};
}

std::string binaryScoresLine(const nlohmann::json& scores) {
  char line[160];
  std::snprintf(line, sizeof line, "binary: mAcc %.2f%%, IoU unchanged %.2f%%, IoU changed %.2f%%",
                100 * scores.at("mAcc").get<double>(), 100 * scores.at("IoU_unchanged").get<double>(),
                100 * scores.at("IoU_changed").get<double>());
  return line;
}

}  // namespace dc3dcd
