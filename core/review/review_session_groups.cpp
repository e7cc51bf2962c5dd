// The coarse-to-fine half of ReviewSession: tree, groups, split, merge, suggestions, review
// orders. Structure commands keep the partition they found (groupsBefore) and are redone by doing
// them again, which is exact: a cut, a merge and a split are deterministic functions of the state.
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "review/review_session.h"

namespace dc3dcd {

namespace {
// A cut's number of groups: >= 1, or kGroupsFromData for the tree's own choice.
void checkGroupCount(int groups) {
  if (groups < 1 && groups != kGroupsFromData) throw Error("review session: the number of groups must be >= 1");
}
int groupCountOf(const ClusterTree& tree, int groups) { return groups == kGroupsFromData ? tree.homogeneousGroups() : groups; }
}  // namespace

const char* reviewOrderName(ReviewOrder order) {
  switch (order) {
    case ReviewOrder::BiggestFirst: return "biggest";
    case ReviewOrder::LeastConfidentFirst: return "least_confident";
    case ReviewOrder::MostUnexplainedFirst: return "most_unexplained";
  }
  return "biggest";
}

// ---- Derived state ----------------------------------------------------------------------------------

void ReviewSession::refreshDerived() {
  suggestionCache_.clear();
  groupOfCluster_.clear();
  for (ReviewGroup& g : groups_) {
    g.points = 0;
    for (std::int32_t m : g.members) {
      groupOfCluster_[m] = g.id;
      g.points += table_.find(m)->points;
    }
  }
  buildOrder();
  if (cursor_ && !table_.find(*cursor_)) cursor_ = order_.front();
}

void ReviewSession::buildOrder() {
  // The sort key of a cluster: larger first. Least confident: lower margin (or confidence) first.
  const bool haveMargins = !table_.clusters.empty() &&
                           std::all_of(table_.clusters.begin(), table_.clusters.end(),
                                       [](const ClusterStats& c) { return std::isfinite(c.meanMargin); });
  std::map<std::int32_t, double> key;
  for (const ClusterStats& c : table_.clusters) {
    switch (orderKind_) {
      case ReviewOrder::BiggestFirst: key[c.id] = double(c.points); break;
      case ReviewOrder::LeastConfidentFirst:
        key[c.id] = classOf(c.id) != kUnassigned ? -1e300 : haveMargins ? -c.meanMargin : -suggestion(c.id).confidence;
        break;
      case ReviewOrder::MostUnexplainedFirst: key[c.id] = classOf(c.id) == kUnassigned ? double(c.points) : 0.0; break;
    }
  }
  auto byKey = [&](std::int32_t a, std::int32_t b, double ka, double kb, std::int64_t pa, std::int64_t pb) {
    if (ka != kb) return ka > kb;
    if (pa != pb) return pa > pb;
    return a < b;
  };
  order_.clear();
  for (const ClusterStats& c : table_.clusters) order_.push_back(c.id);
  std::stable_sort(order_.begin(), order_.end(), [&](std::int32_t a, std::int32_t b) {
    return byKey(a, b, key[a], key[b], table_.find(a)->points, table_.find(b)->points);
  });
  // Groups: by points, their unnamed points, or their least confident member's key.
  std::map<std::int32_t, double> groupKey;
  for (const ReviewGroup& g : groups_) {
    switch (orderKind_) {
      case ReviewOrder::BiggestFirst: groupKey[g.id] = double(g.points); break;
      case ReviewOrder::MostUnexplainedFirst: groupKey[g.id] = double(unnamedPoints(g.id)); break;
      case ReviewOrder::LeastConfidentFirst:
        groupKey[g.id] = unnamedPoints(g.id) == 0 ? -1e300
                         : haveMargins ? -[&] {
                             double m = 0;
                             for (std::int32_t c : g.members) m += table_.find(c)->meanMargin * double(table_.find(c)->points);
                             return m / double(g.points);
                           }()
                                       : -groupSuggestion(g.id).confidence;
        break;
    }
  }
  groupOrder_.clear();
  for (const ReviewGroup& g : groups_) groupOrder_.push_back(g.id);
  std::stable_sort(groupOrder_.begin(), groupOrder_.end(), [&](std::int32_t a, std::int32_t b) {
    return byKey(a, b, groupKey[a], groupKey[b], group(a)->points, group(b)->points);
  });
}

void ReviewSession::setReviewOrder(ReviewOrder order) {
  orderKind_ = order;
  buildOrder();
  ReviewChange change;
  change.flags = ReviewChange::Order;
  changed(std::move(change));
}

// ---- Groups -----------------------------------------------------------------------------------------

const ReviewGroup* ReviewSession::group(std::int32_t id) const {
  auto it = std::lower_bound(groups_.begin(), groups_.end(), id,
                             [](const ReviewGroup& g, std::int32_t v) { return g.id < v; });
  return it != groups_.end() && it->id == id ? &*it : nullptr;
}

std::int32_t ReviewSession::groupOf(std::int32_t cluster) const {
  auto it = groupOfCluster_.find(cluster);
  if (it == groupOfCluster_.end())
    throw Error("review session: cluster " + std::to_string(cluster) + " is not under review");
  return it->second;
}

std::int32_t ReviewSession::currentGroup() const {
  if (!cursor_) return -1;
  auto it = groupOfCluster_.find(*cursor_);
  return it == groupOfCluster_.end() ? -1 : it->second;
}

int ReviewSession::groupClass(std::int32_t id) const {
  const ReviewGroup* g = group(id);
  if (!g) return kUnassigned;
  const int first = classOf(g->members.front());
  for (std::int32_t m : g->members)
    if (classOf(m) != first) return kUnassigned;
  return first;
}

std::int64_t ReviewSession::unnamedPoints(std::int32_t id) const {
  const ReviewGroup* g = group(id);
  std::int64_t n = 0;
  if (g)
    for (std::int32_t m : g->members)
      if (classOf(m) == kUnassigned) n += table_.find(m)->points;
  return n;
}

std::vector<std::vector<std::int32_t>> ReviewSession::partition() const {
  std::vector<std::vector<std::int32_t>> p;
  for (const ReviewGroup& g : groups_) p.push_back(g.members);
  return p;
}

void ReviewSession::setGroups(std::vector<std::vector<std::int32_t>> partition) {
  // Always a partition of clusters(): a cluster not under review or seen twice is dropped, one
  // left out gets a group of its own (a hand-edited journal cannot break the invariant).
  groups_.clear();
  std::set<std::int32_t> seen;
  for (auto& members : partition) {
    members.erase(std::remove_if(members.begin(), members.end(),
                                 [&](std::int32_t m) { return !table_.find(m) || !seen.insert(m).second; }),
                  members.end());
    if (members.empty()) continue;
    std::sort(members.begin(), members.end());
    groups_.push_back({members.front(), std::move(members), 0});
  }
  for (const ClusterStats& c : table_.clusters)
    if (!seen.count(c.id)) groups_.push_back({c.id, {c.id}, 0});
  std::sort(groups_.begin(), groups_.end(), [](const ReviewGroup& a, const ReviewGroup& b) { return a.id < b.id; });
  for (auto it = openGroups_.begin(); it != openGroups_.end();)
    it = group(*it) ? std::next(it) : openGroups_.erase(it);
}

void ReviewSession::buildTree(const ClusterCentroids* centroids, int groups) {
  checkGroupCount(groups);
  setTree(ClusterTree::build(baseTable_, centroids), groups);
}

void ReviewSession::setTree(ClusterTree tree, int groups) {
  checkGroupCount(groups);
  bool same = tree.leaves() == int(baseTable_.clusters.size());
  for (int i = 0; same && i < tree.leaves(); ++i)
    same = tree.nodes()[std::size_t(i)].cluster == baseTable_.clusters[std::size_t(i)].id;
  if (!same) throw Error("review session: the tree was not built on this session's clusters");
  tree_ = std::move(tree);
  treeText_ = tree_.toJson().dump();
  hasTree_ = true;
  LabelCommand cut;
  cut.kind = LabelCommand::Kind::Regroup;
  cut.groupCount = groupCountOf(tree_, groups);
  doStructure(cut);  // the first cut is part of building, not a command
  refreshDerived();
  ReviewChange change;
  change.flags = ReviewChange::Groups | ReviewChange::Order;
  changed(std::move(change));
}

std::optional<std::int32_t> ReviewSession::nextGroupStart(std::int32_t after) const {
  const auto pos = std::find(groupOrder_.begin(), groupOrder_.end(), after);
  const std::size_t n = groupOrder_.size(), start = pos == groupOrder_.end() ? 0 : std::size_t(pos - groupOrder_.begin());
  for (std::size_t step = 1; step <= n; ++step) {
    const std::int32_t g = groupOrder_[(start + step) % n];
    if (unnamedPoints(g) == 0) continue;
    for (std::int32_t c : order_)  // its first member in the cluster order
      if (groupOf(c) == g) return c;
  }
  return std::nullopt;
}

void ReviewSession::nameMembers(LabelCommand c, std::int32_t groupId, bool advance) {
  const ReviewGroup* g = group(groupId);
  if (!g) throw Error("review session: no group " + std::to_string(groupId));
  checkCode(c.after);
  c.group = groupId;
  for (std::int32_t m : g->members)
    if (classOf(m) != c.after) {
      c.clusters.push_back(m);
      c.before.push_back(classOf(m));
    }
  c.cursorBefore = cursor_;
  c.cursorAfter = cursor_;
  if (advance) {
    // Where the cursor goes once this group is named: the next group still holding unnamed points.
    const std::map<std::int32_t, int> saved = mapping_;
    setClasses(c.clusters, std::vector<int>(c.clusters.size(), c.after));
    if (auto next = nextGroupStart(groupId)) c.cursorAfter = next;
    mapping_ = saved;
  }
  if (c.clusters.empty()) {
    if (c.cursorAfter != cursor_) moveCursor(c.cursorAfter, ReviewChange::Cursor);
    return;
  }
  apply(std::move(c));
}

void ReviewSession::nameGroup(std::int32_t groupId, int classCode, bool advance) {
  LabelCommand c;
  c.kind = LabelCommand::Kind::AssignGroup;
  c.after = classCode;
  nameMembers(std::move(c), groupId, advance);
}

void ReviewSession::nameUnnamed(int classCode) {
  checkCode(classCode);
  std::vector<std::int32_t> unnamed;
  for (const ClusterStats& c : table_.clusters)
    if (classOf(c.id) == kUnassigned) unnamed.push_back(c.id);
  assignBatch(unnamed, classCode);
}

void ReviewSession::setGroupCount(int groups) {
  if (!hasTree_) throw Error("review session: no tree to cut (build it first)");
  checkGroupCount(groups);
  LabelCommand c;
  c.kind = LabelCommand::Kind::Regroup;
  c.groupCount = groupCountOf(tree_, groups);
  c.cursorBefore = c.cursorAfter = cursor_;
  apply(std::move(c));
}

void ReviewSession::mergeGroups(std::int32_t a, std::int32_t b) {
  if (!group(a) || !group(b)) throw Error("review session: no group " + std::to_string(group(a) ? b : a));
  if (a == b) return;
  LabelCommand c;
  c.kind = LabelCommand::Kind::MergeGroups;
  c.group = std::min(a, b);
  c.otherGroup = std::max(a, b);
  c.cursorBefore = c.cursorAfter = cursor_;
  apply(std::move(c));
}

std::int32_t ReviewSession::nextClusterId() const { return allRows_.empty() ? 0 : allRows_.rbegin()->first + 1; }

void ReviewSession::split(ClusterSplit plan) {
  if (plan.parts() < 2 || plan.stats.size() != plan.ids.size())
    throw Error("review session: a split needs at least two parts, each with its statistics");
  for (std::int32_t s : plan.sources) checkCluster(s);
  for (std::int32_t id : plan.ids)
    if (allRows_.count(id))
      throw Error("review session: split: cluster id " + std::to_string(id) + " is taken (plan with nextClusterId())");
  LabelCommand c;
  c.kind = LabelCommand::Kind::Split;
  c.group = groupOf(plan.sources.front());
  c.cursorBefore = cursor_;
  c.cursorAfter = cursor_ && std::count(plan.sources.begin(), plan.sources.end(), *cursor_) ? plan.ids.front() : cursor_;
  c.split = std::move(plan);
  apply(std::move(c));
}

std::vector<const ClusterSplit*> ReviewSession::splits() const {
  std::vector<const ClusterSplit*> out;
  for (const LabelCommand& c : undo_)
    if (c.kind == LabelCommand::Kind::Split && c.split) out.push_back(&*c.split);
  return out;
}

std::vector<std::int32_t> ReviewSession::refinedClusterIds(const EpochPair& pair,
                                                          std::vector<std::int32_t> clusterOfPoint2) const {
  std::vector<ClusterSplit> list;
  for (const ClusterSplit* s : splits()) list.push_back(*s);
  return applySplits(pair, std::move(clusterOfPoint2), list, baseTable_.options);
}

void ReviewSession::rebuildTable() {
  std::set<std::int32_t> active;
  for (const ClusterStats& c : baseTable_.clusters) active.insert(c.id);
  for (const ClusterSplit* s : splits()) {
    for (std::int32_t id : s->sources) active.erase(id);
    active.insert(s->ids.begin(), s->ids.end());
  }
  table_.clusters.clear();
  for (std::int32_t id : active) table_.clusters.push_back(allRows_.at(id));
  suggester_ = Suggester(table_, schema_);
}

void ReviewSession::doStructure(LabelCommand& c) {
  c.groupsBefore = partition();
  std::vector<std::vector<std::int32_t>> next;
  switch (c.kind) {
    case LabelCommand::Kind::Regroup: {
      // The cut over the clusters file's clusters; those split away replaced by nothing, and
      // every split-born cluster a group of its own (the analyst split it to name it apart).
      std::set<std::int32_t> base;
      for (const ClusterStats& r : baseTable_.clusters) base.insert(r.id);
      for (auto members : tree_.cut(c.groupCount)) {
        members.erase(std::remove_if(members.begin(), members.end(), [&](std::int32_t m) { return !table_.find(m); }),
                      members.end());
        next.push_back(std::move(members));
      }
      for (const ClusterStats& r : table_.clusters)
        if (!base.count(r.id)) next.push_back({r.id});
      break;
    }
    case LabelCommand::Kind::MergeGroups: {
      next = c.groupsBefore;
      auto byId = [&](std::int32_t id) {
        return std::find_if(next.begin(), next.end(), [&](const auto& g) { return !g.empty() && g.front() == id; });
      };
      const auto a = byId(c.group), b = byId(c.otherGroup);
      if (a == next.end() || b == next.end() || a == b) break;  // a journal naming groups that are gone: no-op
      a->insert(a->end(), b->begin(), b->end());
      b->clear();
      break;
    }
    case LabelCommand::Kind::Split: {
      const ClusterSplit& s = *c.split;
      for (std::size_t p = 0; p < s.ids.size(); ++p) allRows_[s.ids[p]] = s.stats[p];
      undo_.push_back(c);  // rebuildTable reads the splits in force from the undo stack
      rebuildTable();
      undo_.pop_back();
      for (auto members : c.groupsBefore) {
        members.erase(std::remove_if(members.begin(), members.end(),
                                     [&](std::int32_t m) { return std::count(s.sources.begin(), s.sources.end(), m) > 0; }),
                      members.end());
        next.push_back(std::move(members));
      }
      for (std::int32_t id : s.ids) next.push_back({id});
      break;
    }
    default: return;
  }
  setGroups(std::move(next));
}

void ReviewSession::undoStructure(const LabelCommand& c) {
  if (c.kind == LabelCommand::Kind::Split) rebuildTable();  // c is off the undo stack already
  setGroups(c.groupsBefore);
}

void ReviewSession::setGroupOpen(std::int32_t id, bool open) {
  if (!group(id)) throw Error("review session: no group " + std::to_string(id));
  if (open == isGroupOpen(id)) return;
  if (open) openGroups_.insert(id);
  else openGroups_.erase(id);
  ReviewChange change;
  change.flags = ReviewChange::Groups;
  changed(std::move(change));
}

// ---- Suggestions ------------------------------------------------------------------------------------

Suggestion ReviewSession::suggestion(std::int32_t cluster) const {
  auto it = suggestionCache_.find(cluster);
  if (it != suggestionCache_.end()) return it->second;
  const ClusterStats* row = table_.find(cluster);
  if (!row) throw Error("review session: cluster " + std::to_string(cluster) + " is not under review");
  std::map<std::int32_t, int> named;
  for (const auto& [id, code] : mapping_)
    if (table_.find(id)) named.emplace(id, code);
  named.erase(cluster);  // a cluster is not its own witness
  return suggestionCache_[cluster] = suggester_.suggest(*row, named);
}

Suggestion ReviewSession::groupSuggestion(std::int32_t id) const {
  const ReviewGroup* g = group(id);
  if (!g) throw Error("review session: no group " + std::to_string(id));
  if (g->members.size() == 1) return suggestion(g->members.front());
  // Points-weighted vote of the members' suggestions: a group is what most of its points are.
  std::map<int, double> votes;
  double total = 0;
  for (std::int32_t m : g->members) {
    const Suggestion s = suggestion(m);
    const double w = double(table_.find(m)->points);
    total += w;
    if (s.source != Suggestion::Source::None) votes[s.classCode] += w * s.confidence;
  }
  Suggestion out;
  for (const auto& [code, v] : votes)
    if (v / total > out.confidence) out = {code, v / total, Suggestion::Source::NamedClusters};
  if (out.classCode != kUnassigned && mapping_.empty()) out.source = Suggestion::Source::Rules;
  return out;
}

void ReviewSession::acceptSuggestion(std::int32_t cluster) {
  checkCluster(cluster);
  const Suggestion s = suggestion(cluster);
  if (s.source == Suggestion::Source::None || classOf(cluster) == s.classCode) return;
  LabelCommand c;
  c.kind = LabelCommand::Kind::AcceptSuggestion;
  c.clusters = {cluster};
  c.before = {classOf(cluster)};
  c.after = s.classCode;
  c.confidence = s.confidence;
  c.cursorBefore = c.cursorAfter = cursor_;
  apply(std::move(c));
}

void ReviewSession::acceptGroupSuggestion(std::int32_t id, bool advance) {
  const Suggestion s = groupSuggestion(id);
  if (s.source == Suggestion::Source::None) return;
  LabelCommand c;
  c.kind = LabelCommand::Kind::AcceptSuggestion;
  c.after = s.classCode;
  c.confidence = s.confidence;
  nameMembers(std::move(c), id, advance);
}

std::size_t ReviewSession::acceptAllSuggestions(double minConfidence) {
  LabelCommand c;
  c.kind = LabelCommand::Kind::AcceptSuggestions;
  for (const ClusterStats& row : table_.clusters) {
    if (classOf(row.id) != kUnassigned) continue;
    const Suggestion s = suggestion(row.id);
    if (s.source == Suggestion::Source::None || s.classCode == kUnassigned || s.confidence < minConfidence) continue;
    c.clusters.push_back(row.id);
    c.before.push_back(kUnassigned);
    c.afters.push_back(s.classCode);
  }
  if (c.clusters.empty()) return 0;
  const std::size_t named = c.clusters.size();
  c.cursorBefore = c.cursorAfter = cursor_;
  apply(std::move(c));
  return named;
}

void ReviewSession::acceptCurrentSuggestionAndAdvance() {
  if (!cursor_) throw Error("review session: no cluster under review");
  const std::int32_t g = currentGroup();
  if (hasTree_ && group(g) && group(g)->members.size() > 1 && !isGroupOpen(g)) {
    acceptGroupSuggestion(g, true);
    return;
  }
  const Suggestion s = suggestion(*cursor_);
  if (s.source == Suggestion::Source::None) return;
  const int pos = currentPosition();
  const std::int32_t nextId = order_[std::size_t(std::min(pos + 1, int(order_.size()) - 1))];
  if (classOf(*cursor_) == s.classCode) {
    if (nextId != *cursor_) moveCursor(nextId, ReviewChange::Cursor);
    return;
  }
  LabelCommand c;
  c.kind = LabelCommand::Kind::AcceptSuggestion;
  c.clusters = {*cursor_};
  c.before = {classOf(*cursor_)};
  c.after = s.classCode;
  c.confidence = s.confidence;
  c.cursorBefore = cursor_;
  c.cursorAfter = nextId;
  apply(std::move(c));
}

}  // namespace dc3dcd
