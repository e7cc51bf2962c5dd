// The coarse-to-fine review model with no widget: the tree and its cuts, groups named in one
// command, merge / regroup / split with undo and redo, suggestions that follow the analyst's
// names, review orders, and the session file (version 2 journal; version 1 still loads).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "common/error.h"
#include "review/review_session.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

// Three families of four clusters each, told apart by their change: new (dz +8, no epoch-1
// neighbour), unchanged (dz 0), lowered (dz −8). Cluster k has 100 + 10 k points.
ClusterStatsTable families() {
  ClusterStatsTable t;
  for (int k = 0; k < 12; ++k) {
    ClusterStats s;
    s.id = k;
    s.points = 100 + 10 * k;
    const int family = k % 3;
    s.meanHeightChange = family == 0 ? 8.0 + 0.1 * k : family == 1 ? 0.05 * k : -8.0 - 0.1 * k;
    s.shareWithoutEpoch1 = family == 0 ? 0.95 : family == 1 ? 0.02 : 0.6;
    s.planArea = double(s.points) / 4;
    s.bounds.extend(Eigen::Vector3d(k, 0, 0));
    s.bounds.extend(Eigen::Vector3d(k + 1, 1, 1));
    s.centroid = Eigen::Vector3d(k + 0.5, 0.5, 0.5);
    t.clusters.push_back(s);
    t.points += s.points;
  }
  return t;
}

std::vector<std::int32_t> family(int f) {
  std::vector<std::int32_t> out;
  for (int k = f; k < 12; k += 3) out.push_back(k);
  return out;
}

ReviewInputs inputs() { return {"/data/e1.las", "/data/e2.las", "/data/km.las", "cluster_id"}; }

std::string freshPath(const std::string& name) {
  const std::string p = test::tempDir() + "/" + name;
  fs::remove(p);
  return p;
}

// A 20 m × 20 m flat epoch 1 (z = 0, 0.5 m grid); epoch 2 the same ground with a 6 m × 6 m
// "new building" roof at z = 5 over part of it. Cluster 0: all ground and roof (a mixed cluster);
// cluster 1: a strip of ground apart.
struct TinyPair {
  EpochPair pair;
  std::vector<std::int32_t> clusters;
  std::size_t roofPoints = 0;
};

TinyPair tinyPair() {
  PointCloud e1, e2;
  const Eigen::Vector3d o(1000, 2000, 100);
  std::vector<std::int32_t> ids;
  std::size_t roof = 0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = 0.5 * i, y = 0.5 * j;
      e1.appendPoint(o + Eigen::Vector3d(x, y, 0));
      const bool onRoof = x >= 2 && x < 8 && y >= 2 && y < 8;
      e2.appendPoint(o + Eigen::Vector3d(x + 0.1, y + 0.1, onRoof ? 5.0 : 0.02));
      ids.push_back(x >= 15 ? 1 : 0);
      roof += onRoof;
    }
  return {EpochPair(std::move(e1), std::move(e2)), ids, roof};
}

}  // namespace

