// The session file: ReviewSession::toJson and ReviewSession::load. Loading validates every field
// and its consistency with the cluster table and the schema, so that a resumed session can
// never hold a class or a cluster the rest of the studio does not know.
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "review/review_session.h"

namespace dc3dcd {

namespace {

constexpr const char* kFormat = "dc3dcd-session";
constexpr int kVersion = 1;

const char* kindName(LabelCommand::Kind k) {
  switch (k) {
    case LabelCommand::Kind::Assign: return "assign";
    case LabelCommand::Kind::Unassign: return "unassign";
    case LabelCommand::Kind::AssignBatch: return "assign_batch";
  }
  return "assign";
}

nlohmann::json codeOrNull(int code) { return code == kUnassigned ? nlohmann::json() : nlohmann::json(code); }
nlohmann::json idOrNull(const std::optional<std::int32_t>& id) { return id ? nlohmann::json(*id) : nlohmann::json(); }

nlohmann::json commandToJson(const LabelCommand& c) {
  nlohmann::json before = nlohmann::json::array();
  for (int b : c.before) before.push_back(codeOrNull(b));
  return {{"action", kindName(c.kind)},       {"clusters", c.clusters},
          {"before", before},                 {"class", codeOrNull(c.after)},
          {"cursor_before", idOrNull(c.cursorBefore)}, {"cursor_after", idOrNull(c.cursorAfter)}};
}

// Reads and checks one session file: every problem is "<path>: <field>: <what>".
class SessionReader {
 public:
  SessionReader(std::string path, const ClassSchema& schema, const ClusterStatsTable& table)
      : path_(std::move(path)), schema_(schema), table_(table) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw Error(path_ + ": " + field + ": " + what);
  }

  std::int32_t cluster(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > std::numeric_limits<std::int32_t>::max())
      fail(field, "expected a cluster id, found " + v.dump());
    const std::int32_t id = v.get<std::int32_t>();
    if (!table_.find(id)) fail(field, "cluster " + std::to_string(id) + " is not in the cluster table");
    return id;
  }

  std::optional<std::int32_t> optionalCluster(const nlohmann::json& j, const char* key, const std::string& field) const {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    return cluster(j[key], field + "." + key);
  }

  int code(const nlohmann::json& v, const std::string& field) const {
    if (v.is_null()) return kUnassigned;
    if (!v.is_number_integer()) fail(field, "expected a class code or null, found " + v.dump());
    const long long c = v.get<long long>();
    if (c < 0 || c > std::numeric_limits<int>::max() || schema_.indexOf(int(c)) < 0)
      fail(field, "class " + std::to_string(c) + " is not in schema '" + schema_.name + "' (codes " +
                      schema_.idList() + ")");
    return int(c);
  }

  LabelCommand command(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_object()) fail(field, "expected a command object");
    LabelCommand c;
    const std::string action = j.value("action", std::string());
    if (action == "assign") c.kind = LabelCommand::Kind::Assign;
    else if (action == "unassign") c.kind = LabelCommand::Kind::Unassign;
    else if (action == "assign_batch") c.kind = LabelCommand::Kind::AssignBatch;
    else fail(field + ".action", "expected \"assign\", \"unassign\" or \"assign_batch\", found \"" + action + "\"");
    if (!j.contains("clusters") || !j["clusters"].is_array() || j["clusters"].empty())
      fail(field + ".clusters", "expected a non-empty array of cluster ids");
    if (!j.contains("before") || !j["before"].is_array() || j["before"].size() != j["clusters"].size())
      fail(field + ".before", "expected one class code (or null) per cluster");
    for (std::size_t k = 0; k < j["clusters"].size(); ++k) {
      c.clusters.push_back(cluster(j["clusters"][k], field + ".clusters[" + std::to_string(k) + "]"));
      c.before.push_back(code(j["before"][k], field + ".before[" + std::to_string(k) + "]"));
    }
    c.after = code(j.contains("class") ? j["class"] : nlohmann::json(), field + ".class");
    c.cursorBefore = optionalCluster(j, "cursor_before", field);
    c.cursorAfter = optionalCluster(j, "cursor_after", field);
    return c;
  }

  std::vector<LabelCommand> stack(const nlohmann::json& history, const char* key) const {
    const std::string field = std::string("history.") + key;
    if (!history.contains(key)) return {};
    if (!history[key].is_array()) fail(field, "expected an array of commands");
    std::vector<LabelCommand> out;
    for (std::size_t k = 0; k < history[key].size(); ++k)
      out.push_back(command(history[key][k], field + "[" + std::to_string(k) + "]"));
    return out;
  }

 private:
  std::string path_;
  const ClassSchema& schema_;
  const ClusterStatsTable& table_;
};

