// The review session model driven with no widget: commands, undo/redo, review order, progress
// text, autosave after every action, resuming after a crash (a real kill -9 of a child process),
// and clear errors on bad session and mapping files.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include "common/error.h"
#include "review/review_session.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

// Clusters 0..n-1 with the given sizes.
ClusterStatsTable tableOf(const std::vector<std::int64_t>& sizes) {
  ClusterStatsTable t;
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    ClusterStats s;
    s.id = std::int32_t(k);
    s.points = sizes[k];
    s.planArea = double(sizes[k]) / 4;
    s.meanHeightChange = 0.5 * double(k);
    s.shareWithoutEpoch1 = 0.1;
    s.bounds.extend(Eigen::Vector3d(double(k), 0, 0));
    s.bounds.extend(Eigen::Vector3d(double(k) + 1, 1, 2));
    s.centroid = Eigen::Vector3d(double(k) + 0.5, 0.5, 1);
    t.clusters.push_back(s);
    t.points += sizes[k];
  }
  return t;
}

ReviewInputs someInputs() { return {"/data/e1.las", "/data/e2.las", "/data/km.las", "cluster_id"}; }

std::string freshPath(const std::string& name) {
  const std::string p = test::tempDir() + "/" + name;
  fs::remove(p);
  return p;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("review order: biggest cluster first, ties by smaller id; next and previous") {
  // sizes: 0:10 1:50 2:50 3:5 4:70
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}));
  CHECK(s.reviewOrder() == std::vector<std::int32_t>({4, 1, 2, 0, 3}));
  CHECK_EQ(*s.current(), 4);
  CHECK(!s.previous());
  CHECK(s.next());
  CHECK_EQ(*s.current(), 1);
  CHECK(s.next() && s.next() && s.next());
  CHECK_EQ(*s.current(), 3);
  CHECK(!s.next());  // stays on the last
  CHECK_EQ(*s.current(), 3);
  CHECK(s.previous());
  CHECK_EQ(*s.current(), 0);
  CHECK_EQ(s.currentPosition(), 3);
  s.setCurrent(2);
  CHECK_EQ(*s.current(), 2);
  CHECK_THROWS_WITH(s.setCurrent(99), "cluster 99 is not in the cluster table");
}

TEST_CASE("assign, unassign, undo and redo every action, with the cursor") {
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}));
  s.assignCurrentAndAdvance(1);  // cluster 4 → New building, cursor → 1
  CHECK_EQ(s.classOf(4), 1);
  CHECK_EQ(*s.current(), 1);
  s.assignCurrentAndAdvance(3);  // 1 → New vegetation, cursor → 2
  s.unassign(4);
  CHECK_EQ(s.classOf(4), kUnassigned);
  CHECK_EQ(s.undoStack().size(), std::size_t(3));
  CHECK_EQ(s.undoText(), std::string("unassign cluster 4"));

  CHECK(s.undo());  // the unassign
  CHECK_EQ(s.classOf(4), 1);
  CHECK(s.undo());  // 1 → New vegetation, cursor back on 1
  CHECK_EQ(s.classOf(1), kUnassigned);
  CHECK_EQ(*s.current(), 1);
  CHECK_EQ(s.redoText(), std::string("assign cluster 1 → New vegetation"));
  CHECK(s.redo());
  CHECK_EQ(s.classOf(1), 3);
  CHECK_EQ(*s.current(), 2);
  CHECK(s.undo() && s.undo());
  CHECK(s.mapping().empty());
  CHECK_EQ(*s.current(), 4);
  CHECK(!s.undo());
  CHECK_EQ(s.redoStack().size(), std::size_t(3));
  // A new action clears the redo stack.
  s.assign(0, 2);
  CHECK(!s.canRedo());
  CHECK(!s.redo());
  // No-ops are not recorded; bad codes and clusters are errors that change nothing.
  const std::size_t before = s.undoStack().size();
  s.assign(0, 2);
  s.unassign(3);
  CHECK_EQ(s.undoStack().size(), before);
  CHECK_THROWS_WITH(s.assign(0, 7), "class 7 is not in schema 'urb3dcd' (codes 0..6)");
  CHECK_THROWS_WITH(s.assign(42, 1), "cluster 42 is not in the cluster table");
  CHECK_EQ(s.classOf(0), 2);
  CHECK_EQ(s.undoStack().size(), before);
}

