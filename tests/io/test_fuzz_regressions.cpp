// Replays the inputs the fuzzers found (tests/fuzz/regressions/fuzz_<reader>/, plus a few made by
// hand) through the ordinary readers: each must read or fail with one dc3dcd::Error naming the
// file; a crash, a hang or any other exception fails this test (and names the input).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/error.h"
#include "io/cloud_io.h"
#include "testing.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> inputsOf(const std::string& target) {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(dc3dcd::test::sourceDir()) / "tests/fuzz/regressions" / target;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// Reads every input of `target` as a file named *`extension`, as the fuzzer does.
void replay(const std::string& target, const std::vector<std::string>& extensions) {
  const std::vector<fs::path> inputs = inputsOf(target);
  REQUIRE(!inputs.empty());
  for (const fs::path& input : inputs) {
    for (const std::string& ext : extensions) {
      const std::string path = dc3dcd::test::tempDir() + "/" + input.filename().string() + ext;
      fs::copy_file(input, path, fs::copy_options::overwrite_existing);
      for (const bool header : {false, true}) {
        try {
          if (header)
            inspectCloud(path);
          else
            readCloud(path);
        } catch (const Error& e) {
          // A clean refusal: one line naming the file.
          const std::string what = e.what();
          if (what.rfind(path, 0) != 0 || what.find('\n') != std::string::npos)
            dc3dcd::test::recordFailure(__FILE__, __LINE__, input.string() + ": error does not name the file in one line: " + what);
        } catch (const std::exception& e) {
          dc3dcd::test::recordFailure(__FILE__, __LINE__, input.string() + " (" + ext + "): " + e.what());
        }
      }
    }
  }
}

}  // namespace

TEST_CASE("LAS inputs found by fuzz_las") { replay("fuzz_las", {".las", ".laz"}); }
TEST_CASE("LAZ inputs found by fuzz_laz") { replay("fuzz_laz", {".laz", ".las"}); }
TEST_CASE("PLY inputs found by fuzz_ply") { replay("fuzz_ply", {".ply"}); }
TEST_CASE("text inputs found by fuzz_xyz") { replay("fuzz_xyz", {".xyz"}); }
