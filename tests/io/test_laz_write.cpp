// LAZ writing: a cloud written as .laz decodes to exactly the records the same cloud gets as
// .las (point formats 0-3 point10 v2, 6-8 layered point14 v3, extra bytes), through readLas and
// straight through the chunk decoder; chunks of 50,000 points with a chunk table.
#include "common/log.h"
#include "common/rng.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "laz_generator.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;

namespace {

std::string tmp(const std::string& name) { return test::tempDir() + "/" + name; }

// Writes `c` as LAS and LAZ; the LAZ records must equal the LAS ones byte for byte, and readLas
// of both must give the same cloud.
void checkRoundTrip(const PointCloud& c, const std::string& name, int line) {
  const std::string las = tmp(name + ".las"), laz = tmp(name + ".laz");
  writeLas(c, las);
  writeCloud(c, laz);
  const CloudInfo info = inspectLas(laz);
  if (info.format != FileFormat::Laz) test::recordFailure(__FILE__, line, name + ": not written as LAZ");
  const auto a = lasRecords(las), b = lazRecords(laz);
  if (a != b) {
    std::size_t i = 0;
    while (i < std::min(a.size(), b.size()) && a[i] == b[i]) ++i;
    test::recordFailure(__FILE__, line, name + ": LAZ records differ from LAS records at byte " +
                                            std::to_string(i) + " of " + std::to_string(a.size()));
    return;
  }
  const PointCloud x = readLas(las), y = readLas(laz);
  lastest::checkSameCloud(x, y, 0.0, name);
  CHECK_EQ(y.header().pointFormat, x.header().pointFormat);
}
#define CHECK_ROUND_TRIP(cloud, name) checkRoundTrip(cloud, name, __LINE__)

}  // namespace

TEST_CASE("LAZ write: every file of the LAZ test set and TTP_2019 round-trips record for record") {
  setLogLevel(LogLevel::Error);
  int k = 0;
  for (const LazFile& f : lazFiles()) CHECK_ROUND_TRIP(readLas(f.laz), "set" + std::to_string(k++));
  CHECK_ROUND_TRIP(readLas(ttpLaz()), "ttp");
}

TEST_CASE("LAZ write: scanner channels switching, RGB and NIR (PF7, PF8) in layered chunks") {
  setLogLevel(LogLevel::Error);
  const PointCloud copc = readLas(lazDir() + "pdal__lone-star.copc.laz");  // PF6
  std::vector<std::uint32_t> keep(120000);  // three chunks keep the test short
  for (std::uint32_t i = 0; i < keep.size(); ++i) keep[i] = i;
  PointCloud c = copc.subset(keep);
  Rng rng(7);
  std::uint8_t* chan = c.attribute(attr::ScannerChannel).data<std::uint8_t>();
  for (std::size_t i = 0; i < c.size(); ++i)
    chan[i] = std::uint8_t(uniform01(rng) < 0.9 ? (i / 1000) % 4 : uniformIndex(rng, 4));
  CHECK_ROUND_TRIP(c, "channels-pf6");
  auto* r = c.add<std::uint16_t>(attr::Red);
  auto* g = c.add<std::uint16_t>(attr::Green);
  auto* b = c.add<std::uint16_t>(attr::Blue);
  for (std::size_t i = 0; i < c.size(); ++i) {
    r[i] = std::uint16_t(uniformIndex(rng, 65536));
    g[i] = std::uint16_t(i % 7 ? r[i] : uniformIndex(rng, 256));
    b[i] = std::uint16_t(r[i] / 2);
  }
  CHECK_ROUND_TRIP(c, "channels-pf7");
  auto* nir = c.add<std::uint16_t>(attr::Nir);
  for (std::size_t i = 0; i < c.size(); ++i) nir[i] = std::uint16_t(i % 3 ? uniformIndex(rng, 65536) : 0);
  CHECK_ROUND_TRIP(c, "channels-pf8");
}

TEST_CASE("LAZ write: 50,000-point chunks listed in the chunk table; 0 and 1 points") {
  setLogLevel(LogLevel::Error);
  const PointCloud c = readLas(ttpLaz());
  writeCloud(c, tmp("chunks.laz"));
  las::InputFile file(tmp("chunks.laz"));
  las::Header h = las::readHeader(tmp("chunks.laz"), file, true);
  const laz::ChunkPlan plan = laz::planChunks(tmp("chunks.laz"), file, h);
  CHECK(!plan.sequential);
  CHECK_EQ(plan.chunks.size(), std::size_t((c.size() + 49999) / 50000));
  CHECK_EQ(plan.chunks.front().points, std::uint64_t(50000));
  CHECK_EQ(plan.vlr.chunkSize, std::uint32_t(50000));
  CHECK_ROUND_TRIP(c.subset({}), "empty");
  CHECK_ROUND_TRIP(c.subset({5}), "one");
  CHECK_ROUND_TRIP(c.subset({5, 9}), "two");
}