TEST_CASE("batch assign names a group as one undoable command") {
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}));
  s.assign(2, 6);
  s.assignBatch({0, 2, 3, 3}, 2);
  CHECK_EQ(s.classOf(0), 2);
  CHECK_EQ(s.classOf(2), 2);
  CHECK_EQ(s.classOf(3), 2);
  CHECK_EQ(s.undoText(), std::string("assign 3 clusters → Demolition"));
  CHECK(s.undo());
  CHECK_EQ(s.classOf(0), kUnassigned);
  CHECK_EQ(s.classOf(2), 6);  // its earlier class comes back
  CHECK_EQ(s.classOf(3), kUnassigned);
  s.assignBatch({0, 2}, kUnassigned);  // unassigns 2 only (0 has no class)
  CHECK_EQ(s.classOf(2), kUnassigned);
  CHECK(s.undoStack().back().clusters == std::vector<std::int32_t>({2}));
}

TEST_CASE("a schema edited in the dialog replaces the schema when it keeps the codes in use") {
  const std::string path = freshPath("schema.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({3, 2, 1}), path);
  s.assign(0, 1);
  s.assign(1, 5);
  s.undo();  // 5 is still in the redo stack
  ClassSchema edited = ClassSchema::urb3dcd();
  edited.names[1] = "Building";
  edited.colours[1] = "#00ff00";
  s.setSchema(edited);
  CHECK_EQ(ReviewSession::load(path).schema().names[1], std::string("Building"));
  CHECK_EQ(ReviewSession::load(path).schema().colour(1), std::string("#00ff00"));
  CHECK_THROWS_WITH(s.setSchema(ClassSchema::ahn()), "class 5 (Missing vegetation) is used by the undo history");
  CHECK_EQ(s.schema().names[1], std::string("Building"));
}

TEST_CASE("progress text counts clusters and points, rounded down") {
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}));
  CHECK_EQ(s.progressText(), std::string("0 / 5 clusters named, 0 % of points"));
  s.assign(4, 0);  // 70 of 185 points = 37.8 %
  CHECK_EQ(s.progressText(), std::string("1 / 5 clusters named, 37 % of points"));
  s.assignBatch({0, 1, 2}, 1);  // 180 / 185 = 97.3 %
  CHECK_EQ(s.progressText(), std::string("4 / 5 clusters named, 97 % of points"));
  s.assign(3, 1);
  CHECK_EQ(s.progressText(), std::string("5 / 5 clusters named, 100 % of points"));
  const ReviewProgress p = s.progress();
  CHECK_EQ(p.namedPoints, std::int64_t(185));
  // 50 clusters, 37 named: the issue's example line.
  std::vector<std::int64_t> sizes(50, 1);
  ReviewSession big = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf(sizes));
  std::vector<std::int32_t> ids;
  for (int k = 0; k < 37; ++k) ids.push_back(k);
  big.assignBatch(ids, 3);
  CHECK_EQ(big.progressText(), std::string("37 / 50 clusters named, 74 % of points"));
}

TEST_CASE("listeners are told what changed; removed listeners are not") {
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}));
  std::vector<ReviewChange> seen;
  const int token = s.addListener([&](const ReviewChange& c) { seen.push_back(c); });
  s.assignCurrentAndAdvance(1);
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].has(ReviewChange::Mapping) && seen[0].has(ReviewChange::Cursor) && seen[0].has(ReviewChange::History));
  CHECK(!seen[0].has(ReviewChange::Saved));  // no session file: nothing saved
  CHECK(seen[0].clusters == std::vector<std::int32_t>({4}));
  s.next();
  CHECK(seen.back().flags == ReviewChange::Cursor);
  s.setView({{"colour", "change_class"}});
  CHECK(seen.back().flags == ReviewChange::View);
  s.removeListener(token);
  s.undo();
  CHECK_EQ(seen.size(), std::size_t(3));
}

