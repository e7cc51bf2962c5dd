// Our LAZ reader and writer against an independent decoder: laz-perf's WASM build (npm
// "laz-perf", pulled in by copc) through tests/io/js/read_laz.mjs. Every LAZ file we have, and
// files we write (point formats 0-3 and 6-8, extra bytes, scanner channels switching), must decode
// in laz-perf to exactly the records we decode. Without node or node_modules the cases print
// skipped (CTest's skip status), unless CI=true, where they fail.
#include <nlohmann/json.hpp>

#include "common/log.h"
#include "common/rng.h"
#include "copc_reader.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;

namespace {

// laz-perf's records of `file` (and its summary line).
std::vector<std::uint8_t> lazperfRecords(const std::string& file, nlohmann::json& summary) {
  const std::string out = test::tempDir() + "/lazperf.records";
  std::remove(out.c_str());
  int rc = 0;
  const std::string text =
      test::commandOutput("node '" + test::copcJsDir() + "/read_laz.mjs' '" + file + "' '" + out + "'", rc);
  if (rc != 0) test::recordFailure(__FILE__, __LINE__, "laz-perf failed on " + file + ": " + text);
  REQUIRE(rc == 0);
  summary = nlohmann::json::parse(text);
  return lastest::readBytes(out);
}

void checkSameAsLazperf(const std::string& file, int line) {
  nlohmann::json s;
  const auto theirs = lazperfRecords(file, s);
  const auto ours = lazRecords(file);
  const CloudInfo info = inspectLas(file);
  if (s["count"].get<std::uint64_t>() != info.pointCount || s["pointFormat"].get<int>() != info.pointFormat ||
      s["pointLength"].get<int>() != info.pointRecordLength)
    test::recordFailure(__FILE__, line, file + ": laz-perf sees " + s.dump() + ", the header says " +
                                            std::to_string(info.pointCount) + " points of format " +
                                            std::to_string(info.pointFormat));
  if (ours != theirs) {
    std::size_t i = 0;
    while (i < std::min(ours.size(), theirs.size()) && ours[i] == theirs[i]) ++i;
    const std::size_t stride = std::size_t(std::max(1, info.pointRecordLength));
    test::recordFailure(__FILE__, line, file + ": our records differ from laz-perf's at point " +
                                            std::to_string(i / stride) + ", byte " + std::to_string(i % stride) +
                                            " (" + std::to_string(ours.size()) + " vs " +
                                            std::to_string(theirs.size()) + " bytes)");
  }
}
#define CHECK_SAME_AS_LAZPERF(file) checkSameAsLazperf(file, __LINE__)

}  // namespace

TEST_CASE("laz-perf decodes every LAZ file we have to the records we decode") {
  if (!test::haveLazperf()) return;
  setLogLevel(LogLevel::Error);
  for (const LazFile& f : lazFiles()) CHECK_SAME_AS_LAZPERF(f.laz);
  CHECK_SAME_AS_LAZPERF(ttpLaz());
}

TEST_CASE("laz-perf decodes the LAZ we write: PF0-3 (point10 v2), PF6-8 (layered), extra bytes") {
  if (!test::haveLazperf()) return;
  setLogLevel(LogLevel::Error);
  int k = 0;
  for (const LazFile& f : lazFiles()) {
    if (inspectLas(f.laz).pointCount > 200000) continue;  // the big layered ones: a subset below
    const std::string out = test::tempDir() + "/ours" + std::to_string(k++) + ".laz";
    writeCloud(readLas(f.laz), out);
    CHECK_SAME_AS_LAZPERF(out);
  }
  // Layered chunks with scanner channels switching (LASzip's per-channel contexts), RGB, NIR.
  const PointCloud copc = readLas(lazDir() + "pdal__lone-star.copc.laz");
  std::vector<std::uint32_t> keep(120000);
  for (std::uint32_t i = 0; i < keep.size(); ++i) keep[i] = i;
  PointCloud c = copc.subset(keep);
  Rng rng(11);
  std::uint8_t* chan = c.attribute(attr::ScannerChannel).data<std::uint8_t>();
  for (std::size_t i = 0; i < c.size(); ++i)
    chan[i] = std::uint8_t(uniform01(rng) < 0.9 ? (i / 500) % 4 : uniformIndex(rng, 4));
  writeCloud(c, test::tempDir() + "/channels6.laz");
  CHECK_SAME_AS_LAZPERF(test::tempDir() + "/channels6.laz");
  auto* r = c.add<std::uint16_t>(attr::Red);
  auto* g = c.add<std::uint16_t>(attr::Green);
  auto* b = c.add<std::uint16_t>(attr::Blue);
  auto* nir = c.add<std::uint16_t>(attr::Nir);
  auto* extra = c.add<std::uint16_t>("extra_u16");
  for (std::size_t i = 0; i < c.size(); ++i) {
    r[i] = std::uint16_t(uniformIndex(rng, 65536));
    g[i] = std::uint16_t(i % 5 ? r[i] : uniformIndex(rng, 65536));
    b[i] = std::uint16_t(r[i] / 3);
    nir[i] = std::uint16_t(i % 3 ? uniformIndex(rng, 4096) : 7);
    extra[i] = std::uint16_t(i % 11);
  }
  writeCloud(c, test::tempDir() + "/channels8.laz");
  CHECK_EQ(inspectLas(test::tempDir() + "/channels8.laz").pointFormat, 8);
  CHECK_SAME_AS_LAZPERF(test::tempDir() + "/channels8.laz");
}
