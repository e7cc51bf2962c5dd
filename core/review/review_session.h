// The analyst's review session: an observable model, no widget, no Qt (3D Slicer's shape: the
// state and its logic here, widgets only observe it). Tests drive it exactly as the studio does.
//
// What it holds: the inputs (epoch paths, clusters path), the class schema, the cluster table
// (ClusterStatsTable: id, points, plan area, height change, ...), the mapping cluster → class
// code, the undo and redo stacks of label commands, the review cursor, and an opaque "view" JSON
// the UI owns (camera, colour mode, ...).
//
// How a widget uses it:
// - Open: ReviewSession::load(path) when the session file exists, else ReviewSession::create(...)
//   with the cluster table computed by computeClusterStatistics (in a worker thread).
//   openOrCreate() does exactly that choice. A bad file throws one Error naming file and field;
//   a bad file is never overwritten (create() refuses an existing path). After load(), once the
//   clusters file is read again, checkSameClusters(fresh table) refuses a re-run clustering.
// - Observe: addListener(f) → f(const ReviewChange&) after every change, on the thread that made
//   it (the UI calls the model on its GUI thread). ReviewChange says what changed (flags) and
//   which clusters; the table refreshes those rows, the views re-highlight when Cursor is set,
//   a status line shows progressText(). removeListener(token) before the widget dies.
// - Act: every keyboard action is one call: assignCurrentAndAdvance(code) (a digit: the class of
//   schema.indexOfHotkey(key)), next() / previous() (N, Space / P, Backspace), unassign(
//   current()) (U), undo() / redo() (Ctrl+Z / Ctrl+Shift+Z), setCurrent(id) (a click in the
//   table), assignBatch(ids, code) (name a group). Label actions are commands on the undo stack;
//   undo and redo put the cursor back where the command found it / left it. A new label action
//   clears the redo stack. Navigation is not undoable but is saved.
// - Autosave: with a session path set (create/load set it), EVERY action writes the whole session
//   atomically (temporary file + rename) before the call returns, so killing the process loses at
//   most the action in flight. A failed write does not undo the action in memory: saveError()
//   holds the message, listeners get ReviewChange::SaveFailed, and the next action retries.
//   save() (Ctrl+S) writes again; setView(json) stores the UI's view and saves — call it on
//   meaningful changes (camera released, colour mode), not on every mouse move.
// - Schema dialog: setSchema(edited) (refused when it drops a code in use).
// - Export: exportChangeMap (workflow/change_map_export.h) with changeMapping(), in a worker
//   thread on a copy of epoch 2; the session itself is only touched on the GUI thread.
//
// Coarse-to-fine review (a tree over the clusters, see cluster_tree.h):
// - buildTree(centroids, 50) once (Ward at K = 1000: 0.2-0.45 s of CPU, measured contended; or
//   ClusterTree::build in a worker and setTree(tree, 50) on the GUI thread); the session then
//   holds groups(): a partition of the clusters under review, first the tree cut into
//   50. setGroupCount(n) cuts again (undoable). A group's id is its smallest member's cluster id.
// - nameGroup(id, code) names every member in ONE undoable command; mergeGroups(a, b) (undoable);
//   split(planSplit(...)) replaces clusters by sub-clusters (new ids from nextClusterId(), each
//   in a group of its own; undoable; planSplit in a worker thread, split() on the GUI thread).
//   setGroupOpen(id, open) is UI state (saved, not undoable): the tree view shows the members.
// - The export needs the per-point ids with the splits applied: refinedClusterIds(pair, ids)
//   (applySplits; in the export worker, on the pair it loaded), then exportChangeMap with
//   changeMapping() as before. After load(), checkSameClusters compares baseClusters().
// - Suggestions: suggestion(cluster), groupSuggestion(group) (suggestions.h), recomputed as the
//   analyst names clusters (after every Mapping change). acceptSuggestion(...) is one undoable
//   command; acceptCurrentSuggestionAndAdvance() is the Enter key.
// - Review orders: setReviewOrder(ReviewOrder::...) re-sorts reviewOrder() and groupOrder().
// Listeners get ReviewChange::Groups when groups() changed, Clusters when clusters() changed
// (split or its undo), Order when the review orders changed.
//
// Session file (JSON): {"format": "dc3dcd-session", "version": 2 (1 still loads: no tree), "inputs": {...}, "schema":
// {...}, "mapping": {"<cluster id>": <class code>}, "review": {"cursor": <cluster id>},
// "history": {"undo": [command...], "redo": [command...]}, "view": {...}, "clusters": {cluster
// table}} and, from version 2, "tree" (ClusterTree::toJson), "groups": [[member ids]...],
// "review": {"order", "open_groups"}; split commands carry their ClusterSplit records (the
// sub-clusters' statistics too). It is also a mapping file for `dc3dcd apply-mapping`, except
// while splits are in force: readChangeMapping refuses it then (the points need applySplits).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "eval/class_schema.h"
#include "review/change_mapping.h"
#include "review/cluster_split.h"
#include "review/cluster_statistics.h"
#include "review/cluster_tree.h"
#include "review/suggestions.h"