TEST_CASE("models are told before views; a listener that throws neither stops the others nor the action") {
  const std::string path = freshPath("listeners.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}), path);
  std::vector<std::string> order;
  s.addListener([&](const ReviewChange&) { order.push_back("view"); });  // registered first
  s.addListener([&](const ReviewChange&) {
    order.push_back("failing view");
    throw Error("the view broke");
  });
  s.addListener([&](const ReviewChange&) { order.push_back("model"); }, ReviewSession::ListenerRole::Model);
  s.assignCurrentAndAdvance(1);
  CHECK(order == (std::vector<std::string>{"model", "view", "failing view"}));
  CHECK(s.classOf(4) == 1);                               // the action happened
  CHECK(ReviewSession::load(path).classOf(4) == 1);       // and was saved
  CHECK(s.takeListenerError() == "an observer of the session failed: the view broke");
  CHECK(s.takeListenerError().empty());                   // taken once
  s.addListener([](const ReviewChange&) { throw 42; });
  s.next();
  CHECK(s.takeListenerError() == "2 observers of the session failed, the last: unknown error");
}

TEST_CASE("a session's model input is kept when set and absent from the file otherwise") {
  const std::string plain = freshPath("plain.session.json"), withModel = freshPath("model.session.json");
  ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50}), plain);
  ReviewInputs in = someInputs();
  in.model = "/runs/a/model.dc3dcd";
  ReviewSession::create(in, ClassSchema::urb3dcd(), tableOf({10, 50}), withModel);
  CHECK(ReviewSession::load(withModel).inputs().model == "/runs/a/model.dc3dcd");
  CHECK(ReviewSession::load(plain).inputs().model.empty());
  std::ifstream f(plain);
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(!j["inputs"].contains("model"));
}

TEST_CASE("autosave after every action; load resumes exactly") {
  const std::string path = freshPath("autosave.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({10, 50, 50, 5, 70}), path);
  REQUIRE(fs::exists(path));
  int saved = 0;
  s.addListener([&](const ReviewChange& c) { saved += c.has(ReviewChange::Saved); });
  // After each action, a new model loaded from the file sees exactly that action.
  s.assignCurrentAndAdvance(1);
  CHECK_EQ(ReviewSession::load(path).classOf(4), 1);
  CHECK_EQ(*ReviewSession::load(path).current(), 1);
  s.assignCurrentAndAdvance(4);
  s.undo();
  {
    ReviewSession back = ReviewSession::load(path);
    CHECK_EQ(back.classOf(1), kUnassigned);
    CHECK_EQ(back.redoStack().size(), std::size_t(1));
    CHECK_EQ(*back.current(), 1);
  }
  s.next();
  CHECK_EQ(*ReviewSession::load(path).current(), 2);
  s.setView({{"camera", {1, 2, 3}}, {"colour", "cluster_id"}});
  s.assignBatch({0, 3}, 5);
  CHECK_EQ(saved, 6);  // six actions, six saves

  ReviewSession back = ReviewSession::load(path);
  CHECK(back.mapping() == s.mapping());
  CHECK(back.current() == s.current());
  CHECK(back.reviewOrder() == s.reviewOrder());
  CHECK_EQ(back.undoStack().size(), s.undoStack().size());
  CHECK_EQ(back.redoStack().size(), s.redoStack().size());
  CHECK(back.view() == s.view());
  CHECK_EQ(back.inputs().epoch2, std::string("/data/e2.las"));
  CHECK_EQ(back.schema().name, std::string("urb3dcd"));
  CHECK_EQ(back.progressText(), s.progressText());
  CHECK(back.toJson() == s.toJson());
  // The resumed session keeps working and keeps saving to the same file: undo the batch there.
  CHECK(back.undo());
  CHECK_EQ(ReviewSession::load(path).classOf(0), kUnassigned);
  CHECK(back.undo());  // the first assign
  CHECK_EQ(ReviewSession::load(path).classOf(4), kUnassigned);
  // The clusters the session was made on, and others.
  back.checkSameClusters(tableOf({10, 50, 50, 5, 70}));
  CHECK_THROWS_WITH(back.checkSameClusters(tableOf({10, 50, 50, 5})), "made on 5 clusters, the clusters file has 4");
  CHECK_THROWS_WITH(back.checkSameClusters(tableOf({10, 50, 51, 5, 70})),
                    "autosave.session.json: cluster 2 had 50 points, the clusters file has cluster 2 with 51");
  // The clusters table travels in the session.
  CHECK_EQ(back.cluster(4)->points, std::int64_t(70));
  CHECK_NEAR(back.cluster(3)->meanHeightChange, 1.5, 1e-12);
  // create() never overwrites someone's work.
  CHECK_THROWS_WITH(ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({1}), path),
                    "a session already exists here");
  CHECK(ReviewSession::openOrCreate(path, someInputs(), ClassSchema::urb3dcd(), tableOf({1})).mapping() ==
        back.mapping());
}

