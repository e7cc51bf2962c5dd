#include "review/review_session.h"

#include <algorithm>
#include <utility>
#include <filesystem>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "review/work_folder.h"

namespace dc3dcd {

// ---- Commands --------------------------------------------------------------------------------------

std::string LabelCommand::describe(const ClassSchema& schema) const {
  const std::string g = std::to_string(group);
  switch (kind) {
    case Kind::Regroup: return "cut the tree into " + std::to_string(groupCount) + " groups";
    case Kind::MergeGroups: return "merge group " + g + " with group " + std::to_string(otherGroup);
    case Kind::Split:
      return "split " + (split && split->sources.size() == 1 ? "cluster " + std::to_string(split->sources[0])
                                                              : "group " + g) +
             " into " + std::to_string(split ? split->parts() : 0);
    case Kind::AssignGroup: return "name group " + g + " → " + schema.nameOf(after);
    case Kind::AcceptSuggestions: return "accept the suggestions for " + std::to_string(clusters.size()) + " clusters";
    case Kind::AcceptSuggestion:
      return "accept " + schema.nameOf(after) + " for " + (group >= 0 ? "group " + g : "cluster " + std::to_string(clusters.empty() ? -1 : clusters[0]));
    default: break;
  }
  const std::string target = after == kUnassigned ? std::string() : " → " + schema.nameOf(after);
  if (clusters.size() == 1) {
    if (after == kUnassigned) return "unassign cluster " + std::to_string(clusters[0]);
    return "assign cluster " + std::to_string(clusters[0]) + target;
  }
  const std::string n = std::to_string(clusters.size()) + " clusters";
  return after == kUnassigned ? "unassign " + n : "assign " + n + target;
}

std::vector<int> LabelCommand::afterClasses() const {
  return afters.empty() ? std::vector<int>(clusters.size(), after) : afters;
}

// ---- Creation ---------------------------------------------------------------------------------------

ReviewSession ReviewSession::create(ReviewInputs inputs, ClassSchema schema, ClusterStatsTable table,
                                    const std::string& sessionPath) {
  if (schema.size() == 0) throw Error("review session: the class schema has no class");
  if (table.clusters.empty())
    throw Error("review session: no cluster to review (every epoch-2 point is unclustered)");
  if (!sessionPath.empty() && std::filesystem::exists(sessionPath))
    throwFileError(sessionPath, "a session already exists here: open it (it holds an analyst's work) or choose "
                                "another file");
  ReviewSession s;
  s.inputs_ = std::move(inputs);
  s.schema_ = std::move(schema);
  s.baseTable_ = std::move(table);
  s.table_ = s.baseTable_;
  for (const ClusterStats& c : s.table_.clusters) {
    s.allRows_[c.id] = c;
    s.groups_.push_back({c.id, {c.id}, c.points});
  }
  s.suggester_ = Suggester(s.table_, s.schema_);
  s.refreshDerived();
  s.cursor_ = s.order_.front();
  if (!sessionPath.empty()) {
    s.path_ = sessionPath;
    s.save();  // a session that cannot be written must say so before any work is done in it
  }
  return s;
}

ReviewSession ReviewSession::openOrCreate(const std::string& sessionPath, ReviewInputs inputs, ClassSchema schema,
                                          ClusterStatsTable table) {
  if (std::filesystem::exists(sessionPath)) return load(sessionPath);
  return create(std::move(inputs), std::move(schema), std::move(table), sessionPath);
}

std::string ReviewSession::defaultPath(const std::string& epoch2Path) {
  const std::filesystem::path e2(epoch2Path);
  return (std::filesystem::path(workFolderFor(epoch2Path)) / (e2.stem().string() + ".session.json")).string();
}

void ReviewSession::checkSameClusters(const ClusterStatsTable& fresh) const {
  const std::string where = (path_.empty() ? std::string("review session") : path_) + ": ";
  if (fresh.clusters.size() != baseTable_.clusters.size())
    throw Error(where + "made on " + std::to_string(baseTable_.clusters.size()) + " clusters, the clusters file has " +
                std::to_string(fresh.clusters.size()) + " (clustered again?)");
  for (std::size_t k = 0; k < fresh.clusters.size(); ++k) {
    const ClusterStats &a = baseTable_.clusters[k], &b = fresh.clusters[k];
    if (a.id != b.id || a.points != b.points)
      throw Error(where + "cluster " + std::to_string(a.id) + " had " + std::to_string(a.points) +
                  " points, the clusters file has cluster " + std::to_string(b.id) + " with " +
                  std::to_string(b.points) + " (clustered again?)");
  }
}

// ---- State ------------------------------------------------------------------------------------------

int ReviewSession::classOf(std::int32_t cluster) const {
  auto it = mapping_.find(cluster);
  return it == mapping_.end() ? kUnassigned : it->second;
}

int ReviewSession::currentPosition() const {
  if (!cursor_) return -1;
  auto it = std::find(order_.begin(), order_.end(), *cursor_);
  return it == order_.end() ? -1 : int(it - order_.begin());
}

ReviewProgress ReviewSession::progress() const {
  ReviewProgress p;
  p.clusters = int(table_.clusters.size());
  for (const ClusterStats& c : table_.clusters) {
    p.points += c.points;
    if (mapping_.count(c.id)) {
      ++p.namedClusters;
      p.namedPoints += c.points;
    }
  }
  return p;
}

std::string ReviewSession::progressText() const {
  const ReviewProgress p = progress();
  const long long percent = p.points > 0 ? (long long)(p.namedPoints * 100 / p.points) : 0;
  return std::to_string(p.namedClusters) + " / " + std::to_string(p.clusters) + " clusters named, " +
         std::to_string(percent) + " % of points";
}

std::string ReviewSession::undoText() const { return undo_.empty() ? std::string() : undo_.back().describe(schema_); }
std::string ReviewSession::redoText() const { return redo_.empty() ? std::string() : redo_.back().describe(schema_); }

void ReviewSession::checkCluster(std::int32_t cluster) const {
  if (!table_.find(cluster))
    throw Error("review session: cluster " + std::to_string(cluster) + " is not in the cluster table");
}

void ReviewSession::checkCode(int classCode) const {
  if (schema_.indexOf(classCode) < 0)
    throw Error("review session: class " + std::to_string(classCode) + " is not in schema '" + schema_.name +
                "' (codes " + schema_.idList() + ")");
}

// ---- Label commands ---------------------------------------------------------------------------------

void ReviewSession::setClasses(const std::vector<std::int32_t>& clusters, const std::vector<int>& classes) {
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    if (classes[k] == kUnassigned) mapping_.erase(clusters[k]);
    else mapping_[clusters[k]] = classes[k];
  }
}

