// The session file: ReviewSession::toJson and ReviewSession::load. Loading validates every field
// and its consistency with the cluster table and the schema, so that a resumed session can
// never hold a class or a cluster the rest of the studio does not know.
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "registration/epoch_registration.h"
#include "review/review_session.h"

namespace dc3dcd {

namespace {

constexpr const char* kFormat = "dc3dcd-session";
constexpr int kVersion = 2;  // 2: tree, groups, split / merge / regroup commands; 1 still loads

const char* kindName(LabelCommand::Kind k) {
  switch (k) {
    case LabelCommand::Kind::Assign: return "assign";
    case LabelCommand::Kind::Unassign: return "unassign";
    case LabelCommand::Kind::AssignBatch: return "assign_batch";
    case LabelCommand::Kind::AssignGroup: return "assign_group";
    case LabelCommand::Kind::AcceptSuggestion: return "accept_suggestion";
    case LabelCommand::Kind::AcceptSuggestions: return "accept_suggestions";
    case LabelCommand::Kind::Regroup: return "regroup";
    case LabelCommand::Kind::MergeGroups: return "merge_groups";
    case LabelCommand::Kind::Split: return "split";
  }
  return "assign";
}

nlohmann::json codeOrNull(int code) { return code == kUnassigned ? nlohmann::json() : nlohmann::json(code); }
nlohmann::json idOrNull(const std::optional<std::int32_t>& id) { return id ? nlohmann::json(*id) : nlohmann::json(); }

nlohmann::json commandToJson(const LabelCommand& c) {
  nlohmann::json before = nlohmann::json::array();
  for (int b : c.before) before.push_back(codeOrNull(b));
  nlohmann::json j = {{"action", kindName(c.kind)},       {"clusters", c.clusters},
                      {"before", before},                 {"class", codeOrNull(c.after)},
                      {"cursor_before", idOrNull(c.cursorBefore)}, {"cursor_after", idOrNull(c.cursorAfter)}};
  if (c.group >= 0) j["group"] = c.group;
  if (c.otherGroup >= 0) j["other_group"] = c.otherGroup;
  if (c.kind == LabelCommand::Kind::Regroup) j["groups"] = c.groupCount;
  if (c.kind == LabelCommand::Kind::AcceptSuggestion) j["confidence"] = c.confidence;
  if (!c.afters.empty()) {  // per-cluster classes replace the one "class"
    nlohmann::json classes = nlohmann::json::array();
    for (int a : c.afters) classes.push_back(codeOrNull(a));
    j.erase("class");
    j["classes"] = classes;
  }
  if (!c.changesLabels()) j["groups_before"] = c.groupsBefore;
  if (c.split) j["split"] = c.split->toJson();
  return j;
}

bool isStructure(const std::string& action) {
  return action == "regroup" || action == "merge_groups" || action == "split";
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
    const std::string action = j.contains("action") && j["action"].is_string() ? j["action"].get<std::string>() : "";
    if (action == "assign") c.kind = LabelCommand::Kind::Assign;
    else if (action == "unassign") c.kind = LabelCommand::Kind::Unassign;
    else if (action == "assign_batch") c.kind = LabelCommand::Kind::AssignBatch;
    else if (action == "assign_group") c.kind = LabelCommand::Kind::AssignGroup;
    else if (action == "accept_suggestion") c.kind = LabelCommand::Kind::AcceptSuggestion;
    else if (action == "accept_suggestions") c.kind = LabelCommand::Kind::AcceptSuggestions;
    else if (action == "regroup") c.kind = LabelCommand::Kind::Regroup;
    else if (action == "merge_groups") c.kind = LabelCommand::Kind::MergeGroups;
    else if (action == "split") c.kind = LabelCommand::Kind::Split;
    else fail(field + ".action", "expected \"assign\", \"unassign\", \"assign_batch\", \"assign_group\", "
                                 "\"accept_suggestion\", \"accept_suggestions\", \"regroup\", \"merge_groups\" or \"split\", found \"" + action + "\"");
    auto integer = [&](const char* key, long long lo) {
      if (!j.contains(key) || !j[key].is_number_integer() || j[key].get<long long>() < lo)
        fail(field + "." + key, "expected an integer >= " + std::to_string(lo));
      return j[key].get<long long>();
    };
    if (j.contains("group")) c.group = std::int32_t(integer("group", 0));
    if (j.contains("other_group")) c.otherGroup = std::int32_t(integer("other_group", 0));
    if (j.contains("confidence") && j["confidence"].is_number()) c.confidence = j["confidence"].get<double>();
    if (isStructure(action)) {
      if (c.kind == LabelCommand::Kind::Regroup) c.groupCount = int(integer("groups", 1));
      if (c.kind == LabelCommand::Kind::MergeGroups && (c.group < 0 || c.otherGroup < 0))
        fail(field, "a merge needs \"group\" and \"other_group\"");
      if (c.kind == LabelCommand::Kind::Split) {
        if (!j.contains("split")) fail(field + ".split", "missing");
        c.split = ClusterSplit::fromJson(j["split"], path_, field + ".split");
      }
      if (!j.contains("groups_before") || !j["groups_before"].is_array())
        fail(field + ".groups_before", "expected the partition the command found");
      c.groupsBefore = groups(j["groups_before"], field + ".groups_before");
      c.cursorBefore = optionalCluster(j, "cursor_before", field);
      c.cursorAfter = optionalCluster(j, "cursor_after", field);
      return c;
    }
    if (!j.contains("clusters") || !j["clusters"].is_array() || j["clusters"].empty())
      fail(field + ".clusters", "expected a non-empty array of cluster ids");
    if (!j.contains("before") || !j["before"].is_array() || j["before"].size() != j["clusters"].size())
      fail(field + ".before", "expected one class code (or null) per cluster");
    for (std::size_t k = 0; k < j["clusters"].size(); ++k) {
      c.clusters.push_back(cluster(j["clusters"][k], field + ".clusters[" + std::to_string(k) + "]"));
      c.before.push_back(code(j["before"][k], field + ".before[" + std::to_string(k) + "]"));
    }
    if (c.kind == LabelCommand::Kind::AcceptSuggestions) {
      if (!j.contains("classes") || !j["classes"].is_array() || j["classes"].size() != j["clusters"].size())
        fail(field + ".classes", "expected one class code per cluster");
      for (std::size_t k = 0; k < j["classes"].size(); ++k)
        c.afters.push_back(code(j["classes"][k], field + ".classes[" + std::to_string(k) + "]"));
    } else {
      c.after = code(j.contains("class") ? j["class"] : nlohmann::json(), field + ".class");
    }
    c.cursorBefore = optionalCluster(j, "cursor_before", field);
    c.cursorAfter = optionalCluster(j, "cursor_after", field);
    return c;
  }

