// AtomicFile: an output appears whole under its name or not at all, and a failed write leaves
// what was there before untouched.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/error.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh folder of this test process holding `old.txt` = "old contents\n".
std::string folderWithOldFile(const std::string& name) {
  const std::string dir = dc3dcd::test::tempDir() + "/" + name;
  fs::create_directories(dir);
  writeTextFileAtomically(dir + "/old.txt", "old contents\n");
  return dir;
}

std::size_t entries(const std::string& dir) {
  return std::size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}
}  // namespace

TEST_CASE("commit replaces the file whole; before it the old contents stay under the name") {
  const std::string dir = folderWithOldFile("commit");
  AtomicFile f(dir + "/old.txt");
  f.stream() << "new contents\n";
  CHECK(f.temporaryPath() != f.path());
  CHECK(fs::exists(f.temporaryPath()));
  CHECK_EQ(slurp(dir + "/old.txt"), std::string("old contents\n"));
  f.commit();
  CHECK_EQ(slurp(dir + "/old.txt"), std::string("new contents\n"));
  CHECK(!fs::exists(f.temporaryPath()));
  CHECK_EQ(entries(dir), std::size_t(1));
}

TEST_CASE("an exception midway leaves the old file intact and no temporary behind") {
  const std::string dir = folderWithOldFile("throw");
  try {
    AtomicFile f(dir + "/old.txt");
    f.stream() << "half of the new";
    throw std::runtime_error("the writer failed midway");
  } catch (const std::runtime_error&) {
  }
  CHECK_EQ(slurp(dir + "/old.txt"), std::string("old contents\n"));
  CHECK_EQ(entries(dir), std::size_t(1));
}

TEST_CASE("a stream error at commit throws naming the file and keeps the old file") {
  const std::string dir = folderWithOldFile("badbit");
  {
    AtomicFile f(dir + "/old.txt");
    f.stream() << "new contents\n";
    f.stream().setstate(std::ios::badbit);  // what a full disk does to the stream
    CHECK_THROWS_WITH(f.commit(), dir + "/old.txt: write failed");
  }
  CHECK_EQ(slurp(dir + "/old.txt"), std::string("old contents\n"));
  CHECK_EQ(entries(dir), std::size_t(1));
}

TEST_CASE("a rename that fails (a folder in the way) throws naming the file, leaves nothing") {
  const std::string dir = folderWithOldFile("rename");
  fs::create_directories(dir + "/taken/inside");
  {
    AtomicFile f(dir + "/taken");
    f.stream() << "new contents\n";
    CHECK_THROWS_WITH(f.commit(), dir + "/taken: cannot rename temporary file into place");
  }
  CHECK(fs::is_directory(dir + "/taken/inside"));
  CHECK_EQ(entries(dir), std::size_t(2));
}

TEST_CASE("a folder that does not exist is refused at once, naming the file") {
  const std::string path = dc3dcd::test::tempDir() + "/no/such/folder/out.txt";
  CHECK_THROWS_WITH(AtomicFile{path}, path + ": cannot open for writing");
  CHECK_THROWS_WITH(writeTextFileAtomically(path, "x"), path + ": cannot open for writing");
}