namespace dc3dcd {

struct ReviewInputs {
  std::string epoch1, epoch2;   // the pair
  std::string clusters;         // a cloud with cluster_id, or a text column (may be epoch 2 itself)
  std::string clustersAttribute = "cluster_id";
  // "" or the method epoch 2 was aligned on epoch 1 with when the clusters were reviewed
  // ("vertical", "icp", "gicp"): resuming registers again, so the views show what was judged.
  std::string registration;
  // "" or the DC3DCD model whose predictions the clusters derive from when the clusters file's own
  // run record cannot say (a refined session's class-map clusters): what refine starts from.
  std::string model;
};

// One undoable action. Label kinds: every listed cluster goes from its `before` class to
// `after`. Structure kinds (Regroup, MergeGroups, Split) change groups() / clusters(): they keep
// the partition they found (groupsBefore) for undo and redo by doing the action again.
struct LabelCommand {
  enum class Kind {
    Assign, Unassign, AssignBatch,  // version 1
    AssignGroup,       // nameGroup: `group`'s members (in `clusters`) → after
    AcceptSuggestion,  // the suggested class of `group` (or of the single cluster) → after
    Regroup,           // setGroupCount(groupCount)
    MergeGroups,       // group ∪ otherGroup
    Split,             // split: split->sources replaced by split->ids
    AcceptSuggestions, // acceptAllSuggestions: each listed cluster → its own suggested class
  };
  Kind kind = Kind::Assign;
  std::vector<std::int32_t> clusters;
  std::vector<int> before;      // per cluster, kUnassigned when it had none
  int after = kUnassigned;      // kUnassigned for Unassign
  std::vector<int> afters;      // AcceptSuggestions: per cluster (then `after` is unused)
  std::optional<std::int32_t> cursorBefore, cursorAfter;
  // Group and structure payloads.
  std::int32_t group = -1, otherGroup = -1;
  int groupCount = 0;
  double confidence = 0;  // AcceptSuggestion: the suggestion's confidence (journal only)
  std::vector<std::vector<std::int32_t>> groupsBefore;
  std::optional<ClusterSplit> split;

  bool changesLabels() const { return !clusters.empty(); }
  // The class each listed cluster takes: `afters`, or `after` for all.
  std::vector<int> afterClasses() const;

  // "assign cluster 12 → New building", "unassign cluster 12", "assign 5 clusters → Demolition"
  std::string describe(const ClassSchema& schema) const;
};

// What a listener is told. `clusters`: the clusters whose class changed (empty otherwise).
struct ReviewChange {
  enum Flag : unsigned {
    Mapping = 1u << 0,     // some clusters changed class
    Cursor = 1u << 1,      // current() changed
    History = 1u << 2,     // canUndo / canRedo / their texts changed
    View = 1u << 3,        // view() replaced
    Saved = 1u << 4,       // the session file now holds this state
    SaveFailed = 1u << 5,  // the write failed: see saveError()
    Schema = 1u << 6,      // schema() replaced (names, colours, hotkeys, LAS codes)
    Groups = 1u << 7,      // groups() changed (tree built, cut, merge, split) or a group opened
    Clusters = 1u << 8,    // clusters() changed (split or its undo): rows added or removed
    Order = 1u << 9,       // reviewOrder() / groupOrder() re-sorted
  };
  unsigned flags = 0;
  std::vector<std::int32_t> clusters;
  bool has(Flag f) const { return (flags & f) != 0; }
};

// A group of clusters reviewed together. id = its smallest member.
struct ReviewGroup {
  std::int32_t id = 0;
  std::vector<std::int32_t> members;  // increasing
  std::int64_t points = 0;
};

// A group count for buildTree / setTree / setGroupCount: let the tree choose it from the data
// (ClusterTree::homogeneousGroups); the command records the count chosen.
inline constexpr int kGroupsFromData = 0;

enum class ReviewOrder {
  BiggestFirst,          // most points first (default)
  LeastConfidentFirst,   // lowest mean cluster_margin first when the clusters have it, else
                         // lowest suggestion confidence first
  MostUnexplainedFirst,  // most unnamed points first (groups by their unnamed members' points)
};
const char* reviewOrderName(ReviewOrder order);  // "biggest", "least_confident", "most_unexplained"

struct ReviewProgress {
  int namedClusters = 0, clusters = 0;
  std::int64_t namedPoints = 0, points = 0;  // points of the clustered epoch-2 points
};

class ReviewSession {
 public:
  using Listener = std::function<void(const ReviewChange&)>;