TEST_CASE("kill -9 at any moment loses at most the action in flight") {
  const std::string path = freshPath("killed.session.json");
  std::vector<std::int64_t> sizes(400);
  for (std::size_t k = 0; k < sizes.size(); ++k) sizes[k] = std::int64_t(1000 - k);  // order = ids
  // Several children label cluster after cluster as fast as they can; each is killed at some
  // moment. Every time, the file must load and hold a prefix of the actions: clusters 0..m-1
  // named, cursor on m, undo stack of m commands.
  for (int round = 0; round < 4; ++round) {
    fs::remove(path);
    { ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf(sizes), path); }
    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      try {
        ReviewSession s = ReviewSession::load(path);
        for (;;) {
          s.assignCurrentAndAdvance(int(*s.current() % 7));
          if (*s.current() == 399) s = ReviewSession::load(path);  // keeps running until killed
        }
      } catch (...) {
      }
      _exit(3);  // never back into the test runner
    }
    // Read the file while the child writes it: every read sees a whole session (atomic rename).
    // Kill once it holds a few actions, a little later each round.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    std::size_t seen = 0;
    while (seen < std::size_t(1 + 5 * round) && std::chrono::steady_clock::now() < deadline) {
      try {
        seen = ReviewSession::load(path).undoStack().size();
      } catch (const std::exception& e) {
        test::recordFailure(__FILE__, __LINE__, std::string("a reader saw a broken session: ") + e.what());
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(7 * round));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    CHECK(WIFSIGNALED(status));
    ReviewSession back = ReviewSession::load(path);
    const std::size_t m = back.undoStack().size();
    std::printf("killed after %zu saved actions\n", m);
    CHECK(m > 0);
    CHECK_EQ(back.mapping().size(), m);
    for (std::size_t k = 0; k < m; ++k) CHECK_EQ(back.classOf(std::int32_t(k)), int(k % 7));
    CHECK_EQ(std::size_t(*back.current()), std::min<std::size_t>(m, 399));
    // Stale temporary files of the killed writer do not matter; the next save still works.
    back.assign(399, 6);
    CHECK_EQ(ReviewSession::load(path).classOf(399), 6);
  }
}

TEST_CASE("a half-written temporary file never replaces the last good session") {
  const std::string path = freshPath("good.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({3, 2, 1}), path);
  s.assign(0, 1);
  s.assign(1, 2);
  const std::string good = slurp(path);
  // What a writer killed mid-write leaves: a truncated temporary beside the session.
  { std::ofstream(path + ".tmp-12345") << good.substr(0, good.size() / 2); }
  ReviewSession back = ReviewSession::load(path);
  CHECK_EQ(back.classOf(0), 1);
  CHECK_EQ(back.classOf(1), 2);
  CHECK_EQ(slurp(path), good);
  // A save that cannot be written (folder gone) keeps the decision in memory and says so.
  const std::string dir = test::tempDir() + "/vanishing";
  fs::create_directories(dir);
  ReviewSession v = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({3, 2, 1}), dir + "/s.json");
  std::vector<ReviewChange> seen;
  v.addListener([&](const ReviewChange& c) { seen.push_back(c); });
  fs::remove_all(dir);
  v.assign(2, 4);
  CHECK_EQ(v.classOf(2), 4);
  REQUIRE(!seen.empty());
  CHECK(seen.back().has(ReviewChange::SaveFailed));
  CHECK(v.saveError().find(dir + "/s.json") != std::string::npos);
  fs::create_directories(dir);
  v.next();  // the next action writes everything again
  CHECK(v.saveError().empty());
  CHECK_EQ(ReviewSession::load(dir + "/s.json").classOf(2), 4);
}

