#include "review/change_mapping.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dc3dcd {

namespace {

bool isBuiltinName(const std::string& name) { return name == "urb3dcd" || name == "ahn"; }

// A built-in schema written as its name only when nothing about it was changed.
bool isUnchangedBuiltin(const ClassSchema& s) {
  return isBuiltinName(s.name) && ClassSchema::builtin(s.name).toJson() == s.toJson();
}

}  // namespace

int ChangeMapping::classOf(std::int32_t cluster) const {
  auto it = classOfCluster.find(cluster);
  return it == classOfCluster.end() ? kUnassigned : it->second;
}

nlohmann::json ChangeMapping::toJson() const {
  return {{"schema", isUnchangedBuiltin(schema) ? nlohmann::json(schema.name) : schema.toJson()},
          {"mapping", mappingToJson(classOfCluster)}};
}

nlohmann::json mappingToJson(const std::map<std::int32_t, int>& classOfCluster) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [cluster, code] : classOfCluster) j[std::to_string(cluster)] = code;
  return j;
}

std::map<std::int32_t, int> mappingFromJson(const nlohmann::json& j, const ClassSchema& schema,
                                            const std::string& source) {
  if (!j.is_object())
    throw Error(source + ": mapping: expected an object {\"<cluster id>\": <class code>, ...}, found " +
                std::string(j.type_name()));
  std::map<std::int32_t, int> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const std::string field = source + ": mapping.\"" + key + "\": ";
    std::int32_t cluster = -1;
    auto [ptr, ec] = std::from_chars(key.data(), key.data() + key.size(), cluster);
    if (ec != std::errc() || ptr != key.data() + key.size() || cluster < 0)
      throw Error(field + "the key must be a cluster id (a non-negative integer)");
    if (!it.value().is_number_integer())
      throw Error(field + "expected an integer class code, found " + it.value().dump());
    const long long code = it.value().get<long long>();
    if (code < 0 || code > std::numeric_limits<int>::max() || schema.indexOf(int(code)) < 0)
      throw Error(field + "class " + std::to_string(code) + " is not in schema '" + schema.name + "' (codes " +
                  schema.idList() + ")");
    out[cluster] = int(code);
  }
  return out;
}

ClassSchema schemaFromJson(const nlohmann::json& j, const std::string& source, const std::string& baseDir) {
  if (j.is_object()) return ClassSchema::fromJson(j, source + ": schema");
  if (!j.is_string() || j.get<std::string>().empty())
    throw Error(source + ": schema: expected a built-in name (urb3dcd, ahn), a schema file or a schema object");
  const std::string name = j.get<std::string>();
  if (isBuiltinName(name)) return ClassSchema::builtin(name);
  std::filesystem::path p(name);
  if (p.is_relative() && !baseDir.empty()) p = std::filesystem::path(baseDir) / p;
  if (!std::filesystem::exists(p))
    throw Error(source + ": schema: '" + name + "' is neither a built-in schema (urb3dcd, ahn) nor a file");
  return ClassSchema::fromJsonFile(p.string());
}

ChangeMapping readChangeMapping(const std::string& path, const std::optional<ClassSchema>& overrideSchema,
                                const ClassSchema& fallbackSchema) try {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "cannot open the mapping");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) throwFileError(path, "not valid JSON (truncated or not a mapping file)");
  if (!j.is_object() || !j.contains("mapping"))
    throwFileError(path, "no \"mapping\" (expected {\"schema\": ..., \"mapping\": {\"<cluster id>\": <class code>}})");
  ChangeMapping m;
  const std::string baseDir = std::filesystem::path(path).parent_path().string();
  if (overrideSchema) m.schema = *overrideSchema;
  else if (j.contains("schema")) m.schema = schemaFromJson(j["schema"], path, baseDir);
  else m.schema = fallbackSchema;
  m.classOfCluster = mappingFromJson(j["mapping"], m.schema, path);
  // A review session whose clusters were split names sub-clusters that exist only once the
  // split is applied to the points: a mapping read alone would leave the split clusters unnamed.
  if (j.contains("history") && j["history"].is_object() && j["history"].contains("undo") && j["history"]["undo"].is_array())
    for (const auto& c : j["history"]["undo"])
      if (c.is_object() && c.contains("action") && c["action"] == "split")
        throwFileError(path, "the session splits clusters into sub-clusters; export the change map from the studio "
                             "(Ctrl+E applies the splits), or undo the splits to use this file as a mapping");
  return m;
} catch (const nlohmann::json::exception& e) {
  // A field of another JSON type than expected (an object for a string): still one clean error.
  throwFileError(path, std::string("a field has an unexpected type: ") + e.what());
}

void writeChangeMapping(const std::string& path, const ChangeMapping& mapping) {
  writeTextFileAtomically(path, mapping.toJson().dump(2) + "\n");
}

}  // namespace dc3dcd
