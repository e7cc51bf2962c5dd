// Differential test of our LAZ codec against laz-perf's decoder (npm laz-perf, the WASM build of
// hobuinc/laz-perf, through tests/io/js/read_laz.mjs --list). Seeded LAS files of every point
// format we write (tests/io/laz_generator.h) are compressed by our writer; laz-perf and our reader
// must both give back every field of every point, byte for byte. Every LAZ file in ../shared is
// decoded by both, and its records re-encoded by us decode in laz-perf to the same records.
// Files on grids finer than float32 offsets hold (int32 extremes at scale 1, scales 1e-7 to
// 1.8e-9) go through a cloud (readCloud + writeCloud, and `dc3dcd convert` both ways) and must
// still decode in laz-perf to their records.
// (No npm build of laz-perf can encode: versions 0.0.5-0.0.7 bind only LASZip and ChunkDecoder,
// so the other direction, laz-perf's encoder against our decoder, is covered by the files other
// writers made: ../shared's, decoded by both.)
//
// CI runs DC3DCD_LAZ_DIFF_FILES=200 files (the default) from DC3DCD_LAZ_DIFF_SEED=1. A long
// campaign: DC3DCD_LAZ_DIFF_FILES=100000 DC3DCD_LAZ_DIFF_SEED=1000000 nice -n 19 e2e_laz_differential.
// DC3DCD_LAZ_DIFF_KEEP=DIR keeps the generated LAZ files there (seeds for fuzz_laz).
// Without node or node_modules the cases are skipped (CTest's skip status), unless CI=true.
#include <cstdlib>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "../cli/cli_runner.h"
#include "common/log.h"
#include "copc_reader.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "laz_generator.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;

namespace {

std::uint64_t envNumber(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

// The record field a byte offset belongs to (for a difference's message).
std::string fieldAt(int pf, int offset) {
  const bool v14 = pf >= 6;
  const int base = las::layoutOf(pf).size;
  if (offset < 12) return std::string(1, char('X' + offset / 4));
  if (offset < 14) return "intensity";
  if (offset >= base) return "extra byte " + std::to_string(offset - base);
  if (v14) {
    static const std::map<int, std::string> f = {{14, "returns"}, {15, "flags/channel"}, {16, "classification"},
                                                 {17, "user data"}, {18, "scan angle"}, {19, "scan angle"},
                                                 {20, "point source"}, {21, "point source"}};
    if (offset < 22) return f.at(offset);
    if (offset < 30) return "GPS time";
    return offset < 36 ? "RGB" : "NIR";
  }
  static const std::map<int, std::string> f = {{14, "returns/flags"}, {15, "classification"}, {16, "scan angle"},
                                               {17, "user data"}, {18, "point source"}, {19, "point source"}};
  if (offset < 20) return f.at(offset);
  if (pf == 1 || pf == 3) return offset < 28 ? "GPS time" : "RGB";
  return "RGB";
}

// Compares two record sets; records the first difference; returns the number of differing points.
std::size_t differences(const std::string& what, int pf, int length, const std::vector<std::uint8_t>& want,
                        const std::vector<std::uint8_t>& got) {
  if (want.size() != got.size()) {
    test::recordFailure(__FILE__, __LINE__, what + ": " + std::to_string(got.size()) + " record bytes, expected " +
                                                std::to_string(want.size()));
    return std::max<std::size_t>(1, want.size() / std::size_t(std::max(1, length)));
  }
  std::size_t points = 0;
  for (std::size_t i = 0; i * std::size_t(length) < want.size(); ++i) {
    const std::size_t at = i * std::size_t(length);
    if (std::memcmp(want.data() + at, got.data() + at, std::size_t(length)) == 0) continue;
    if (points++ == 0) {
      int b = 0;
      while (want[at + std::size_t(b)] == got[at + std::size_t(b)]) ++b;
      test::recordFailure(__FILE__, __LINE__, what + ": point " + std::to_string(i) + " differs first in " +
                                                  fieldAt(pf, b) + " (byte " + std::to_string(b) + ")");
    }
  }
  return points;
}

// laz-perf's records of each (file, out) pair, decoded by one node process.
std::vector<nlohmann::json> lazperfBatch(const std::vector<std::pair<std::string, std::string>>& jobs) {
  const std::string list = test::tempDir() + "/lazperf.list";
  {
    std::ofstream l(list);
    for (const auto& [file, out] : jobs) l << file << '\t' << out << '\n';
  }
  int rc = 0;
  const std::string text = test::commandOutput("node '" + test::copcJsDir() + "/read_laz.mjs' --list '" + list + "'", rc);
  if (rc != 0) test::recordFailure(__FILE__, __LINE__, "laz-perf failed: " + text.substr(0, 2000));
  std::vector<nlohmann::json> results;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line))
    if (!line.empty()) results.push_back(nlohmann::json::parse(line));
  REQUIRE(results.size() == jobs.size());
  return results;
}