TEST_CASE("bad session files: one clear error naming the file and the field") {
  const std::string path = freshPath("bad.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({3, 2, 1}), path);
  s.assign(0, 1);
  const nlohmann::json good = s.toJson();
  auto withFile = [&](const std::string& text) {
    const std::string p = freshPath("edited.session.json");
    std::ofstream(p) << text;
    return p;
  };
  auto edited = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    return withFile(j.dump());
  };
  const std::string text = good.dump();
  const std::string truncated = withFile(text.substr(0, text.size() - 40));
  CHECK_THROWS_WITH(ReviewSession::load(truncated), truncated + ": not valid JSON");
  CHECK_THROWS_WITH(ReviewSession::load(test::tempDir() + "/none.json"), "none.json: cannot open the session file");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["format"] = "x"; })), "format: expected \"dc3dcd-session\"");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["version"] = 9; })), "version: expected 1 to 2, found 9");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j.erase("mapping"); })), "mapping: missing");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["mapping"]["0"] = 9; })),
                    "mapping.\"0\": class 9 is not in schema 'urb3dcd'");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["mapping"]["x"] = 1; })), "mapping.\"x\": the key must be a cluster id");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["mapping"]["7"] = 1; })),
                    "mapping.\"7\": cluster 7 is not in the cluster table");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["review"]["cursor"] = 12; })),
                    "review.cursor: cluster 12 is not in the cluster table");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["history"]["undo"][0]["action"] = "paint"; })),
                    "history.undo[0].action: expected \"assign\"");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["history"]["undo"][0]["before"] = nlohmann::json::array(); })),
                    "history.undo[0].before: expected one class code");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["clusters"]["clusters"][1]["points"] = "many"; })),
                    "clusters.clusters[1].points: expected a positive integer");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["schema"]["classes"][0]["colour"] = "red"; })),
                    "classes[0].colour: expected \"#rrggbb\"");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["inputs"]["epoch1"] = 3; })), "inputs.epoch1: expected a path");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["inputs"]["registration"] = "lidar"; })),
                    "inputs.registration: expected vertical, icp or gicp, found 'lidar'");
  // Fields of another JSON type (fuzz_session: {"format": {...}}): one clean error, never a crash.
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["format"] = {{"for", 1}}; })),
                    "format: expected \"dc3dcd-session\"");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["history"]["undo"][0]["action"] = 7; })),
                    "history.undo[0].action: expected \"assign\"");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["clusters"]["has_features"] = "yes"; })),
                    "a field has an unexpected type");
  CHECK_THROWS_WITH(ReviewSession::load(edited([](auto& j) { j["clusters"]["options"]["cell_size_m"] = "1 m"; })),
                    "a field has an unexpected type");
  // The registration a session was reviewed with comes back; older files have none.
  const std::string registered = edited([](auto& j) { j["inputs"]["registration"] = "vertical"; });
  CHECK_EQ(ReviewSession::load(registered).inputs().registration, std::string("vertical"));
  CHECK_EQ(ReviewSession::load(edited([](auto& j) { j["inputs"].erase("registration"); })).inputs().registration,
           std::string(""));
  // Every message names the file.
  try {
    ReviewSession::load(edited([](auto& j) { j["mapping"]["0"] = -1; }));
    CHECK(false);
  } catch (const Error& e) {
    CHECK(std::string(e.what()).rfind(test::tempDir(), 0) == 0);
  }
}

