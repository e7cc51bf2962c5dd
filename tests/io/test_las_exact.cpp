// LAS/LAZ -> cloud -> LAS/LAZ keeps X, Y, Z exactly on grids finer than float32 offsets from the
// origin hold (int32 extremes at scale 1; scales 1e-7, 1e-8, 1.8e-9): the reader keeps the integer
// records beside the floats (SourceGrid) and the writers, at the same scale and offset, write a
// point from its record while its float is still that record's rounding. Moved points are
// written from their floats; subsets, reorders, appends and rebases keep the records aligned;
// normal files keep no records.
#include <cmath>

#include "cloud/epoch_pair.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "laz_generator.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;

namespace {

std::string tmp(const std::string& name) { return test::tempDir() + "/" + name; }

std::int32_t recordAt(const std::vector<std::uint8_t>& records, int recordLength, std::size_t i, int d) {
  std::int32_t v;
  std::memcpy(&v, records.data() + i * std::size_t(recordLength) + 4 * d, 4);
  return v;
}

// The first byte where two record sets differ, as "point P, byte B" (empty when equal).
std::string firstDifference(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b, int recordLength) {
  if (a == b) return {};
  if (a.size() != b.size()) return std::to_string(a.size()) + " bytes against " + std::to_string(b.size());
  std::size_t i = 0;
  while (a[i] == b[i]) ++i;
  return "point " + std::to_string(i / std::size_t(recordLength)) + ", byte " + std::to_string(i % std::size_t(recordLength));
}

std::vector<std::uint8_t> recordsOf(const std::string& path) {
  return formatFromExtension(path) == FileFormat::Laz ? lazRecords(path) : lasRecords(path);
}

// Warnings logged while `f` runs.
template <class F>
std::vector<std::string> warningsOf(F&& f) {
  std::vector<std::string> warnings;
  setLogLevel(LogLevel::Warning);
  setLogSink([&](LogLevel level, const std::string& m) {
    if (level == LogLevel::Warning) warnings.push_back(m);
  });
  f();
  setLogSink(nullptr);
  return warnings;
}

bool anyContains(const std::vector<std::string>& lines, const std::string& word) {
  for (const std::string& l : lines)
    if (l.find(word) != std::string::npos) return true;
  return false;
}

// `path` written from `cloud` (by its extension) has `expected` as records, the source header's
// scale, offset and bounds (bytes 131-226) and its point format.
void checkWritten(const PointCloud& cloud, const std::string& path, const std::vector<std::uint8_t>& expected,
                  const std::vector<std::uint8_t>& sourceFile, int recordLength, const std::string& what, int line) {
  writeCloud(cloud, path);
  const std::string diff = firstDifference(expected, recordsOf(path), recordLength);
  if (!diff.empty()) test::recordFailure(__FILE__, line, what + " -> " + path + ": records differ at " + diff);
  const std::vector<std::uint8_t> out = lastest::readBytes(path);
  if (!std::equal(sourceFile.begin() + 131, sourceFile.begin() + 227, out.begin() + 131))
    test::recordFailure(__FILE__, line, what + " -> " + path + ": scale, offset or bounds differ from the source's");
  if ((out[104] & 0x7f) != (sourceFile[104] & 0x7f))
    test::recordFailure(__FILE__, line, what + " -> " + path + ": point format " + std::to_string(out[104] & 0x7f));
}

}  // namespace

TEST_CASE("fine grids: readCloud + writeCloud give every record byte back, PF 0-3 and 6-8, LAS and LAZ both ways") {
  int files = 0;
  for (const FineGrid& grid : kFineGrids)
    for (int pf : {0, 1, 2, 3, 6, 7, 8}) {
      const GeneratedLas g = fineGridLas(pf, grid, std::uint64_t(pf + 1));
      for (bool compressed : {false, true}) {
        const std::string what = std::string(grid.name) + ", PF" + std::to_string(pf) + (compressed ? ", LAZ" : ", LAS");
        const std::string src = tmp("fine-" + std::to_string(files) + (compressed ? ".laz" : ".las"));
        const std::vector<std::uint8_t> file = lasFileOf(g, compressed);
        lastest::writeBytes(src, file);
        PointCloud c;
        const auto warnings = warningsOf([&] { c = readCloud(src); });
        CHECK(!c.sourceGrid().empty());
        if (!anyContains(warnings, "records are kept"))
          test::recordFailure(__FILE__, __LINE__, what + ": no float32 warning naming the kept records");
        for (const char* ext : {".las", ".laz"})
          checkWritten(c, tmp("fine-out-" + std::to_string(files) + ext), g.records, file, g.recordLength, what, __LINE__);
        ++files;
      }
    }
  CHECK_EQ(files, 56);
}

