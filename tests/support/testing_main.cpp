#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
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

std::string sharedDir() {
  if (const char* env = std::getenv("DC3DCD_SHARED_DIR")) return env;
  return DC3DCD_SHARED_DIR;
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

int main(int argc, char** argv) {
  using namespace dc3dcd::test;
  const std::string filter = argc > 1 ? argv[1] : "";
  int passed = 0, failed = 0;
  for (const auto& c : registry()) {
    if (!filter.empty() && std::string(c.name).find(filter) == std::string::npos) continue;
    const int before = g_failures;
    try {
      c.body();
    } catch (const RequireFailed&) {
    } catch (const std::exception& e) {
      recordFailure("?", 0, std::string("unexpected exception: ") + e.what());
    }
    const bool ok = g_failures == before;
    std::fprintf(stderr, "%s %s\n", ok ? "[ ok ]" : "[FAIL]", c.name);
    (ok ? passed : failed)++;
  }
  std::printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 && passed > 0 ? 0 : 1;
}