TEST_CASE("mapping files: read, written, and their errors") {
  const std::string dir = test::tempDir();
  ChangeMapping m{ClassSchema::ahn(), {{3, 1}, {10, 0}, {2, 3}}};
  writeChangeMapping(dir + "/map.json", m);
  const ChangeMapping back = readChangeMapping(dir + "/map.json");
  CHECK_EQ(back.schema.name, std::string("ahn"));
  CHECK(back.classOfCluster == m.classOfCluster);
  CHECK_EQ(back.classOf(10), 0);
  CHECK_EQ(back.classOf(11), kUnassigned);
  CHECK(m.toJson()["schema"] == "ahn");  // an unchanged built-in is written by name
  // A session file is a mapping file.
  const std::string sp = freshPath("as-map.session.json");
  ReviewSession s = ReviewSession::create(someInputs(), ClassSchema::urb3dcd(), tableOf({3, 2, 1}), sp);
  s.assign(1, 5);
  const std::map<std::int32_t, int> expected{{1, 5}};
  CHECK(readChangeMapping(sp).classOfCluster == expected);
  // A custom schema is written whole and read back.
  ClassSchema custom = ClassSchema::fromJson(nlohmann::json::parse(
      R"({"name": "mine", "classes": [{"id": 0, "name": "same"}, {"id": 9, "name": "gone", "hotkey": "g", "las_code": 99}]})"));
  writeChangeMapping(dir + "/custom.json", {custom, {{0, 9}}});
  const ChangeMapping c = readChangeMapping(dir + "/custom.json");
  CHECK_EQ(c.schema.lasCode(1), 99);
  CHECK_EQ(c.schema.hotkey(1), 'g');
  CHECK_EQ(c.classOf(0), 9);

  auto file = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name) << text;
    return dir + "/" + name;
  };
  const std::string trunc = file("trunc.json", R"({"schema": "urb3dcd", "mapping": {"1": )");
  CHECK_THROWS_WITH(readChangeMapping(trunc), trunc + ": not valid JSON");
  CHECK_THROWS_WITH(readChangeMapping(file("nomap.json", R"({"schema": "urb3dcd"})")), "nomap.json: no \"mapping\"");
  CHECK_THROWS_WITH(readChangeMapping(file("badcode.json", R"({"schema": "ahn", "mapping": {"1": 5}})")),
                    "badcode.json: mapping.\"1\": class 5 is not in schema 'ahn' (codes 0..3)");
  CHECK_THROWS_WITH(readChangeMapping(file("badval.json", R"({"mapping": {"1": "building"}})")),
                    "mapping.\"1\": expected an integer class code");
  CHECK_THROWS_WITH(readChangeMapping(file("badkey.json", R"({"mapping": {"-2": 1}})")), "mapping.\"-2\": the key must be a cluster id");
  CHECK_THROWS_WITH(readChangeMapping(file("badschema.json", R"({"schema": "kitti", "mapping": {}})")),
                    "badschema.json: schema: 'kitti' is neither a built-in schema");
  CHECK_THROWS_WITH(readChangeMapping(file("arr.json", R"({"mapping": [1, 2]})")), "mapping: expected an object");
}

TEST_CASE("class schemas: presentation defaults, resources files equal the built-ins, errors") {
  const ClassSchema u = ClassSchema::urb3dcd();
  for (int c = 0; c < 7; ++c) CHECK_EQ(u.hotkey(c), char('0' + c));
  CHECK_EQ(u.indexOfHotkey('6'), 6);
  CHECK_EQ(u.indexOfHotkey('7'), -1);
  CHECK_EQ(u.lasCode(0), 1);
  CHECK_EQ(u.lasCode(1), 65);
  CHECK_EQ(u.lasCode(6), 70);
  CHECK_EQ(u.colour(1), std::string("#e41a1c"));
  CHECK_EQ(u.nameOf(6), std::string("Mobile objects"));
  for (const char* name : {"urb3dcd", "ahn"}) {
    const ClassSchema file = ClassSchema::fromJsonFile(dc3dcd::test::sourceDir() + "/resources/schemas/" + name + ".json");
    CHECK(file.toJson() == ClassSchema::builtin(name).toJson());
  }
  CHECK(ClassSchema::fromJson(u.toJson()).toJson() == u.toJson());
  auto bad = [](const std::string& cls) {
    return ClassSchema::fromJson(nlohmann::json::parse(R"({"classes": [{"id": 0, "name": "a"}, )" + cls + "]}"));
  };
  CHECK_THROWS_WITH(bad(R"({"id": 1, "name": "b", "hotkey": "0"})"), "classes[1].hotkey: '0' is used by another class");
  CHECK_THROWS_WITH(bad(R"({"id": 1, "name": "b", "hotkey": "ab"})"), "classes[1].hotkey: expected one printable character");
  CHECK_THROWS_WITH(bad(R"({"id": 1, "name": "b", "las_code": 300})"), "classes[1].las_code: expected an integer in 0..255");
  CHECK_THROWS_WITH(bad(R"({"id": 1, "name": "b", "las_code": 1})"), "classes[1].las_code: 1 is used by another class");
  CHECK_THROWS_WITH(bad(R"({"id": 1, "name": "b", "colour": "#12345g"})"), "classes[1].colour");
  CHECK_EQ(bad(R"({"id": 1, "name": "b", "color": "#123456", "hotkey": 5})").hotkey(1), '5');
}