  ReviewSession() = default;
  ReviewSession(ReviewSession&&) = default;
  ReviewSession& operator=(ReviewSession&&) = default;
  ReviewSession(const ReviewSession&) = delete;
  ReviewSession& operator=(const ReviewSession&) = delete;

  // A new session on `table` (at least one cluster), cursor on the first cluster of the review
  // order. With a non-empty `sessionPath` it is written at once and after every action; throws
  // Error if that file already exists (load it instead: it holds someone's work).
  static ReviewSession create(ReviewInputs inputs, ClassSchema schema, ClusterStatsTable table,
                              const std::string& sessionPath = "");
  // Resumes a session file exactly (mapping, history, cursor, view); autosaves to the same path.
  // Throws Error "<path>: <field>: <problem>" on a missing, truncated or inconsistent file.
  static ReviewSession load(const std::string& sessionPath);
  // load() if `sessionPath` exists, else create().
  static ReviewSession openOrCreate(const std::string& sessionPath, ReviewInputs inputs, ClassSchema schema,
                                    ClusterStatsTable table);
  // Where the studio keeps the session of a pair by default: "<epoch 2's stem>.session.json" in the
  // pair's work folder (beside epoch 2 when writable, else per user: review/work_folder.h).
  static std::string defaultPath(const std::string& epoch2Path);
  // After load(), with the table recomputed from the clusters file: throws Error naming the
  // session file when the clusters are not those the session was made on (other ids or sizes),
  // so that a mapping is never applied to a re-run clustering by mistake.
  void checkSameClusters(const ClusterStatsTable& fresh) const;

  // ---- State ------------------------------------------------------------------------------------
  const ReviewInputs& inputs() const { return inputs_; }
  const ClassSchema& schema() const { return schema_; }
  // The clusters under review: the clusters file's, minus those split, plus the sub-clusters.
  const ClusterStatsTable& clusters() const { return table_; }
  // The clusters file's table, as created (what checkSameClusters compares).
  const ClusterStatsTable& baseClusters() const { return baseTable_; }
  const ClusterStats* cluster(std::int32_t id) const { return table_.find(id); }
  const std::map<std::int32_t, int>& mapping() const { return mapping_; }
  int classOf(std::int32_t cluster) const;  // kUnassigned when unnamed
  ChangeMapping changeMapping() const { return {schema_, mapping_}; }

  // Cluster ids, biggest cluster first, ties by smaller id.
  const std::vector<std::int32_t>& reviewOrder() const { return order_; }
  // The cluster under review (nullopt only for a default-constructed session).
  std::optional<std::int32_t> current() const { return cursor_; }
  // Position of current() in reviewOrder() (0-based), or -1.
  int currentPosition() const;

  ReviewProgress progress() const;
  // "37 / 50 clusters named, 91 % of points" (percent rounded down: 100 % only when all named).
  std::string progressText() const;

  const std::vector<LabelCommand>& undoStack() const { return undo_; }
  const std::vector<LabelCommand>& redoStack() const { return redo_; }
  bool canUndo() const { return !undo_.empty(); }
  bool canRedo() const { return !redo_.empty(); }
  // describe() of the command undo() / redo() would apply; empty when none (menu texts).
  std::string undoText() const;
  std::string redoText() const;

  const nlohmann::json& view() const { return view_; }
  const std::string& path() const { return path_; }
  const std::string& saveError() const { return saveError_; }