TEST_CASE("tree: the Ward dendrogram of the clusters, cut at any level") {
  const ClusterStatsTable t = families();
  const ClusterTree tree = ClusterTree::build(t);
  CHECK(tree.space() == ClusterTree::Space::Statistics);
  CHECK_EQ(tree.leaves(), 12);
  REQUIRE(tree.nodes().size() == 23u);  // 12 leaves + 11 merges
  CHECK_EQ(tree.nodes()[std::size_t(tree.root())].points, t.points);
  for (int m = 13; m < 23; ++m)  // Ward's merge costs never decrease
    CHECK(tree.nodes()[std::size_t(m)].height >= tree.nodes()[std::size_t(m - 1)].height - 1e-9);
  // Three groups: exactly the three families.
  const auto three = tree.cut(3);
  REQUIRE(three.size() == 3u);
  CHECK(three[0] == family(0));
  CHECK(three[1] == family(1));
  CHECK(three[2] == family(2));
  CHECK_EQ(tree.cut(1).size(), 1u);
  CHECK_EQ(tree.cut(1)[0].size(), 12u);
  CHECK_EQ(tree.cut(12).size(), 12u);
  CHECK_EQ(tree.cut(500).size(), 12u);  // clamped
  CHECK_EQ(tree.cut(0).size(), 1u);
  // The space: standardised columns, height change and newness (the change columns) weighted so
  // that their spread over the clusters is √3, not 1.
  int dims = 0;
  const std::vector<float> space = ClusterTree::statisticsSpace(t, dims);
  REQUIRE(dims == 2);  // no features in this table
  for (int c = 0; c < dims; ++c) {
    double sum = 0, squares = 0;
    for (std::size_t r = 0; r < t.clusters.size(); ++r) {
      sum += space[r * 2 + std::size_t(c)];
      squares += double(space[r * 2 + std::size_t(c)]) * space[r * 2 + std::size_t(c)];
    }
    const double n = double(t.clusters.size());
    CHECK_NEAR(std::sqrt(squares / n - (sum / n) * (sum / n)), std::sqrt(3.0), 1e-4);
  }
  // Round trip through the session file's form.
  const ClusterTree back = ClusterTree::fromJson(tree.toJson(), "s.json", t);
  CHECK(back.cut(3) == three);
  CHECK(back.toJson() == tree.toJson());
  CHECK_THROWS_WITH(ClusterTree::fromJson({{"space", "statistics"}, {"leaves", {0, 1}}, {"merges", {{0, 0, 1.0}}}}, "s.json", t),
                    "s.json: tree.merges[0]: children must be two distinct earlier nodes");
  CHECK_THROWS_WITH(ClusterTree::fromJson({{"space", "statistics"}, {"leaves", {0, 99}}, {"merges", nlohmann::json::array()}},
                                          "s.json", t),
                    "tree.leaves: cluster 99 is not in the cluster table");

  // Centroids given: the tree follows them, not the statistics (here: clusters 0-5 vs 6-11).
  ClusterCentroids c;
  c.dims = 2;
  for (int k = 0; k < 12; ++k) {
    c.ids.push_back(k);
    c.values.push_back(k < 6 ? 0.f : 10.f);
    c.values.push_back(0.01f * float(k));
  }
  const ClusterTree byCentroids = ClusterTree::build(t, &c);
  CHECK(byCentroids.space() == ClusterTree::Space::Centroids);
  const auto two = byCentroids.cut(2);
  REQUIRE(two.size() == 2u);
  CHECK(two[0] == std::vector<std::int32_t>({0, 1, 2, 3, 4, 5}));
  c.ids.pop_back();
  c.values.resize(c.values.size() - 2);
  CHECK_THROWS_WITH(ClusterTree::build(t, &c), "cluster tree: no centroid for cluster 11");
}

TEST_CASE("groups: named in one command, undo and redo; the cursor goes to the next group") {
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  CHECK(!s.hasTree());
  CHECK_EQ(s.groups().size(), 12u);  // without a tree: one group per cluster
  s.buildTree(nullptr, 3);
  CHECK(s.hasTree());
  REQUIRE(s.groups().size() == 3u);
  CHECK(!s.canUndo());  // building the tree is not a command
  CHECK_EQ(s.groupOf(9), 0);
  CHECK_EQ(s.groupOf(4), 1);
  // Biggest group first: family 2 (ids 2, 5, 8, 11: 660 points) before family 1 (620), family 0 (580).
  CHECK(s.groupOrder() == std::vector<std::int32_t>({2, 1, 0}));
  s.setCurrent(11);
  CHECK_EQ(s.currentGroup(), 2);
  s.nameGroup(2, 2);  // demolition
  for (std::int32_t m : family(2)) CHECK_EQ(s.classOf(m), 2);
  CHECK_EQ(s.groupClass(2), 2);
  CHECK_EQ(s.unnamedPoints(2), 0);
  CHECK_EQ(s.undoStack().size(), 1u);
  CHECK(s.undoStack().back().kind == LabelCommand::Kind::AssignGroup);
  CHECK_EQ(s.undoText(), std::string("name group 2 → Demolition"));
  CHECK_EQ(*s.current(), 10);  // the biggest member of the next group (family 1)
  CHECK(s.undo());
  for (std::int32_t m : family(2)) CHECK_EQ(s.classOf(m), kUnassigned);
  CHECK_EQ(*s.current(), 11);
  CHECK(s.redo());
  CHECK_EQ(s.classOf(5), 2);
  CHECK_EQ(*s.current(), 10);
  // A group with one member named otherwise is mixed.
  s.assign(5, 0);
  CHECK_EQ(s.groupClass(2), kUnassigned);
  CHECK_THROWS_WITH(s.nameGroup(3, 1), "no group 3");
  CHECK_THROWS_WITH(s.nameGroup(1, 42), "class 42 is not in schema");
  // A tree built in a worker thread is handed over; one of other clusters is refused.
  ReviewSession w = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  w.setTree(ClusterTree::build(families()), 3);
  CHECK(w.groupOrder() == s.groupOrder());
  ClusterStatsTable fewer = families();
  fewer.clusters.pop_back();
  CHECK_THROWS_WITH(w.setTree(ClusterTree::build(fewer), 3), "the tree was not built on this session's clusters");
  // Open is UI state: not on the undo stack.
  const std::size_t before = s.undoStack().size();
  s.setGroupOpen(1, true);
  CHECK(s.isGroupOpen(1));
  CHECK_EQ(s.undoStack().size(), before);
}

