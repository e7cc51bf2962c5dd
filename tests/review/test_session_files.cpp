// Session policy, Qt-free (review/session_files.h): where a session's inputs are found, the
// cluster-id fix-up, the checks of a resume, and which session file a pair and clusters get.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/error.h"
#include "review/session_files.h"
#include "review/work_folder.h"
#include "cluster_tables.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

struct Folder {
  fs::path path;
  Folder() {
    path = fs::temp_directory_path() / ("dc3dcd-sessionfiles-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
    ::unsetenv("DC3DCD_WORK_DIR");  // the default work folder: beside epoch 2
  }
  ~Folder() { fs::remove_all(path); }
  std::string file(const std::string& name, const std::string& text = "x") const {
    const std::string p = (path / name).string();
    std::ofstream(p) << text;
    return p;
  }
};

}  // namespace

TEST_CASE("cluster ids: negatives and the uint16 no-data value are no cluster") {
  std::vector<std::int32_t> ids{0, -5, 65535, 7, 65534, -1};
  normaliseClusterIds(ids);
  CHECK(ids == (std::vector<std::int32_t>{0, -1, -1, 7, 65534, -1}));
}

TEST_CASE("session inputs: as written when they exist, else beside the session file") {
  Folder f;
  fs::create_directories(f.path / "moved");
  const std::string e1 = f.file("moved/e1.las"), e2 = f.file("moved/e2.las"), ids = f.file("moved/ids.txt");
  const std::string session = (f.path / "moved" / "s.session.json").string();
  ReviewSession s = ReviewSession::create({"e1.las", "e2.las", "ids.txt", "cluster_id", "", "model.dc3dcd"},
                                          ClassSchema::urb3dcd(), reviewtest::tableOfRows({{0, 3}}), session);
  const ReviewInputs in = locatedInputs(s);
  CHECK(fs::equivalent(in.epoch1, e1));
  CHECK(fs::equivalent(in.epoch2, e2));
  CHECK(fs::equivalent(in.clusters, ids));
  CHECK(in.model == "model.dc3dcd");  // found nowhere: left as written (the reader's error names it)
  CHECK(isSessionFile(session));
  CHECK(!isSessionFile(ids));
  CHECK(!isSessionFile((f.path / "none.json").string()));
}

TEST_CASE("resume: the ids must be the clusters the session was made on") {
  Folder f;
  ReviewSession s = ReviewSession::create({"/d/e1.las", "/d/e2.las", "/d/ids.txt", "cluster_id"}, ClassSchema::urb3dcd(),
                                          reviewtest::tableOfRows({{0, 2}, {3, 1}}));
  CHECK(resumedClusterIds(s, {0, 3, 0, 65535}, 4) == (std::vector<std::int32_t>{0, 3, 0, -1}));
  CHECK_THROWS_WITH(resumedClusterIds(s, {0, 3, 0}, 4), "/d/ids.txt: 3 cluster ids for 4 epoch-2 points");
  // A re-run clustering: other sizes.
  CHECK_THROWS_WITH(resumedClusterIds(s, {0, 3, 3, -1}, 4), "(clustered again?)");
  CHECK_THROWS_WITH(resumedClusterIds(s, {0, 4, 0, -1}, 4), "(clustered again?)");
}

TEST_CASE("which session file: explicit, the default for the same clusters, else one per clusters file") {
  Folder f;
  const std::string e1 = f.file("e1.las"), e2 = f.file("e2.las"), a = f.file("km.txt"), b = f.file("dc3dcd.txt");
  const std::string def = ReviewSession::defaultPath(e2);
  // Nothing yet: the default, nothing loaded.
  SessionChoice c = chooseSession("", e2, a);
  CHECK(c.path == def);
  CHECK(!c.existing);
  ReviewSession::create({e1, e2, a, "cluster_id"}, ClassSchema::urb3dcd(), reviewtest::tableOfRows({{0, 1}}), def);
  // The same clusters (said another way): the default, loaded.
  c = chooseSession("", e2, (f.path / "." / "km.txt").string());
  CHECK(c.path == def);
  CHECK(c.existing.has_value());
  // Other clusters: a file of their own, the default's work left alone.
  c = chooseSession("", e2, b);
  CHECK(c.path == (f.path / "e2.dc3dcd.session.json").string());
  CHECK(!c.existing);
  // Explicit: that file, loaded when it exists; a damaged one is an error, never overwritten.
  const std::string bad = f.file("bad.session.json", "{\"format\": \"dc3dcd-session\"");
  CHECK_THROWS_WITH(chooseSession(bad, e2, a), "bad.session.json");
  CHECK(fs::file_size(bad) > 0);
  c = chooseSession((f.path / "new.session.json").string(), e2, a);
  CHECK(!c.existing);
}