void ReviewSession::apply(LabelCommand command) {
  const bool structure = !command.changesLabels();
  if (structure) doStructure(command);
  else setClasses(command.clusters, command.afterClasses());
  const bool moved = command.cursorAfter && command.cursorAfter != cursor_;
  if (command.cursorAfter) cursor_ = command.cursorAfter;
  refreshDerived();
  ReviewChange change;
  change.flags = (structure ? ReviewChange::Groups | ReviewChange::Clusters | ReviewChange::Order : ReviewChange::Mapping) |
                 ReviewChange::History | (moved ? ReviewChange::Cursor : 0u);
  change.clusters = command.clusters;
  undo_.push_back(std::move(command));
  redo_.clear();
  changed(std::move(change));
}

void ReviewSession::assign(std::int32_t cluster, int classCode) {
  assignBatch({cluster}, classCode);
}

void ReviewSession::unassign(std::int32_t cluster) { assignBatch({cluster}, kUnassigned); }

void ReviewSession::assignBatch(const std::vector<std::int32_t>& clusters, int classCode) {
  if (classCode != kUnassigned) checkCode(classCode);
  LabelCommand c;
  c.after = classCode;
  std::set<std::int32_t> seen;
  for (std::int32_t id : clusters) {
    checkCluster(id);
    if (!seen.insert(id).second || classOf(id) == classCode) continue;  // duplicates and no-ops
    c.clusters.push_back(id);
    c.before.push_back(classOf(id));
  }
  if (c.clusters.empty()) return;
  c.kind = clusters.size() > 1 ? LabelCommand::Kind::AssignBatch
           : classCode == kUnassigned ? LabelCommand::Kind::Unassign : LabelCommand::Kind::Assign;
  c.cursorBefore = c.cursorAfter = cursor_;
  apply(std::move(c));
}