TEST_CASE("group count from the data: the coarsest cut whose groups explain most of the variance") {
  const ClusterStatsTable t = families();
  const ClusterTree tree = ClusterTree::build(t);
  // The three families are far apart and tight: three groups keep almost nothing within them,
  // two would keep a whole family's distance to another.
  CHECK_EQ(tree.homogeneousGroups(), 3);
  CHECK_EQ(tree.homogeneousGroups(1.0), 1);    // everything may stay within: one group
  CHECK_EQ(tree.homogeneousGroups(0.0), 12);   // nothing may: every cluster apart
  CHECK(tree.homogeneousGroups(1e-4) > 3);     // stricter: the families themselves split
  // The session takes that count when asked to, and records it in the command (the journal
  // replays the same cut whatever the rule becomes).
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  s.buildTree(nullptr, kGroupsFromData);
  CHECK_EQ(s.groups().size(), 3u);
  s.setGroupCount(6);
  s.setGroupCount(kGroupsFromData);
  CHECK_EQ(s.groups().size(), 3u);
  CHECK_EQ(s.undoStack().back().groupCount, 3);
  CHECK_THROWS_WITH(s.buildTree(nullptr, -1), "the number of groups must be >= 1");
  CHECK_THROWS_WITH(s.setGroupCount(-2), "the number of groups must be >= 1");
}

TEST_CASE("the rest named at once: every unnamed cluster, one undoable command") {
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  s.buildTree(nullptr, 3);
  s.nameGroup(0, 1, false);  // the risen family: new building
  s.assign(4, 2);
  const std::size_t before = s.undoStack().size();
  s.nameUnnamed(0);  // the rest is unchanged
  CHECK_EQ(s.undoStack().size(), before + 1);
  CHECK(s.undoStack().back().kind == LabelCommand::Kind::AssignBatch);
  for (std::int32_t m : family(0)) CHECK_EQ(s.classOf(m), 1);  // named ones keep their class
  CHECK_EQ(s.classOf(4), 2);
  for (std::int32_t m : {1, 2, 5, 7, 8, 10, 11}) CHECK_EQ(s.classOf(m), 0);
  CHECK_EQ(s.progress().namedClusters, 12);
  s.nameUnnamed(0);  // nothing left unnamed: no command
  CHECK_EQ(s.undoStack().size(), before + 1);
  CHECK(s.undo());
  CHECK_EQ(s.classOf(7), kUnassigned);
  CHECK_EQ(s.classOf(4), 2);
  CHECK_EQ(s.progress().namedClusters, 5);
  CHECK_THROWS_WITH(s.nameUnnamed(42), "class 42 is not in schema");
}