  // ---- Label commands (undoable; each saves) -----------------------------------------------------
  // Throws Error for an unknown cluster or a code that is not a class of the schema. A command
  // that would change nothing is not recorded (and saves nothing).
  void assign(std::int32_t cluster, int classCode);
  void unassign(std::int32_t cluster);
  void assignBatch(const std::vector<std::int32_t>& clusters, int classCode);  // kUnassigned: unassign all
  // The digit key: the current cluster gets `classCode` and the cursor moves to the next cluster of
  // the review order (it stays on the last one), as ONE command: undo restores class and cursor.
  void assignCurrentAndAdvance(int classCode);
  bool undo();  // false when there is nothing to undo
  bool redo();

  // ---- Navigation (saved, not undoable) ----------------------------------------------------------
  bool next();      // false at the end of the review order
  bool previous();  // false at the start
  bool nextUnnamed();  // the next cluster after current() (wrapping) with no class; false if none
  void setCurrent(std::int32_t cluster);  // throws Error for an unknown cluster

  // ---- Coarse-to-fine: tree and groups -----------------------------------------------------------
  // Builds the tree over clusters() (Ward on `centroids` when given, else on the standardised
  // statistics) and cuts it into `groups` groups. Saved, not undoable (the tree is part of the
  // session from then on); again later: replaces tree and groups, keeps the history.
  // groups = kGroupsFromData: the tree's homogeneousGroups() (the studio's default).
  void buildTree(const ClusterCentroids* centroids = nullptr, int groups = 50);
  // The same with a tree built elsewhere (ClusterTree::build on baseClusters() in a worker
  // thread: about 0.45 s of CPU at K = 1000). Throws Error when its leaves are not baseClusters().
  void setTree(ClusterTree tree, int groups = 50);
  bool hasTree() const { return hasTree_; }
  const ClusterTree& tree() const { return tree_; }
  // Current groups, by increasing id (without a tree: one group per cluster).
  const std::vector<ReviewGroup>& groups() const { return groups_; }
  const ReviewGroup* group(std::int32_t id) const;
  std::int32_t groupOf(std::int32_t cluster) const;  // throws Error for an unknown cluster
  // The class all members share, or kUnassigned when some member is unnamed or they differ.
  int groupClass(std::int32_t group) const;
  std::int64_t unnamedPoints(std::int32_t group) const;
  // Group ids in the review order.
  const std::vector<std::int32_t>& groupOrder() const { return groupOrder_; }
  // The group of current() (-1 when none).
  std::int32_t currentGroup() const;

  // Undoable (each one command), each saves. Throws Error for unknown groups / bad codes.
  // Cut the tree again (clusters made by splits stay apart); kGroupsFromData as in buildTree.
  void setGroupCount(int groups);
  // All members → classCode; with `advance`, the cursor moves to the biggest member of the next
  // group in groupOrder() that still has unnamed members (one command: undo moves it back).
  void nameGroup(std::int32_t group, int classCode, bool advance = true);
  void mergeGroups(std::int32_t a, std::int32_t b);
  // Every cluster still unnamed → classCode, as ONE command (an AssignBatch): once the changes are
  // named, "the rest is Unchanged" is one key, not one per group. Nothing when none is unnamed.
  void nameUnnamed(int classCode);
  // Replaces plan.sources (active clusters, any groups) by plan.ids (from planSplit with
  // firstNewId = nextClusterId()); throws Error when a source is not under review or an id is taken.
  void split(ClusterSplit plan);
  std::int32_t nextClusterId() const;
  // The splits in force, in the order they were made.
  std::vector<const ClusterSplit*> splits() const;
  // Per-point cluster ids of the clusters file with the splits applied (what the export needs).
  std::vector<std::int32_t> refinedClusterIds(const EpochPair& pair, std::vector<std::int32_t> clusterOfPoint2) const;

  // UI state (saved, not undoable).
  void setGroupOpen(std::int32_t group, bool open);
  bool isGroupOpen(std::int32_t group) const { return openGroups_.count(group) != 0; }