void ReviewSession::assignCurrentAndAdvance(int classCode) {
  if (!cursor_) throw Error("review session: no cluster under review");
  checkCode(classCode);
  const int pos = currentPosition();
  const std::int32_t nextId = order_[std::size_t(std::min(pos + 1, int(order_.size()) - 1))];
  if (classOf(*cursor_) == classCode) {  // already named so: the key only moves on
    if (nextId != *cursor_) moveCursor(nextId, ReviewChange::Cursor);
    return;
  }
  LabelCommand c;
  c.kind = LabelCommand::Kind::Assign;
  c.clusters = {*cursor_};
  c.before = {classOf(*cursor_)};
  c.after = classCode;
  c.cursorBefore = cursor_;
  c.cursorAfter = nextId;
  apply(std::move(c));
}

bool ReviewSession::undo() {
  if (undo_.empty()) return false;
  LabelCommand c = std::move(undo_.back());
  undo_.pop_back();
  const bool structure = !c.changesLabels();
  if (structure) undoStructure(c);
  else setClasses(c.clusters, c.before);
  const bool moved = c.cursorBefore && c.cursorBefore != cursor_;
  if (moved) cursor_ = c.cursorBefore;
  refreshDerived();
  ReviewChange change;
  change.flags = (structure ? ReviewChange::Groups | ReviewChange::Clusters | ReviewChange::Order : ReviewChange::Mapping) |
                 ReviewChange::History | (moved ? ReviewChange::Cursor : 0u);
  change.clusters = c.clusters;
  redo_.push_back(std::move(c));
  changed(std::move(change));
  return true;
}

bool ReviewSession::redo() {
  if (redo_.empty()) return false;
  LabelCommand c = std::move(redo_.back());
  redo_.pop_back();
  const bool structure = !c.changesLabels();
  if (structure) doStructure(c);
  else setClasses(c.clusters, c.afterClasses());
  const bool moved = c.cursorAfter && c.cursorAfter != cursor_;
  if (moved) cursor_ = c.cursorAfter;
  refreshDerived();
  ReviewChange change;
  change.flags = (structure ? ReviewChange::Groups | ReviewChange::Clusters | ReviewChange::Order : ReviewChange::Mapping) |
                 ReviewChange::History | (moved ? ReviewChange::Cursor : 0u);
  change.clusters = c.clusters;
  undo_.push_back(std::move(c));
  changed(std::move(change));
  return true;
}

// ---- Navigation -------------------------------------------------------------------------------------

void ReviewSession::moveCursor(std::optional<std::int32_t> to, unsigned flags) {
  cursor_ = to;
  ReviewChange change;
  change.flags = flags;
  changed(std::move(change));
}

bool ReviewSession::next() {
  const int pos = currentPosition();
  if (pos < 0 || pos + 1 >= int(order_.size())) return false;
  moveCursor(order_[std::size_t(pos + 1)], ReviewChange::Cursor);
  return true;
}

bool ReviewSession::previous() {
  const int pos = currentPosition();
  if (pos <= 0) return false;
  moveCursor(order_[std::size_t(pos - 1)], ReviewChange::Cursor);
  return true;
}

bool ReviewSession::nextUnnamed() {
  const int pos = currentPosition();
  if (pos < 0) return false;
  const std::size_t n = order_.size();
  for (std::size_t step = 1; step <= n; ++step) {
    const std::int32_t id = order_[(std::size_t(pos) + step) % n];
    if (classOf(id) != kUnassigned) continue;
    if (id != *cursor_) moveCursor(id, ReviewChange::Cursor);
    return true;
  }
  return false;
}