TEST_CASE("merge and regroup: undoable, the partition restored exactly") {
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  s.buildTree(nullptr, 3);
  int told = 0;
  s.addListener([&](const ReviewChange& c) { told += c.has(ReviewChange::Groups); });
  s.mergeGroups(2, 0);
  REQUIRE(s.groups().size() == 2u);
  CHECK_EQ(s.group(0)->members.size(), 8u);
  CHECK_EQ(s.groupOf(11), 0);
  CHECK_EQ(s.undoText(), std::string("merge group 0 with group 2"));
  CHECK_EQ(told, 1);
  s.setGroupCount(6);
  CHECK_EQ(s.groups().size(), 6u);
  s.setGroupCount(1);
  CHECK_EQ(s.groups().size(), 1u);
  CHECK(s.undo());
  CHECK_EQ(s.groups().size(), 6u);
  CHECK(s.undo());
  CHECK_EQ(s.groups().size(), 2u);
  CHECK_EQ(s.groupOf(11), 0);
  CHECK(s.undo());
  CHECK_EQ(s.groups().size(), 3u);
  CHECK_EQ(s.groupOf(11), 2);
  CHECK(s.redo());
  CHECK_EQ(s.groupOf(11), 0);
  CHECK_THROWS_WITH(s.mergeGroups(0, 77), "no group 77");
}

TEST_CASE("split: k-means on the group's own points, reproducible from its record, undoable") {
  const TinyPair tp = tinyPair();
  ClusterStatsTable table = computeClusterStatistics(tp.pair, tp.clusters);
  REQUIRE(table.clusters.size() == 2u);
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), table);
  s.buildTree(nullptr, 2);
  CHECK_EQ(s.nextClusterId(), 2);
  const SplitRequest request{{0}, 2, 7, s.nextClusterId()};
  const ClusterSplit plan = planSplit(tp.pair, tp.clusters, request);
  const ClusterSplit again = planSplit(tp.pair, tp.clusters, request);
  CHECK(plan.toJson() == again.toJson());  // same seed, same points → same record
  REQUIRE(plan.parts() == 2);
  CHECK(plan.ids == std::vector<std::int32_t>({2, 3}));
  CHECK(plan.columns == std::vector<std::string>({"x", "y", "z", "dz", "new"}));
  // The parts are the roof and the ground: one sub-cluster rose 5 m, the other did not move.
  const ClusterStats& a = plan.stats[0];
  const ClusterStats& b = plan.stats[1];
  const ClusterStats& roof = a.meanHeightChange > b.meanHeightChange ? a : b;
  const ClusterStats& ground = a.meanHeightChange > b.meanHeightChange ? b : a;
  CHECK_NEAR(roof.meanHeightChange, 5.0, 0.1);
  CHECK_NEAR(ground.meanHeightChange, 0.0, 0.1);
  CHECK_EQ(std::size_t(roof.points), tp.roofPoints);
  CHECK_EQ(a.points + b.points, s.cluster(0)->points);
  // applySplits gives every point its sub-cluster, as the plan counted them.
  const std::vector<std::int32_t> refined = applySplits(tp.pair, tp.clusters, {plan});
  std::int64_t inRoof = 0, inOne = 0;
  for (std::int32_t id : refined) {
    CHECK(id != 0);
    inRoof += id == roof.id;
    inOne += id == 1;
  }
  CHECK_EQ(inRoof, roof.points);
  CHECK_EQ(inOne, s.cluster(1)->points);

  s.setCurrent(0);
  s.split(plan);
  CHECK(s.cluster(0) == nullptr);  // retired
  REQUIRE(s.cluster(2) != nullptr);
  CHECK_EQ(s.clusters().clusters.size(), 3u);
  CHECK_EQ(*s.current(), 2);
  CHECK_EQ(s.groupOf(2), 2);  // each part a group of its own
  CHECK_EQ(s.groupOf(3), 3);
  CHECK_EQ(s.splits().size(), 1u);
  CHECK(s.refinedClusterIds(tp.pair, tp.clusters) == refined);
  CHECK_EQ(s.nextClusterId(), 4);
  CHECK_EQ(s.undoText(), std::string("split cluster 0 into 2"));
  s.assign(roof.id, 1);
  CHECK_EQ(s.progress().clusters, 3);
  CHECK_THROWS_WITH(s.split(plan), "cluster 0 is not in the cluster table");
  // Undo the naming, then the split: cluster 0 is back in its group.
  CHECK(s.undo());
  CHECK(s.undo());
  CHECK(s.cluster(0) != nullptr);
  CHECK(s.cluster(2) == nullptr);
  CHECK_EQ(s.groups().size(), 2u);
  CHECK_EQ(*s.current(), 0);
  CHECK(s.splits().empty());
  CHECK(s.refinedClusterIds(tp.pair, tp.clusters) == tp.clusters);
  CHECK(s.redo());
  CHECK(s.cluster(3) != nullptr);
  CHECK(s.refinedClusterIds(tp.pair, tp.clusters) == refined);
  // Another seed may give other centroids but the same kind of parts; bad requests are refused.
  CHECK_THROWS_WITH(planSplit(tp.pair, tp.clusters, {{0}, 1, 7, 4}), "split: at least 2 parts");
  CHECK_THROWS_WITH(planSplit(tp.pair, std::vector<std::int32_t>(3, 0), {{0}, 2, 7, 4}), "split: 3 cluster ids for 1600 points");
}

