// The analyst's decision: pseudo-cluster id → change class code (a label id of the schema, the
// value written in `change_class`). The mapping file is {"schema": ..., "mapping": {"<cluster
// id>": <class code>, ...}}, where "schema" is a built-in name ("urb3dcd", "ahn"), a path to a
// schema JSON (relative to the mapping file), or a schema object. A review session file has the
// same two keys, so it is a mapping file too (`dc3dcd apply-mapping session.json ...`).
// Clusters absent from "mapping" are unnamed (unassigned).
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "eval/class_schema.h"

namespace dc3dcd {

// The class code of a cluster nobody named yet, in the API; 255 in the exported `change_class`.
inline constexpr int kUnassigned = -1;
inline constexpr std::uint8_t kUnassignedChangeClass = 255;

struct ChangeMapping {
  ClassSchema schema;
  std::map<std::int32_t, int> classOfCluster;  // only named clusters

  // The class code of `cluster`, or kUnassigned.
  int classOf(std::int32_t cluster) const;
  // {"schema": <built-in name, or the schema object for any other>, "mapping": {...}}
  nlohmann::json toJson() const;
};

// {"<id>": code, ...} of a mapping.
nlohmann::json mappingToJson(const std::map<std::int32_t, int>& classOfCluster);
// Reads "mapping"'s object; every key a non-negative integer, every value a class code of
// `schema`. Throws Error "<source>: mapping."<key>": <problem>".
std::map<std::int32_t, int> mappingFromJson(const nlohmann::json& j, const ClassSchema& schema,
                                            const std::string& source);
// The "schema" value of a mapping or session file (see above); `baseDir` resolves a relative
// path. Throws Error naming `source` and the field.
ClassSchema schemaFromJson(const nlohmann::json& j, const std::string& source, const std::string& baseDir = "");

// Reads a mapping file (or a session file). `fallbackSchema` is used when the file has no
// "schema" key (an explicit --schema wins over the file when `overrideSchema` is set). Throws
// Error naming the file and the field on anything malformed.
ChangeMapping readChangeMapping(const std::string& path, const std::optional<ClassSchema>& overrideSchema = {},
                                const ClassSchema& fallbackSchema = ClassSchema::urb3dcd());
// Writes toJson() atomically.
void writeChangeMapping(const std::string& path, const ChangeMapping& mapping);

}  // namespace dc3dcd