struct Tally {
  std::size_t files = 0, points = 0, differing = 0;
  std::map<int, std::size_t> byFormat;
};

// Seeds [first, first + count): each file compressed by us, decoded by us and by laz-perf.
void runGenerated(std::uint64_t first, std::uint64_t count, std::size_t maxPoints, Tally& t) {
  const std::string dir = test::tempDir() + "/laz-diff";
  std::filesystem::create_directories(dir);
  const std::uint64_t batch = 500;
  for (std::uint64_t b0 = first; b0 < first + count; b0 += batch) {
    const std::uint64_t b1 = std::min(first + count, b0 + batch);
    std::vector<GeneratedLas> gens;
    std::vector<std::pair<std::string, std::string>> jobs;
    for (std::uint64_t seed = b0; seed < b1; ++seed) {
      GeneratedLas g = generateLas(seed, maxPoints);
      const std::string file = dir + "/gen-" + std::to_string(seed) + ".laz";
      lastest::writeBytes(file, lasFileOf(g, true));
      const std::string what = "seed " + std::to_string(seed) + " (PF" + std::to_string(g.pointFormat) + ", " +
                               std::to_string(g.points) + " points, " + std::to_string(g.extraBytes) +
                               " extra bytes, chunks of " + std::to_string(g.chunkSize) + ")";
      t.differing += differences(what + ", our decoder", g.pointFormat, g.recordLength, g.records, lazRecords(file));
      jobs.push_back({file, file + ".records"});
      gens.push_back(std::move(g));
    }
    const std::vector<nlohmann::json> res = lazperfBatch(jobs);
    for (std::size_t i = 0; i < gens.size(); ++i) {
      const GeneratedLas& g = gens[i];
      const std::string what = "seed " + std::to_string(g.seed) + " (PF" + std::to_string(g.pointFormat) + ", " +
                               std::to_string(g.points) + " points, " + std::to_string(g.extraBytes) +
                               " extra bytes, chunks of " + std::to_string(g.chunkSize) + "), laz-perf";
      if (res[i].contains("error")) {
        test::recordFailure(__FILE__, __LINE__, what + " refused it: " + res[i]["error"].get<std::string>());
        ++t.differing;
      } else {
        t.differing += differences(what, g.pointFormat, g.recordLength, g.records, lastest::readBytes(jobs[i].second));
      }
      ++t.files;
      t.points += g.points;
      ++t.byFormat[g.pointFormat];
      if (const char* keep = std::getenv("DC3DCD_LAZ_DIFF_KEEP"))  // e.g. seeds for fuzz_laz
        std::filesystem::copy_file(jobs[i].first, std::string(keep) + "/" + std::filesystem::path(jobs[i].first).filename().string(),
                                   std::filesystem::copy_options::overwrite_existing);
      std::filesystem::remove(jobs[i].first);
      std::filesystem::remove(jobs[i].second);
    }
  }
}

std::string summary(const Tally& t) {
  std::string s = std::to_string(t.files) + " files, " + std::to_string(t.points) + " points, " +
                  std::to_string(t.differing) + " differing points; by point format:";
  for (const auto& [pf, n] : t.byFormat) s += " PF" + std::to_string(pf) + " " + std::to_string(n);
  return s;
}

}  // namespace

TEST_CASE("LAZ differential: generated files, compressed by us, decode in laz-perf and in our reader to every field") {
  if (!test::haveLazperf()) return;
  setLogLevel(LogLevel::Error);
  const std::uint64_t files = envNumber("DC3DCD_LAZ_DIFF_FILES", 200);
  const std::uint64_t seed = envNumber("DC3DCD_LAZ_DIFF_SEED", 1);
  const std::size_t maxPoints = std::size_t(envNumber("DC3DCD_LAZ_DIFF_POINTS", 3000));
  Tally t;
  runGenerated(seed, files, maxPoints, t);
  std::printf("laz differential (seeds %llu..%llu): %s\n", (unsigned long long)seed,
              (unsigned long long)(seed + files - 1), summary(t).c_str());
  CHECK_EQ(t.differing, std::size_t(0));
  CHECK_EQ(t.files, std::size_t(files));
  CHECK(t.byFormat.size() == 7 || files < 50);  // every format we write, in any run of some size
}