TEST_CASE("suggestions: a rule prior, then the nearest named clusters; accepting is one command") {
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families());
  s.buildTree(nullptr, 3);
  // Before anything is named: the rules (no features here: height change and newness only).
  const Suggestion up = s.suggestion(0);
  CHECK(up.source == Suggestion::Source::Rules);
  CHECK_EQ(up.classCode, 1);  // new building: +8 m, nothing below before
  CHECK_EQ(s.suggestion(1).classCode, 0);  // unchanged
  CHECK(s.suggestion(1).confidence > up.confidence);
  // The analyst says the risen clusters are new vegetation: their neighbours follow.
  s.assign(0, 3);
  s.assign(3, 3);
  const Suggestion now = s.suggestion(6);
  CHECK(now.source == Suggestion::Source::NamedClusters);
  CHECK_EQ(now.classCode, 3);
  CHECK_EQ(s.groupSuggestion(0).classCode, 3);
  // The lowered family keeps its rule until named; naming one lowered cluster changes it.
  CHECK_EQ(s.suggestion(2).classCode, 2);  // demolition (−8 m)
  s.assign(5, 5);
  CHECK_EQ(s.suggestion(2).classCode, 5);
  // Accept: one command, undoable.
  const std::size_t before = s.undoStack().size();
  s.acceptGroupSuggestion(2, false);
  CHECK_EQ(s.undoStack().size(), before + 1);
  CHECK(s.undoStack().back().kind == LabelCommand::Kind::AcceptSuggestion);
  for (std::int32_t m : family(2)) CHECK_EQ(s.classOf(m), 5);
  CHECK(s.undo());
  CHECK_EQ(s.classOf(2), kUnassigned);
  CHECK_EQ(s.classOf(5), 5);
  // Enter on a closed group: its suggestion, and on to the next group.
  s.setCurrent(9);
  s.acceptCurrentSuggestionAndAdvance();
  for (std::int32_t m : family(0)) CHECK_EQ(s.classOf(m), 3);
  CHECK(s.currentGroup() != 0);
}

TEST_CASE("suggestions: a cluster mostly where epoch 1 never surveyed is suggested Unchanged") {
  const ClusterStatsTable table = families();
  const Suggester suggester(table, ClassSchema::urb3dcd());
  ClusterStats risen = table.clusters[0];  // +8 m, nothing below before: a new building
  REQUIRE(suggester.rule(risen).classCode == 1);
  risen.shareOutsideEpoch1 = 0.8;  // ... but epoch 1 has no point within 5 m of most of it
  const Suggestion s = suggester.rule(risen);
  CHECK_EQ(s.classCode, 0);
  CHECK(s.confidence < suggester.rule(table.clusters[1]).confidence);  // a weak prior
}

