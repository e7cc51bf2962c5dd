// Our LAS files as an independent reader sees them: copc.js (PDAL authors, npm "copc") via
// tests/io/js/read_las.mjs. Install once with `npm ci --prefix tests/io/js`. Without node or
// node_modules the case is skipped (CTest's skip status), unless CI=true, where it fails.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "testing.h"

namespace dc3dcd::test {

inline const std::string& copcJsDir() {
  static const std::string dir = sourceDir() + "/tests/io/js";
  return dir;
}

inline bool onCi() {
  const char* ci = std::getenv("CI");
  return ci && std::string(ci) == "true";
}

// True when node and the installed package are there; otherwise the case is skipped (a failure on
// CI: SKIP). Callers keep their `if (!haveCopc()) return;`.
inline bool haveCopc() {
  const bool modules = std::filesystem::exists(copcJsDir() + "/node_modules/copc/package.json");
  const bool node = std::system("node --version > /dev/null 2>&1") == 0;
  if (modules && node) return true;
  SKIP(!node ? "node not found" : "tests/io/js/node_modules missing (run: npm ci --prefix tests/io/js)");
}

// True when laz-perf is installed beside copc (tests/io/js/node_modules); otherwise as haveCopc.
inline bool haveLazperf() {
  if (!haveCopc()) return false;
  if (std::filesystem::exists(copcJsDir() + "/node_modules/laz-perf/package.json")) return true;
  SKIP("laz-perf missing from tests/io/js/node_modules (run: npm ci --prefix tests/io/js)");
}

// The standard output of a shell command, and its exit status in `rc`.
inline std::string commandOutput(const std::string& cmd, int& rc) {
  std::FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[65536];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, got);
  rc = pclose(p);
  return out;
}

// Header, VLRs, extra-bytes descriptors and the first `points` points of `file` as copc.js reads them.
inline nlohmann::json copcView(const std::string& file, int points) {
  int rc = 0;
  const std::string out =
      commandOutput("node '" + copcJsDir() + "/read_las.mjs' '" + file + "' " + std::to_string(points), rc);
  if (rc != 0) recordFailure(__FILE__, __LINE__, "node failed on " + file + ": " + out);
  REQUIRE(rc == 0);
  return nlohmann::json::parse(out);
}

}  // namespace dc3dcd::test