TEST_CASE("LAZ differential: every LAZ file in ../shared, decoded by both; its records re-encoded by us decode in laz-perf") {
  if (!test::haveLazperf()) return;
  setLogLevel(LogLevel::Error);
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::sharedDir() + "/data"))
    if (e.is_regular_file() && e.path().extension() == ".laz" &&
        e.path().string().find("/fuzz/") == std::string::npos)  // the fuzz inputs are corrupt on purpose
      files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 10);
  std::vector<std::pair<std::string, std::string>> jobs;
  std::vector<GeneratedLas> again;
  for (const std::string& f : files) {
    jobs.push_back({f, test::tempDir() + "/" + std::filesystem::path(f).filename().string() + ".records"});
    // The same records through our writer (same point format, length and scale).
    const CloudInfo info = inspectLas(f);
    GeneratedLas g;
    g.pointFormat = info.pointFormat;
    g.recordLength = info.pointRecordLength;
    g.records = lazRecords(f);
    g.points = g.records.size() / std::size_t(std::max(1, g.recordLength));
    g.extraBytes = g.recordLength - las::layoutOf(g.pointFormat).size;
    const std::string copy = test::tempDir() + "/ours-" + std::filesystem::path(f).filename().string();
    lastest::writeBytes(copy, lasFileOf(g, true));
    jobs.push_back({copy, copy + ".records"});
    again.push_back(std::move(g));
  }
  const std::vector<nlohmann::json> res = lazperfBatch(jobs);
  std::size_t points = 0, differing = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const GeneratedLas& g = again[i];
    REQUIRE(!res[2 * i].contains("error"));
    differing += differences(files[i] + ": laz-perf vs ours", g.pointFormat, g.recordLength,
                             lastest::readBytes(jobs[2 * i].second), g.records);
    REQUIRE(!res[2 * i + 1].contains("error"));
    differing += differences(files[i] + " re-encoded by us, laz-perf", g.pointFormat, g.recordLength, g.records,
                             lastest::readBytes(jobs[2 * i + 1].second));
    points += g.points;
  }
  std::printf("laz differential, ../shared: %zu files, %zu points, %zu differing points\n", files.size(), points,
              differing);
  CHECK_EQ(differing, std::size_t(0));
}

TEST_CASE("LAZ differential: fine grids through a cloud and through dc3dcd convert, decoded by laz-perf, keep every record") {
  if (!test::haveLazperf()) return;
  setLogLevel(LogLevel::Error);
  const std::string dir = test::tempDir() + "/laz-fine";
  std::filesystem::create_directories(dir);
  struct Case {
    GeneratedLas g;
    std::string what, source, viaCloud, converted, convertedBack;
  };
  std::vector<Case> cases;
  std::vector<std::pair<std::string, std::string>> jobs;
  for (const FineGrid& grid : kFineGrids)
    for (int pf : {0, 1, 2, 3, 6, 7, 8}) {
      Case c;
      c.g = fineGridLas(pf, grid, std::uint64_t(100 + pf), 3000);
      c.what = std::string(grid.name) + ", PF" + std::to_string(pf) + ", " + std::to_string(c.g.points) + " points";
      const std::string base = dir + "/" + std::to_string(cases.size());
      c.source = base + ".laz", c.viaCloud = base + "-cloud.laz", c.converted = base + "-convert.las",
      c.convertedBack = base + "-convert-back.laz";
      lastest::writeBytes(c.source, lasFileOf(c.g, true));
      writeCloud(readCloud(c.source), c.viaCloud);
      const test::CliResult to = test::runCli("--quiet convert '" + c.source + "' '" + c.converted + "'");
      const test::CliResult back = test::runCli("--quiet convert '" + c.converted + "' '" + c.convertedBack + "'");
      if (to.code != 0 || back.code != 0) test::recordFailure(__FILE__, __LINE__, c.what + ": convert failed: " + to.err + back.err);
      REQUIRE(to.code == 0 && back.code == 0);
      for (const std::string* f : {&c.source, &c.viaCloud, &c.convertedBack}) jobs.push_back({*f, *f + ".records"});
      cases.push_back(std::move(c));
    }
  const std::vector<nlohmann::json> res = lazperfBatch(jobs);
  std::size_t points = 0, differing = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const GeneratedLas& g = c.g;
    const char* labels[] = {"source", "readCloud + writeCloud", "convert to LAS and back"};
    for (int j = 0; j < 3; ++j) {
      REQUIRE(!res[3 * k + std::size_t(j)].contains("error"));
      differing += differences(c.what + ", " + labels[j] + ", laz-perf", g.pointFormat, g.recordLength, g.records,
                               lastest::readBytes(jobs[3 * k + std::size_t(j)].second));
    }
    // The check: `dc3dcd convert X.laz X.las` against laz-perf's decode of X.laz.
    differing += differences(c.what + ", convert X.laz X.las against laz-perf", g.pointFormat, g.recordLength,
                             lastest::readBytes(jobs[3 * k].second), lasRecords(c.converted));
    points += g.points;
  }
  std::printf("laz differential, fine grids: %zu files, %zu points, %zu differing points\n", cases.size(), points, differing);
  CHECK_EQ(differing, std::size_t(0));
  CHECK_EQ(cases.size(), std::size_t(28));
}