TEST_CASE("fine grids: a moved point is written from its float, the rest from their records") {
  const FineGrid& grid = kFineGrids[2];  // 1e-8
  const GeneratedLas g = fineGridLas(3, grid, 11);
  const std::string src = tmp("moved.laz");
  lastest::writeBytes(src, lasFileOf(g, true));
  setLogLevel(LogLevel::Error);
  PointCloud c = readCloud(src);
  // Point 5 moved 0.25 m in x; point 1 (at the int32 limit, 43 m from the origin: float steps of
  // 380 grid steps) one float step in y, the least a float can move.
  c.setPosition(5, c.position(5) + Eigen::Vector3d(0.25, 0, 0));
  float& y1 = c.positions()[3 * 1 + 1];
  y1 = std::nextafter(y1, -INFINITY);  // inwards: outwards it would leave int32
  const std::string out = tmp("moved-out.las");
  writeCloud(c, out);
  const std::vector<std::uint8_t> back = lasRecords(out);
  const auto fromFloat = [&](std::size_t i, int d) {
    return std::int64_t(std::llround((c.position(i)[d] - grid.offset) / grid.scale));
  };
  CHECK_EQ(std::int64_t(recordAt(back, g.recordLength, 5, 0)), fromFloat(5, 0));
  CHECK_EQ(std::int64_t(recordAt(back, g.recordLength, 1, 1)), fromFloat(1, 1));
  CHECK(recordAt(back, g.recordLength, 1, 1) != recordAt(g.records, g.recordLength, 1, 1));  // not its record
  std::size_t same = 0, coordinates = 0;
  for (std::size_t i = 0; i < g.points; ++i)
    for (int d = 0; d < 3; ++d) {
      if ((i == 5 && d == 0) || (i == 1 && d == 1)) continue;
      ++coordinates;
      same += recordAt(back, g.recordLength, i, d) == recordAt(g.records, g.recordLength, i, d);
    }
  CHECK_EQ(same, coordinates);
  // Unmoved, every float still rounds from its record; moved, not.
  CHECK(c.onSourceGrid(4, 0));
  CHECK(!c.onSourceGrid(5, 0));
  CHECK(c.onSourceGrid(5, 1));
  CHECK(!c.onSourceGrid(1, 1));
}

TEST_CASE("fine grids: subsets, reorders, shrinking, appending and rebasing keep the records aligned") {
  const FineGrid& grid = kFineGrids[0];  // int32 extremes
  const GeneratedLas g = fineGridLas(6, grid, 21);
  const std::string src = tmp("aligned.las");
  const std::vector<std::uint8_t> file = lasFileOf(g, false);
  lastest::writeBytes(src, file);
  setLogLevel(LogLevel::Error);
  const PointCloud c = readCloud(src);
  const std::size_t n = c.size(), len = std::size_t(g.recordLength);
  const auto recordsAt = [&](const std::vector<std::uint32_t>& idx) {
    std::vector<std::uint8_t> r;
    for (std::uint32_t i : idx) r.insert(r.end(), g.records.begin() + i * len, g.records.begin() + (i + 1) * len);
    return r;
  };
  // Reversed, with repeats (as subset and removeOutliers make them).
  std::vector<std::uint32_t> idx;
  for (std::size_t i = n; i-- > 0;) idx.push_back(std::uint32_t(i));
  idx.push_back(0);
  idx.push_back(3);
  const PointCloud sub = c.subset(idx);
  CHECK_EQ(sub.sourceGrid().xyz.size(), 3 * idx.size());
  writeCloud(sub, tmp("aligned-sub.laz"));
  CHECK_EQ(firstDifference(recordsAt(idx), lazRecords(tmp("aligned-sub.laz")), g.recordLength), std::string());

  PointCloud shrunk = c;
  shrunk.resize(n / 2);
  writeCloud(shrunk, tmp("aligned-half.las"));
  std::vector<std::uint32_t> half(n / 2);
  for (std::size_t i = 0; i < half.size(); ++i) half[i] = std::uint32_t(i);
  CHECK_EQ(firstDifference(recordsAt(half), lasRecords(tmp("aligned-half.las")), g.recordLength), std::string());

  // An appended point has no record: it is written from its float; the others stay exact.
  PointCloud grown = c;
  const Eigen::Vector3d at(123456789.0, -987654321.0, 5.0);
  grown.appendPoint(at);
  writeCloud(grown, tmp("aligned-grown.las"));
  const std::vector<std::uint8_t> g2 = lasRecords(tmp("aligned-grown.las"));
  CHECK(std::equal(g.records.begin(), g.records.end(), g2.begin()));
  for (int d = 0; d < 3; ++d)
    CHECK_EQ(std::int64_t(recordAt(g2, g.recordLength, n, d)), std::int64_t(std::llround(grown.position(n)[d])));

  // Rebasing rounds twice; points on their records are rounded once, from them.
  PointCloud moved = c;
  const Eigen::Vector3d origin = c.origin();
  for (const Eigen::Vector3d& to : {Eigen::Vector3d(origin + Eigen::Vector3d(3e9, -1e9, 7.0)), Eigen::Vector3d(Eigen::Vector3d::Zero()), origin}) {
    moved.rebase(to);
    std::size_t on = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) on += moved.onSourceGrid(i, d);
    CHECK_EQ(on, 3 * n);
  }
  writeCloud(moved, tmp("aligned-rebased.laz"));
  CHECK_EQ(firstDifference(g.records, lazRecords(tmp("aligned-rebased.laz")), g.recordLength), std::string());
  // An epoch pair rebases both epochs to their common centre.
  EpochPair pair(readCloud(src), readCloud(src), "e1", "e2");
  writeCloud(pair.epoch2(), tmp("aligned-pair.las"));
  CHECK_EQ(firstDifference(g.records, lasRecords(tmp("aligned-pair.las")), g.recordLength), std::string());
}

