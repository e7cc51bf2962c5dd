// Binary change, the seed paper's AHN experiment (its Table "binary change segmentation"): every
// change class collapsed to "changed", scored by mAcc and the IoU of "unchanged" and of
// "changed". A clustering is then mapped onto {unchanged, changed} directly by majority (the
// paper: "user-guided mapping directly for the binary setup"; reference-method.md §6.2), and a
// class map is collapsed class by class.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "eval/class_schema.h"
#include "eval/eval_report.h"

namespace dc3dcd {

// {0 "Unchanged", 1 "Changed"}.
ClassSchema binarySchema();

// Label ids of `schema` → binary ids (the schema's class 0 → 0, every other class → 1). Throws
// Error naming `what` and the point for an id outside the schema.
std::vector<std::int32_t> binaryIds(const std::vector<std::int32_t>& ids, const ClassSchema& schema, const char* what);

// The paper's three binary scores of a report on binarySchema(): {"mAcc", "IoU_unchanged",
// "IoU_changed"} (fractions, as the reports' other scores).
nlohmann::json binaryScores(const EvalReport& report);
// "binary: mAcc 94.43%, IoU unchanged 91.24%, IoU changed 86.96%" (the tables' line).
std::string binaryScoresLine(const nlohmann::json& scores);

}  // namespace dc3dcd