void ReviewSession::setCurrent(std::int32_t cluster) {
  checkCluster(cluster);
  if (cursor_ == cluster) return;
  moveCursor(cluster, ReviewChange::Cursor);
}

// ---- View, file, observers --------------------------------------------------------------------------

void ReviewSession::setView(nlohmann::json view) {
  view_ = std::move(view);
  ReviewChange change;
  change.flags = ReviewChange::View;
  changed(std::move(change));
}

void ReviewSession::setSchema(ClassSchema schema) {
  if (schema.size() == 0) throw Error("review session: the class schema has no class");
  auto check = [&](int code, const std::string& where) {
    if (code != kUnassigned && schema.indexOf(code) < 0)
      throw Error("review session: class " + std::to_string(code) + " (" + schema_.nameOf(code) + ") is used by " +
                  where + " but is not in schema '" + schema.name + "' (codes " + schema.idList() + ")");
  };
  for (const auto& [cluster, code] : mapping_) check(code, "cluster " + std::to_string(cluster));
  for (const auto* stack : {&undo_, &redo_})
    for (const LabelCommand& c : *stack) {
      for (int a : c.afterClasses()) check(a, "the undo history");
      for (int b : c.before) check(b, "the undo history");
    }
  schema_ = std::move(schema);
  suggester_ = Suggester(table_, schema_);
  refreshDerived();
  ReviewChange change;
  change.flags = ReviewChange::Schema;
  changed(std::move(change));
}

void ReviewSession::save() {
  if (path_.empty()) throw Error("review session: no session file to save to");
  // Every key saves the whole session; the cluster table (most of its bytes with K = 1000) is
  // serialised once and spliced in, so a save costs what the mapping and history cost.
  std::string text = stateJson().dump(1);
  text.pop_back();  // the closing brace
  if (tableText_.empty()) tableText_ = baseTable_.toJson().dump();
  text += ",\n \"clusters\": " + tableText_;
  if (hasTree_) text += ",\n \"tree\": " + treeText_;
  text += "\n}\n";
  writeTextFileAtomically(path_, text);
}

void ReviewSession::setPath(const std::string& path) {
  path_ = path;
  if (!path_.empty()) changed(ReviewChange{});
}

void ReviewSession::changed(ReviewChange change) {
  if (!path_.empty()) {
    try {
      save();
      saveError_.clear();
      change.flags |= ReviewChange::Saved;
    } catch (const std::exception& e) {
      // The decision stays in memory; the next action writes the whole session again.
      saveError_ = e.what();
      change.flags |= ReviewChange::SaveFailed;
    }
  }
  // A copy: a listener may remove itself (or add another) while being told.
  const std::vector<Observer> listeners = listeners_;
  int failed = 0;
  std::string last;
  for (ListenerRole role : {ListenerRole::Model, ListenerRole::View})
    for (const Observer& o : listeners) {
      if (o.role != role) continue;
      try {
        o.listener(change);
      } catch (const std::exception& e) {
        ++failed;
        last = e.what();
      } catch (...) {
        ++failed;
        last = "unknown error";
      }
    }
  if (failed)
    listenerError_ = (failed > 1 ? std::to_string(failed) + " observers of the session failed, the last: "
                                 : std::string("an observer of the session failed: ")) + last;
}

int ReviewSession::addListener(Listener listener, ListenerRole role) {
  listeners_.push_back({nextToken_, role, std::move(listener)});
  return nextToken_++;
}

void ReviewSession::removeListener(int token) {
  listeners_.erase(std::remove_if(listeners_.begin(), listeners_.end(),
                                  [&](const Observer& o) { return o.token == token; }),
                   listeners_.end());
}

std::string ReviewSession::takeListenerError() { return std::exchange(listenerError_, std::string()); }

}  // namespace dc3dcd