// Layered (v3) GPS time: a time that jumps away (a new sequence) and comes back to a sequence's
// last time. v3 has no "unchanged" code; the encoder coded one anyway after the switch: with the
// sequence's last difference 0 it encoded symbol -1 (a write past the model: a crash in
// ChunkWriter), otherwise symbol 511, which v3 decoders (ours, LASzip, laz-perf) read as "new
// sequence". Found by e2e_laz_differential (generated PF6-8 files with GPS-time jumps and repeats).
TEST_CASE("LAZ write: layered GPS time back to a sequence's last value after a jump") {
  setLogLevel(LogLevel::Error);
  for (const int pf : {6, 7, 8, 1, 3}) {
    PointCloud c = readLas(lazDir() + "pdal__lone-star.copc.laz").subset({0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
    if (pf != 6) {
      WriteOptions w;
      w.lasPointFormat = pf;
      writeCloud(c, tmp("gps-base.las"), w);
      c = readLas(tmp("gps-base.las"));
    }
    double* t = c.attribute(attr::GpsTime).data<double>();
    const double times[] = {100.0, 1e9, 100.0,             // zero last difference: jump, back
                            200.0, 200.5, 4e9, 200.5, 201.0, // a difference, jump, back to the last
                            201.0, 201.0};
    for (std::size_t i = 0; i < c.size(); ++i) t[i] = times[i];
    CHECK_ROUND_TRIP(c, "gps-back-pf" + std::to_string(pf));
  }
}

// Read into a cloud (float32 offsets from a double origin) and written again, X/Y/Z come back on
// the same integer grid only while float32 can hold it: the generated files of the differential
// test with their coordinates brought to a 2 km box at 1 mm keep every byte of every record
// through readLas + writeCloud (.laz); int32 extremes at scale 1 cannot, and the reader says so.
TEST_CASE("LAZ write: readLas + writeCloud keep every record where float32 holds the grid, and warn where not") {
  setLogLevel(LogLevel::Warning);
  std::vector<std::string> warnings;
  setLogSink([&](LogLevel level, const std::string& m) {
    if (level == LogLevel::Warning) warnings.push_back(m);
  });
  int converted = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    GeneratedLas g = generateLas(seed, 400);
    if (g.points == 0 || g.extraBytes) continue;  // undocumented extra bytes are read as raw channels
    for (int d = 0; d < 3; ++d) g.scale[d] = 0.001, g.offset[d] = 500000.0;
    for (std::size_t i = 0; i < g.points; ++i)
      for (int d = 0; d < 3; ++d) {
        std::uint8_t* p = g.records.data() + i * std::size_t(g.recordLength) + 4 * d;
        std::int32_t v;
        std::memcpy(&v, p, 4);
        v = std::int32_t(std::uint32_t(v) % 2000000u) - 1000000;  // within +-1 km
        std::memcpy(p, &v, 4);
      }
    const std::string in = tmp("grid-" + std::to_string(seed) + ".laz"), out = tmp("grid-out-" + std::to_string(seed) + ".laz");
    lastest::writeBytes(in, lasFileOf(g, true));
    warnings.clear();
    writeCloud(readLas(in), out);
    for (const std::string& w : warnings) CHECK(w.find("float32") == std::string::npos);
    const auto back = lazRecords(out);
    if (back != g.records) {
      std::size_t i = 0;
      while (i < back.size() && i < g.records.size() && back[i] == g.records[i]) ++i;
      test::recordFailure(__FILE__, __LINE__, "seed " + std::to_string(seed) + " (PF" + std::to_string(g.pointFormat) +
                                                  "): record byte " + std::to_string(i % std::size_t(g.recordLength)) +
                                                  " of point " + std::to_string(i / std::size_t(g.recordLength)) + " changed");
    }
    ++converted;
  }
  CHECK(converted >= 10);
  // int32 extremes at scale 1, offset 0: float32 spacing 256 at 2^31 from the origin.
  GeneratedLas g = generateLas(3, 10);
  g.pointFormat = 6, g.recordLength = 30, g.extraBytes = 0, g.points = 3;
  g.records.assign(90, 0);
  for (int d = 0; d < 3; ++d) g.scale[d] = 1.0, g.offset[d] = 0.0;
  const std::int32_t xs[] = {INT32_MIN + 5, 0, INT32_MAX - 7};
  for (int i = 0; i < 3; ++i)
    for (int d = 0; d < 3; ++d) std::memcpy(&g.records[std::size_t(30 * i + 4 * d)], &xs[i], 4);
  lastest::writeBytes(tmp("extremes.laz"), lasFileOf(g, true));
  warnings.clear();
  readLas(tmp("extremes.laz"));
  bool warned = false;
  for (const std::string& w : warnings) warned = warned || w.find("float32") != std::string::npos;
  CHECK(warned);
  setLogSink(nullptr);
}
