#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "testing.h"

namespace dc3dcd::test {

namespace {
int g_failures = 0;
std::string g_tmp;
}  // namespace

std::vector<Case>& registry() {
  static std::vector<Case> cases;
  return cases;
}

void recordFailure(const char* file, int line, const std::string& what) {
  ++g_failures;
  std::fprintf(stderr, "  FAILED %s:%d: %s\n", file, line, what.c_str());
}

namespace {
// The build folder holding this executable: the nearest parent with a CMakeCache.txt.
std::string buildFolderOfExecutable() {
  std::error_code ec;
  auto dir = std::filesystem::read_symlink("/proc/self/exe", ec).parent_path();
  for (; !ec && !dir.empty() && dir != dir.root_path(); dir = dir.parent_path())
    if (std::filesystem::exists(dir / "CMakeCache.txt")) return dir.string();
  std::fprintf(stderr, "cannot find the build folder (no CMakeCache.txt above /proc/self/exe)\n");
  std::exit(2);
}

// A value of the build's CMakeCache.txt, e.g. "DC3DCD_SHARED_DIR" ("" when absent).
std::string cacheValue(const std::string& key) {
  std::ifstream in(binaryDir() + "/CMakeCache.txt");
  for (std::string line; std::getline(in, line);) {
    const auto colon = line.find(':'), eq = line.find('=');
    if (colon != std::string::npos && eq != std::string::npos && colon < eq && line.compare(0, colon, key) == 0 &&
        colon == key.size())
      return line.substr(eq + 1);
  }
  return "";
}

std::string fromEnvOr(const char* name, std::string (*fallback)()) {
  if (const char* env = std::getenv(name); env && *env) return env;
  return fallback();
}
}  // namespace

std::string binaryDir() { return fromEnvOr("DC3DCD_BINARY_DIR", buildFolderOfExecutable); }
std::string sourceDir() {
  return fromEnvOr("DC3DCD_SOURCE_DIR", [] { return cacheValue("CMAKE_HOME_DIRECTORY"); });
}
std::string sharedDir() {
  return fromEnvOr("DC3DCD_SHARED_DIR", [] { return cacheValue("DC3DCD_SHARED_DIR"); });
}

std::string tempDir() {
  if (g_tmp.empty()) {
    auto base = std::filesystem::temp_directory_path();
    for (int i = 0;; ++i) {
      auto p = base / ("dc3dcd-test-" + std::to_string(::getpid()) + "-" + std::to_string(i));
      if (std::filesystem::create_directories(p)) {
        g_tmp = p.string();
        break;
      }
    }
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(g_tmp, ec);
    });
  }
  return g_tmp;
}

}  // namespace dc3dcd::test

namespace {
int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--list | --case NAME | NAME-SUBSTRING]\n", argv0);
  return 2;
}
}  // namespace

namespace dc3dcd::test {
void skipCase(const std::string& why) {
  const char* ci = std::getenv("CI");
  if (ci && std::string(ci) == "true") {
    recordFailure("?", 0, "skipped under CI=true (nothing may pass vacuously there): " + why);
    throw RequireFailed{};
  }
  throw SkipCase{why};
}
}  // namespace dc3dcd::test

int main(int argc, char** argv) {
  using namespace dc3dcd::test;
  const std::string arg = argc > 1 ? argv[1] : "";
  if (arg == "--list" && argc == 2) {
    for (const auto& c : registry()) std::printf("%s\n", c.name);
    return 0;
  }
  const bool exact = arg == "--case";
  if ((exact && argc != 3) || (!exact && (argc > 2 || arg.rfind("--", 0) == 0))) return usage(argv[0]);
  const std::string filter = exact ? argv[2] : arg;
  int passed = 0, failed = 0, skipped = 0;
  for (const auto& c : registry()) {
    const std::string name = c.name;
    if (exact ? name != filter : name.find(filter) == std::string::npos) continue;
    const int before = g_failures;
    try {
      c.body();
    } catch (const RequireFailed&) {
    } catch (const SkipCase& s) {
      if (g_failures == before) {
        std::fprintf(stderr, "[skip] %s: %s\n", c.name, s.why.c_str());
        ++skipped;
        continue;
      }
    } catch (const std::exception& e) {
      recordFailure("?", 0, std::string("unexpected exception: ") + e.what());
    }
    const bool ok = g_failures == before;
    std::fprintf(stderr, "%s %s\n", ok ? "[ ok ]" : "[FAIL]", c.name);
    (ok ? passed : failed)++;
  }
  if (passed + failed + skipped == 0)
    std::fprintf(stderr, "no test case %s \"%s\" (--list shows them)\n", exact ? "named" : "matching", filter.c_str());
  std::printf("%d passed, %d failed%s\n", passed, failed, skipped ? (", " + std::to_string(skipped) + " skipped").c_str() : "");
  if (failed) return 1;
  if (skipped) return 77;  // CTest: SKIP_RETURN_CODE
  return passed > 0 ? 0 : 1;
}