TEST_CASE("every suggestion accepted at once: each unnamed cluster its own class, one command, journaled") {
  const std::string path = freshPath("accept-all.session.json");
  std::map<std::int32_t, int> suggested;
  {
    ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), families(), path);
    s.buildTree(nullptr, 3);
    s.assign(0, 3);  // the risen family is new vegetation, the lowered one missing vegetation
    s.assign(5, 5);
    s.assign(1, 0);
    std::set<int> classes;
    for (const ClusterStats& c : s.clusters().clusters)
      if (s.classOf(c.id) == kUnassigned) classes.insert(suggested[c.id] = s.suggestion(c.id).classCode);
    CHECK(classes.size() >= 2);  // per-cluster classes, not one class for all
    // Only the confident ones: none reaches 1.01, nothing happens.
    const std::size_t before = s.undoStack().size();
    CHECK_EQ(s.acceptAllSuggestions(1.01), 0u);
    CHECK_EQ(s.undoStack().size(), before);
    CHECK_EQ(s.acceptAllSuggestions(), suggested.size());
    CHECK_EQ(s.undoStack().size(), before + 1);
    CHECK(s.undoStack().back().kind == LabelCommand::Kind::AcceptSuggestions);
    for (const auto& [id, code] : suggested) CHECK_EQ(s.classOf(id), code);
    CHECK_EQ(s.classOf(0), 3);  // named ones keep their class
    CHECK_EQ(s.progress().namedClusters, 12);
    CHECK_EQ(s.undoText(), "accept the suggestions for " + std::to_string(suggested.size()) + " clusters");
    CHECK(s.undo());
    for (const auto& [id, code] : suggested) CHECK_EQ(s.classOf(id), kUnassigned);
    CHECK(s.redo());
    CHECK_EQ(s.acceptAllSuggestions(), 0u);  // nothing left unnamed
  }
  // The command survives a resume and still undoes.
  ReviewSession r = ReviewSession::load(path);
  for (const auto& [id, code] : suggested) CHECK_EQ(r.classOf(id), code);
  CHECK(r.undoStack().back().afters.size() == suggested.size());
  CHECK(r.undo());
  for (const auto& [id, code] : suggested) CHECK_EQ(r.classOf(id), kUnassigned);
  CHECK_EQ(r.classOf(5), 5);
  // A journal entry whose classes do not match its clusters is refused, naming the field.
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  bool edited = false;
  for (const char* key : {"undo", "redo"})
    if (j["history"][key].is_array())
      for (auto& c : j["history"][key])
        if (c.value("action", std::string()) == "accept_suggestions") {
          c["classes"].erase(0);
          edited = true;
        }
  REQUIRE(edited);
  const std::string bad = freshPath("accept-all-bad.session.json");
  std::ofstream(bad) << j.dump();
  CHECK_THROWS_WITH(ReviewSession::load(bad), "classes: expected one class code per cluster");
}

TEST_CASE("review orders: biggest, most unexplained, least confident") {
  ClusterStatsTable t = families();
  for (ClusterStats& c : t.clusters) c.meanMargin = c.id == 4 ? 0.01 : 1.0 + c.id;
  ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), t);
  CHECK_EQ(s.reviewOrder().front(), 11);
  s.setReviewOrder(ReviewOrder::LeastConfidentFirst);
  CHECK_EQ(s.reviewOrder().front(), 4);   // lowest margin
  CHECK_EQ(s.reviewOrder()[1], 0);
  s.assign(4, 0);
  CHECK_EQ(s.reviewOrder().front(), 0);   // named clusters go last
  s.buildTree(nullptr, 3);
  s.setReviewOrder(ReviewOrder::MostUnexplainedFirst);
  CHECK(s.groupOrder() == std::vector<std::int32_t>({2, 0, 1}));  // family 1 lost cluster 4's 140 points
  s.nameGroup(2, 2, false);
  CHECK_EQ(s.groupOrder().back(), 2);
}