TEST_CASE("fine grids: header bounds that hide the fineness get the records read again; other scales write from the floats") {
  const FineGrid& grid = kFineGrids[1];  // 1e-7
  GeneratedLas g = fineGridLas(1, grid, 31);
  for (bool compressed : {false, true}) {
    std::vector<std::uint8_t> file = lasFileOf(g, compressed);
    const double first = double(recordAt(g.records, g.recordLength, 0, 0)) * grid.scale + grid.offset;
    for (int k = 0; k < 6; ++k) lastest::put<double>(file, 179 + 8 * k, first);  // a box of one point
    const std::string src = tmp(std::string("hidden") + (compressed ? ".laz" : ".las"));
    lastest::writeBytes(src, file);
    PointCloud c;
    const auto warnings = warningsOf([&] { c = readCloud(src); });
    CHECK(anyContains(warnings, "header bounds"));
    CHECK(anyContains(warnings, "records are kept"));
    writeCloud(c, tmp("hidden-out.laz"));
    CHECK_EQ(firstDifference(g.records, lazRecords(tmp("hidden-out.laz")), g.recordLength), std::string());
  }
  // At another scale the records do not apply: each point is the nearest step of its float.
  setLogLevel(LogLevel::Error);
  const std::string src = tmp("hidden.las");
  lastest::writeBytes(src, lasFileOf(g, false));
  const PointCloud c = readCloud(src);
  WriteOptions o;
  o.lasScale = std::array<double, 3>{1e-6, 1e-6, 1e-6};
  writeCloud(c, tmp("coarser.las"), o);
  const std::vector<std::uint8_t> back = lasRecords(tmp("coarser.las"));
  const double offset = lastest::get<double>(lastest::readBytes(tmp("coarser.las")), 155);
  for (std::size_t i = 0; i < g.points; i += 7)
    CHECK_EQ(std::int64_t(recordAt(back, g.recordLength, i, 0)), std::int64_t(std::llround((c.position(i)[0] - offset) / 1e-6)));
}

TEST_CASE("normal files keep no records: float32 holds their grid, or the header's bounds were only wider") {
  setLogLevel(LogLevel::Error);
  GeneratedLas g = generateLas(5, 400);
  for (int d = 0; d < 3; ++d) g.scale[d] = 0.001, g.offset[d] = 500000.0;
  for (std::size_t i = 0; i < g.points; ++i)
    for (int d = 0; d < 3; ++d) {
      const std::int32_t v = std::int32_t(std::uint32_t(recordAt(g.records, g.recordLength, i, d)) % 2000000u) - 1000000;
      std::memcpy(g.records.data() + i * std::size_t(g.recordLength) + 4 * d, &v, 4);
    }
  for (bool compressed : {false, true}) {
    std::vector<std::uint8_t> file = lasFileOf(g, compressed);
    const std::string src = tmp(std::string("normal") + (compressed ? ".laz" : ".las"));
    lastest::writeBytes(src, file);
    const PointCloud c = readCloud(src);
    CHECK(c.sourceGrid().empty());
    CHECK_EQ(c.sourceGrid().xyz.capacity(), std::size_t(0));
    // Bounds claiming +-1e9 m: float32 could not hold 1 mm there, the points can.
    for (int k = 0; k < 6; ++k) lastest::put<double>(file, 179 + 8 * k, k % 2 ? -1e9 : 1e9);
    lastest::writeBytes(src, file);
    std::vector<std::string> warnings;
    PointCloud wide;
    warnings = warningsOf([&] { wide = readCloud(src); });
    CHECK(wide.sourceGrid().empty());
    CHECK_EQ(wide.sourceGrid().xyz.capacity(), std::size_t(0));
    CHECK(!anyContains(warnings, "float32"));
    writeCloud(wide, tmp("normal-out.las"));
    CHECK_EQ(firstDifference(g.records, lasRecords(tmp("normal-out.las")), g.recordLength), std::string());
  }
  setLogLevel(LogLevel::Error);
  const PointCloud real = readCloud(test::sharedDir() + "/data/real/toronto-ttp/ttp_2015.las");
  CHECK(real.size() > 0);
  CHECK(real.sourceGrid().empty());
}