  std::vector<std::vector<std::int32_t>> groups(const nlohmann::json& j, const std::string& field) const {
    std::vector<std::vector<std::int32_t>> out;
    for (std::size_t g = 0; g < j.size(); ++g) {
      const std::string f = field + "[" + std::to_string(g) + "]";
      if (!j[g].is_array() || j[g].empty()) fail(f, "expected a non-empty array of cluster ids");
      std::vector<std::int32_t> members;
      for (std::size_t m = 0; m < j[g].size(); ++m) members.push_back(cluster(j[g][m], f + "[" + std::to_string(m) + "]"));
      out.push_back(std::move(members));
    }
    return out;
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
  j["clusters"] = baseTable_.toJson();
  if (hasTree_) j["tree"] = tree_.toJson();
  return j;
}

nlohmann::json ReviewSession::stateJson() const {
  nlohmann::json undo = nlohmann::json::array(), redo = nlohmann::json::array();
  for (const LabelCommand& c : undo_) undo.push_back(commandToJson(c));
  for (const LabelCommand& c : redo_) redo.push_back(commandToJson(c));
  nlohmann::json inputs{{"epoch1", inputs_.epoch1},
                        {"epoch2", inputs_.epoch2},
                        {"clusters", inputs_.clusters},
                        {"clusters_attribute", inputs_.clustersAttribute},
                        {"registration", inputs_.registration}};
  if (!inputs_.model.empty()) inputs["model"] = inputs_.model;  // sessions without one stay as they were
  return {{"format", kFormat},
          {"version", kVersion},
          {"inputs", inputs},
          {"schema", schema_.toJson()},
          {"mapping", mappingToJson(mapping_)},
          {"review",
           {{"cursor", idOrNull(cursor_)},
            {"progress", progressText()},
            {"order", reviewOrderName(orderKind_)},
            {"open_groups", openGroups_}}},
          {"groups", partition()},
          {"history", {{"undo", undo}, {"redo", redo}}},
          {"view", view_}};
}

ReviewSession ReviewSession::load(const std::string& path) try {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "cannot open the session file");
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded())
    throwFileError(path, "not valid JSON (truncated or damaged?); the file was left as it is");
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormat)
    throwFileError(path, std::string("format: expected \"") + kFormat + "\" (not a dc3dcd session file)");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() < 1 ||
      j["version"].get<int>() > kVersion)
    throwFileError(path, "version: expected 1 to " + std::to_string(kVersion) + ", found " +
                             (j.contains("version") ? j["version"].dump() : std::string("nothing")) +
                             (j.contains("version") && j["version"].is_number_integer() && j["version"].get<int>() > kVersion
                                  ? " (written by a newer dc3dcd)" : ""));
  for (const char* key : {"inputs", "schema", "mapping", "clusters"})
    if (!j.contains(key)) throwFileError(path, std::string(key) + ": missing");

  ReviewSession s;
  const nlohmann::json& inputs = j["inputs"];
  if (!inputs.is_object()) throwFileError(path, "inputs: expected an object");
  s.inputs_.epoch1 = inputString(inputs, "epoch1", path);
  s.inputs_.epoch2 = inputString(inputs, "epoch2", path);
  s.inputs_.clusters = inputString(inputs, "clusters", path);
  if (inputs.contains("clusters_attribute")) s.inputs_.clustersAttribute = inputString(inputs, "clusters_attribute", path);
  s.inputs_.registration = inputString(inputs, "registration", path);
  if (inputs.contains("model")) s.inputs_.model = inputString(inputs, "model", path);
  if (!s.inputs_.registration.empty()) {
    try {
      registrationMethodNamed(s.inputs_.registration, "inputs.registration");
    } catch (const UsageError& e) {
      throwFileError(path, e.what());
    }
  }

  s.schema_ = schemaFromJson(j["schema"], path, std::filesystem::path(path).parent_path().string());
  s.baseTable_ = ClusterStatsTable::fromJson(j["clusters"], path);
  if (s.baseTable_.clusters.empty()) throwFileError(path, "clusters.clusters: the cluster table is empty");
  for (const ClusterStats& c : s.baseTable_.clusters) s.allRows_[c.id] = c;

  // Every cluster the history may name: the file's and those its splits made (read first).
  if (j.contains("history") && j["history"].is_object())
    for (const char* key : {"undo", "redo"})
      if (j["history"].contains(key) && j["history"][key].is_array())
        for (std::size_t k = 0; k < j["history"][key].size(); ++k) {
          const nlohmann::json& c = j["history"][key][k];
          if (!c.is_object() || !c.contains("action") || c["action"] != "split" || !c.contains("split")) continue;
          const ClusterSplit split = ClusterSplit::fromJson(c["split"], path, std::string("history.") + key + "[" +
                                                                                 std::to_string(k) + "].split");
          for (const ClusterStats& row : split.stats)
            if (!s.allRows_.emplace(row.id, row).second)
              throwFileError(path, std::string("history.") + key + "[" + std::to_string(k) +
                                       "].split.ids: cluster " + std::to_string(row.id) + " made twice");
        }
  ClusterStatsTable known = s.baseTable_;
  known.clusters.clear();
  for (const auto& [id, row] : s.allRows_) known.clusters.push_back(row);

  const SessionReader reader(path, s.schema_, known);
  s.mapping_ = mappingFromJson(j["mapping"], s.schema_, path);
  for (const auto& [cluster, code] : s.mapping_)
    if (!known.find(cluster))
      reader.fail("mapping.\"" + std::to_string(cluster) + "\"", "cluster " + std::to_string(cluster) +
                                                                       " is not in the cluster table");
  if (j.contains("history")) {
    if (!j["history"].is_object()) reader.fail("history", "expected {\"undo\": [...], \"redo\": [...]}");
    s.undo_ = reader.stack(j["history"], "undo");
    s.redo_ = reader.stack(j["history"], "redo");
  }
  s.table_ = s.baseTable_;
  s.rebuildTable();  // the splits in force: those on the undo stack
  if (j.contains("tree")) {
    s.tree_ = ClusterTree::fromJson(j["tree"], path, s.baseTable_);
    s.treeText_ = s.tree_.toJson().dump();
    s.hasTree_ = true;
  }
  if (j.contains("groups")) {
    if (!j["groups"].is_array()) reader.fail("groups", "expected an array of groups");
    const auto raw = reader.groups(j["groups"], "groups");
    std::set<std::int32_t> seen;
    for (const auto& members : raw)
      for (std::int32_t m : members)
        if (!s.table_.find(m) || !seen.insert(m).second)
          reader.fail("groups", "cluster " + std::to_string(m) + " is split away or in two groups");
    if (seen.size() != s.table_.clusters.size()) reader.fail("groups", "some clusters under review are in no group");
    s.setGroups(raw);
  } else {
    for (const ClusterStats& c : s.table_.clusters) s.groups_.push_back({c.id, {c.id}, c.points});
  }
  s.refreshDerived();
  s.cursor_ = s.order_.front();
  if (j.contains("review")) {
    const nlohmann::json& review = j["review"];
    if (!review.is_object()) reader.fail("review", "expected an object");
    if (auto c = reader.optionalCluster(review, "cursor", "review"); c && s.table_.find(*c)) s.cursor_ = c;
    if (review.contains("order")) {
      const std::string order = review["order"].is_string() ? review["order"].get<std::string>() : "";
      bool found = false;
      for (ReviewOrder o : {ReviewOrder::BiggestFirst, ReviewOrder::LeastConfidentFirst, ReviewOrder::MostUnexplainedFirst})
        if (order == reviewOrderName(o)) {
          s.orderKind_ = o;
          found = true;
        }
      if (!found) reader.fail("review.order", "expected \"biggest\", \"least_confident\" or \"most_unexplained\"");
    }
    if (review.contains("open_groups") && review["open_groups"].is_array())
      for (const auto& g : review["open_groups"])
        if (g.is_number_integer() && s.group(g.get<std::int32_t>())) s.openGroups_.insert(g.get<std::int32_t>());
  }
  s.buildOrder();
  if (j.contains("view")) s.view_ = j["view"];
  s.path_ = path;
  return s;
} catch (const nlohmann::json::exception& e) {
  // A field of another JSON type than expected (an object for a string): still one clean error.
  throwFileError(path, std::string("a field has an unexpected type: ") + e.what());
}

}  // namespace dc3dcd