TEST_CASE("session file: the tree, groups, split and merge journal round-trip; version 1 still loads") {
  const TinyPair tp = tinyPair();
  const std::string path = freshPath("c2f.session.json");
  {
    ReviewSession s = ReviewSession::create(inputs(), ClassSchema::urb3dcd(), computeClusterStatistics(tp.pair, tp.clusters), path);
    s.buildTree(nullptr, 2);
    s.nameGroup(1, 0, false);
    s.split(planSplit(tp.pair, tp.clusters, {{0}, 3, 11, s.nextClusterId()}));
    s.mergeGroups(2, 3);
    s.setGroupOpen(2, true);
    s.setReviewOrder(ReviewOrder::MostUnexplainedFirst);
  }
  ReviewSession r = ReviewSession::load(path);
  CHECK(r.hasTree());
  CHECK_EQ(r.undoStack().size(), 3u);
  CHECK_EQ(r.clusters().clusters.size(), 4u);  // 1 and the three parts of 0
  CHECK_EQ(r.groups().size(), 3u);
  CHECK_EQ(r.groupOf(3), 2);
  CHECK(r.isGroupOpen(2));
  CHECK(r.reviewOrderKind() == ReviewOrder::MostUnexplainedFirst);
  CHECK_EQ(r.classOf(1), 0);
  const std::vector<std::int32_t> refined = r.refinedClusterIds(tp.pair, tp.clusters);
  CHECK_EQ(std::count(refined.begin(), refined.end(), 0), 0);
  CHECK(r.toJson() == nlohmann::json::parse(std::ifstream(path)));
  // The journal undoes after a resume: merge, split, naming.
  CHECK(r.undo());
  CHECK_EQ(r.groups().size(), 4u);
  CHECK(r.undo());
  CHECK(r.cluster(0) != nullptr);
  CHECK_EQ(r.clusters().clusters.size(), 2u);
  CHECK(r.redo());
  CHECK_EQ(r.clusters().clusters.size(), 4u);

  // As a mapping file (apply-mapping), a session with splits in force is refused, not half-applied.
  const std::string copy = freshPath("c2f-copy.session.json");
  fs::copy_file(path, copy);
  CHECK_THROWS_WITH(readChangeMapping(copy), "c2f-copy.session.json: the session splits clusters into sub-clusters");
  {
    ReviewSession undone = ReviewSession::load(copy);  // its undo stack: the naming, the split
    CHECK(undone.undo());
    CHECK_EQ(readChangeMapping(copy).classOf(1), 0);
  }

  // A version-1 file (the studio's first sessions): no tree, one group per cluster.
  nlohmann::json v1 = nlohmann::json::parse(std::ifstream(path));
  v1["version"] = 1;
  for (const char* key : {"tree", "groups"}) v1.erase(key);
  v1["review"] = {{"cursor", 1}};
  nlohmann::json assign = nlohmann::json::object();
  assign["action"] = "assign";
  assign["clusters"] = nlohmann::json::array({1});
  assign["before"] = nlohmann::json::array({nullptr});
  assign["class"] = 0;
  assign["cursor_before"] = assign["cursor_after"] = 1;
  v1["history"] = nlohmann::json::object();
  v1["history"]["undo"] = nlohmann::json::array({assign});
  v1["history"]["redo"] = nlohmann::json::array();
  const std::string old = freshPath("v1.session.json");
  std::ofstream(old) << v1.dump();
  ReviewSession o = ReviewSession::load(old);
  CHECK(!o.hasTree());
  CHECK_EQ(o.groups().size(), 2u);
  CHECK_EQ(o.classOf(1), 0);
  CHECK(o.undo());
  CHECK_EQ(o.classOf(1), kUnassigned);

  // A damaged split record names the file and the field.
  nlohmann::json bad = nlohmann::json::parse(std::ifstream(path));
  bad["history"]["undo"][1]["split"]["scale"] = {1, 0, 1, 1, 1};
  const std::string badPath = freshPath("bad.session.json");
  std::ofstream(badPath) << bad.dump();
  CHECK_THROWS_WITH(ReviewSession::load(badPath), "bad.session.json: history.undo[1].split.scale: expected positive scales");
  nlohmann::json twice = nlohmann::json::parse(std::ifstream(path));
  twice["groups"][0].push_back(twice["groups"][1][0]);
  std::ofstream(badPath) << twice.dump();
  CHECK_THROWS_WITH(ReviewSession::load(badPath), "bad.session.json: groups: cluster");
  // A hand-edited journal whose partition is wrong still leaves every cluster in one group on undo.
  nlohmann::json odd = nlohmann::json::parse(std::ifstream(path));
  odd["history"]["undo"][1]["groups_before"] = nlohmann::json::array({nlohmann::json::array({1})});
  std::ofstream(badPath) << odd.dump();
  ReviewSession e = ReviewSession::load(badPath);
  CHECK(e.undo());
  std::size_t members = 0;
  for (const ReviewGroup& g : e.groups()) members += g.members.size();
  CHECK_EQ(members, e.clusters().clusters.size());
}