  // ---- Suggestions ---------------------------------------------------------------------------------
  Suggestion suggestion(std::int32_t cluster) const;
  Suggestion groupSuggestion(std::int32_t group) const;
  // One undoable command each; nothing when there is no suggestion or it is the class already.
  void acceptSuggestion(std::int32_t cluster);
  void acceptGroupSuggestion(std::int32_t group, bool advance = true);
  // Every unnamed cluster whose suggestion has at least `minConfidence` → its suggested class, as
  // ONE command (the end of a review: "the rest as suggested"). Returns how many were named.
  std::size_t acceptAllSuggestions(double minConfidence = 0);
  // Enter: on a closed group of several clusters, its suggestion and on to the next group;
  // otherwise the current cluster's suggestion and on to the next cluster.
  void acceptCurrentSuggestionAndAdvance();

  // ---- Review order (saved, not undoable) ----------------------------------------------------------
  void setReviewOrder(ReviewOrder order);
  ReviewOrder reviewOrderKind() const { return orderKind_; }

  // ---- View and file -----------------------------------------------------------------------------
  void setView(nlohmann::json view);
  // The schema dialog's result (saved, not undoable). Throws Error, changing nothing, when a class
  // code in use by the mapping or the history is not in `schema`.
  void setSchema(ClassSchema schema);
  // Writes the session now (to path()); throws Error naming the file on failure.
  void save();
  // Starts autosaving to `path` (written at once); empty stops autosaving.
  void setPath(const std::string& path);

  nlohmann::json toJson() const;

  // ---- Observers ---------------------------------------------------------------------------------
  // Models (a table over the session) are told before views (the window that reads those models),
  // so a view never reads a model that has not seen the change yet.
  enum class ListenerRole { Model, View };
  int addListener(Listener listener, ListenerRole role = ListenerRole::View);  // a token for removeListener
  void removeListener(int token);
  // Every listener is told, whatever another one throws; what a listener threw (the last, with how
  // many failed) waits here for the UI to show as a message, and is cleared by taking it.
  std::string takeListenerError();

 private:
  void apply(LabelCommand command);  // records, applies, saves, notifies
  void setClasses(const std::vector<std::int32_t>& clusters, const std::vector<int>& classes);
  void moveCursor(std::optional<std::int32_t> to, unsigned flags);
  void checkCluster(std::int32_t cluster) const;
  void checkCode(int classCode) const;
  void buildOrder();
  void changed(ReviewChange change);  // autosave + notify
  nlohmann::json stateJson() const;   // toJson() without the cluster table
  // Coarse-to-fine internals (review_session_groups.cpp).
  void doStructure(LabelCommand& c);   // (re)applies a Regroup / MergeGroups / Split
  void undoStructure(const LabelCommand& c);
  void setGroups(std::vector<std::vector<std::int32_t>> partition);
  std::vector<std::vector<std::int32_t>> partition() const;
  void rebuildTable();                 // table_ from baseTable_ and the splits in the undo stack
  void refreshDerived();               // suggester, orders, group index
  void nameMembers(LabelCommand c, std::int32_t group, bool advance);
  std::optional<std::int32_t> nextGroupStart(std::int32_t after) const;

  ReviewInputs inputs_;
  ClassSchema schema_;
  ClusterStatsTable baseTable_, table_;
  bool hasTree_ = false;
  ClusterTree tree_;
  std::string treeText_;  // tree_'s JSON, made once per buildTree
  std::vector<ReviewGroup> groups_;
  std::map<std::int32_t, std::int32_t> groupOfCluster_;
  std::vector<std::int32_t> groupOrder_;
  std::set<std::int32_t> openGroups_;
  ReviewOrder orderKind_ = ReviewOrder::BiggestFirst;
  Suggester suggester_;
  std::map<std::int32_t, ClusterStats> allRows_;  // every cluster ever reviewed: base and split-born
  mutable std::map<std::int32_t, Suggestion> suggestionCache_;  // cleared on every Mapping change
  std::map<std::int32_t, int> mapping_;
  std::vector<std::int32_t> order_;
  std::optional<std::int32_t> cursor_;
  std::vector<LabelCommand> undo_, redo_;
  nlohmann::json view_ = nlohmann::json::object();
  std::string path_, saveError_;
  std::string tableText_;  // the cluster table's JSON, made once: it never changes in a session
  struct Observer {
    int token;
    ListenerRole role;
    Listener listener;
  };
  std::vector<Observer> listeners_;
  std::string listenerError_;
  int nextToken_ = 1;
};

}  // namespace dc3dcd