std::string inputString(const nlohmann::json& inputs, const char* key, const std::string& path) {
  if (!inputs.contains(key)) return {};
  if (!inputs[key].is_string()) throw Error(path + ": inputs." + key + ": expected a path (string)");
  return inputs[key].get<std::string>();
}

}  // namespace

nlohmann::json ReviewSession::toJson() const {
  nlohmann::json j = stateJson();
  j["clusters"] = table_.toJson();
  return j;
}

nlohmann::json ReviewSession::stateJson() const {
  nlohmann::json undo = nlohmann::json::array(), redo = nlohmann::json::array();
  for (const LabelCommand& c : undo_) undo.push_back(commandToJson(c));
  for (const LabelCommand& c : redo_) redo.push_back(commandToJson(c));
  return {{"format", kFormat},
          {"version", kVersion},
          {"inputs",
           {{"epoch1", inputs_.epoch1},
            {"epoch2", inputs_.epoch2},
            {"clusters", inputs_.clusters},
            {"clusters_attribute", inputs_.clustersAttribute}}},
          {"schema", schema_.toJson()},
          {"mapping", mappingToJson(mapping_)},
          {"review", {{"cursor", idOrNull(cursor_)}, {"progress", progressText()}}},
          {"history", {{"undo", undo}, {"redo", redo}}},
          {"view", view_}};
}

ReviewSession ReviewSession::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "cannot open the session file");
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded())
    throwFileError(path, "not valid JSON (truncated or damaged?); the file was left as it is");
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    throwFileError(path, std::string("format: expected \"") + kFormat + "\" (not a dc3dcd session file)");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kVersion)
    throwFileError(path, "version: expected " + std::to_string(kVersion) + ", found " +
                             (j.contains("version") ? j["version"].dump() : std::string("nothing")));
  for (const char* key : {"inputs", "schema", "mapping", "clusters"})
    if (!j.contains(key)) throwFileError(path, std::string(key) + ": missing");

  ReviewSession s;
  const nlohmann::json& inputs = j["inputs"];
  if (!inputs.is_object()) throwFileError(path, "inputs: expected an object");
  s.inputs_.epoch1 = inputString(inputs, "epoch1", path);
  s.inputs_.epoch2 = inputString(inputs, "epoch2", path);
  s.inputs_.clusters = inputString(inputs, "clusters", path);
  if (inputs.contains("clusters_attribute")) s.inputs_.clustersAttribute = inputString(inputs, "clusters_attribute", path);

  s.schema_ = schemaFromJson(j["schema"], path, std::filesystem::path(path).parent_path().string());
  s.table_ = ClusterStatsTable::fromJson(j["clusters"], path);
  if (s.table_.clusters.empty()) throwFileError(path, "clusters.clusters: the cluster table is empty");
  s.buildOrder();

  const SessionReader reader(path, s.schema_, s.table_);
  s.mapping_ = mappingFromJson(j["mapping"], s.schema_, path);
  for (const auto& [cluster, code] : s.mapping_)
    if (!s.table_.find(cluster))
      reader.fail("mapping.\"" + std::to_string(cluster) + "\"", "cluster " + std::to_string(cluster) +
                                                                       " is not in the cluster table");
  s.cursor_ = s.order_.front();
  if (j.contains("review")) {
    if (!j["review"].is_object()) reader.fail("review", "expected an object");
    if (auto c = reader.optionalCluster(j["review"], "cursor", "review")) s.cursor_ = c;
  }
  if (j.contains("history")) {
    if (!j["history"].is_object()) reader.fail("history", "expected {\"undo\": [...], \"redo\": [...]}");
    s.undo_ = reader.stack(j["history"], "undo");
    s.redo_ = reader.stack(j["history"], "redo");
  }
  if (j.contains("view")) s.view_ = j["view"];
  s.path_ = path;
  return s;
}

}  // namespace dc3dcd
