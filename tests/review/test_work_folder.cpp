// The studio's work folder for a pair: beside epoch 2 when writable, else a per-user folder keyed by
// epoch 2's absolute path (the same file always finds the same folder, two files of one name never
// share one), and $DC3DCD_WORK_DIR overrides the per-user root.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "review/review_session.h"
#include "review/work_folder.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("dc3dcd-workfolder-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path / "a");
    fs::create_directories(path / "b");
  }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST_CASE("a writable epoch-2 folder is the work folder") {
  TempDir t;
  ::unsetenv("DC3DCD_WORK_DIR");
  const std::string e2 = (t.path / "a" / "tile_2023.las").string();
  std::ofstream(e2) << "x";
  CHECK(fs::equivalent(workFolderFor(e2), t.path / "a"));
  CHECK(fs::path(ReviewSession::defaultPath(e2)) == fs::path(workFolderFor(e2)) / "tile_2023.session.json");
}

TEST_CASE("an unwritable one maps to a per-user folder keyed by the absolute path") {
  TempDir t;
  const std::string root = (t.path / "user").string();
  const std::string a = (t.path / "a" / "tile_2023.las").string(), b = (t.path / "b" / "tile_2023.las").string();
  const std::string fa = workFolderFor(a, false, root);
  CHECK(fs::path(fa).parent_path() == fs::path(root));
  CHECK(fs::path(fa).filename().string().rfind("tile_2023-", 0) == 0);
  CHECK(fs::path(fa).filename().string().size() == std::string("tile_2023-").size() + 16);
  // Same file, said another way: same folder. Same name elsewhere: another folder.
  const std::string dotted = (t.path / "b" / ".." / "a" / "tile_2023.las").string();
  CHECK(workFolderFor(dotted, false, root) == fa);
  CHECK(workFolderFor(b, false, root) != fa);
  // Writable: the folder of the file, whatever the root.
  CHECK(fs::path(workFolderFor(a, true, root)) == fs::weakly_canonical(t.path / "a"));
}

TEST_CASE("DC3DCD_WORK_DIR is the per-user root") {
  TempDir t;
  ::setenv("DC3DCD_WORK_DIR", (t.path / "mine").c_str(), 1);
  CHECK(perUserWorkRoot() == (t.path / "mine").string());
  ::unsetenv("DC3DCD_WORK_DIR");
  ::setenv("XDG_DATA_HOME", (t.path / "xdg").c_str(), 1);
  CHECK(perUserWorkRoot() == (t.path / "xdg" / "dc3dcd" / "work").string());
}

TEST_CASE("DC3DCD_WORK_DIR set: the keyed folder there, even beside writable data") {
  TempDir t;
  const std::string e2 = (t.path / "a" / "tile_2023.las").string();
  ::setenv("DC3DCD_WORK_DIR", (t.path / "mine").c_str(), 1);
  const std::string f = workFolderFor(e2);
  ::unsetenv("DC3DCD_WORK_DIR");
  CHECK(f == workFolderFor(e2, false, (t.path / "mine").string()));
  CHECK(fs::is_directory(f));
  CHECK(fs::equivalent(workFolderFor(e2), t.path / "a"));
}

TEST_CASE("an epoch 2 in a folder that does not exist falls back and the folder is made") {
  TempDir t;
  ::setenv("DC3DCD_WORK_DIR", (t.path / "mine").c_str(), 1);
  const std::string f = workFolderFor((t.path / "gone" / "e2.las").string());
  ::unsetenv("DC3DCD_WORK_DIR");
  CHECK(fs::path(f).parent_path() == t.path / "mine");
  CHECK(fs::is_directory(f));
}

TEST_CASE("numbered outputs take the first number no file of theirs uses") {
  TempDir t;
  const std::string stem = (t.path / "a" / "tile.refined").string();
  CHECK(firstFreeNumbered(stem, {".las", ".session.json"}) == stem + "-1");
  std::ofstream(stem + "-1.session.json") << "{}";  // a session alone takes its number
  CHECK(firstFreeNumbered(stem, {".las", ".session.json"}) == stem + "-2");
  std::ofstream(stem + "-2.las") << "x";
  std::ofstream(stem + "-4.las") << "x";
  CHECK(firstFreeNumbered(stem, {".las", ".session.json"}) == stem + "-3");
  CHECK(firstFreeNumbered(stem, {".txt"}) == stem + "-1");
}
