// Headers that lie but whose data can be read without guessing: each is read, with one warning
// that names the field and what was done; the ones that cannot be recovered stay errors
// (test_las_corrupt.cpp). Files are patched byte by byte from the shared PDAL samples.
#include <cmath>

#include "common/error.h"
#include "common/log.h"
#include "io/las.h"
#include "test_las_util.h"

using namespace dc3dcd;
using namespace lastest;

namespace {

std::string variant(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = test::tempDir() + "/" + name + ".las";
  writeBytes(path, bytes);
  return path;
}

// Collects the warnings of one read.
struct Warnings {
  std::vector<std::string> lines;
  Warnings() { setLogSink([this](LogLevel, const std::string& m) { lines.push_back(m); }); }
  ~Warnings() { setLogSink(nullptr); }
  bool has(std::initializer_list<std::string> needles) const {
    for (const std::string& l : lines) {
      bool all = true;
      for (const std::string& n : needles) all = all && l.find(n) != std::string::npos;
      if (all) return true;
    }
    return false;
  }
};

std::vector<std::uint8_t> autzen() { return readBytes(ioDir() + "pdal__autzen-utm.las"); }  // 1.2, 1065 × 34 B
std::vector<std::uint8_t> las14() { return readBytes(ioDir() + "pdal__wontcompress3.las"); }  // 1.4 PF6, 1000, WKT

}  // namespace

TEST_CASE("point count larger than the whole records that fill the file: the file's count is read") {
  auto b = autzen();
  put<std::uint32_t>(b, 107, 1070);
  Warnings w;
  const PointCloud c = readLas(variant("count-over", b));
  CHECK_EQ(c.size(), std::size_t(1065));
  CHECK(w.has({"count-over.las", "point count", "byte 107", "says 1070", "holds 1065 records",
               "reading 1065"}));
  // The points read are the file's own, the same as with the true count.
  const PointCloud truth = readLas(ioDir() + "pdal__autzen-utm.las");
  checkSameCloud(truth, c, 0, "count-over");
  CHECK_EQ(inspectLas(variant("count-over", b)).pointCount, std::uint64_t(1065));
}

TEST_CASE("point count smaller than the records that follow: the header's count, the rest named") {
  auto b = autzen();
  put<std::uint32_t>(b, 107, 1000);
  Warnings w;
  CHECK_EQ(readLas(variant("count-under", b)).size(), std::size_t(1000));
  CHECK(w.has({"count-under.las", "65 records", "after the 1000 points", "byte 107", "ignored"}));
}

TEST_CASE("LAS 1.4: the count the file size contradicts is the one that lies") {
  auto b = las14();
  put<std::uint64_t>(b, 247, 1007);  // legacy 1000 still matches the 1000 records
  Warnings w;
  CHECK_EQ(readLas(variant("count64-lies", b)).size(), std::size_t(1000));
  CHECK(w.has({"64-bit point count 1007", "byte 247", "legacy count 1000", "using the legacy"}));
  b = las14();
  put<std::uint32_t>(b, 107, 999);  // now the legacy count lies: the 64-bit one wins
  Warnings w2;
  CHECK_EQ(readLas(variant("legacy-lies", b)).size(), std::size_t(1000));
  CHECK(w2.has({"legacy point count 999", "using the 64-bit count"}));
}

TEST_CASE("negative scale factor: read by the header's formula, with a warning naming it") {
  auto b = autzen();
  const double sx = get<double>(b, 131), ox = get<double>(b, 155);
  put<double>(b, 131, -sx);
  Warnings w;
  const PointCloud c = readLas(variant("scale-negative", b));
  CHECK(w.has({"x scale factor", "byte 131", "negative"}));
  // The header bounds now disagree with the mirrored points: that is named too.
  CHECK(w.has({"header bounds", "differ from the points"}));
  const std::uint32_t at = get<std::uint32_t>(b, 96);
  for (std::size_t i : {std::size_t(0), std::size_t(500), std::size_t(1064)})
    CHECK_NEAR(c.position(i).x(), double(get<std::int32_t>(b, at + 34 * i)) * -sx + ox, 0.05);
}

TEST_CASE("points by return that add up to more than the point count: warned, counts unchanged") {
  auto b = autzen();
  std::uint32_t sum = 0;
  for (int k = 0; k < 5; ++k) sum += get<std::uint32_t>(b, 111 + 4 * k);
  REQUIRE(sum == 1065);
  put<std::uint32_t>(b, 111, get<std::uint32_t>(b, 111) + 7);
  Warnings w;
  CHECK_EQ(readLas(variant("by-return", b)).size(), std::size_t(1065));
  CHECK(w.has({"points by return add up to 1072", "not the 1065"}));
  Warnings quiet;  // the unpatched file says nothing about it
  readLas(ioDir() + "pdal__autzen-utm.las");
  CHECK(!quiet.has({"points by return"}));
}

TEST_CASE("extra-bytes VLR describing more bytes than the record holds: kept as raw bytes") {
  auto b = readBytes(ioDir() + "pdal__extrabytes.las");
  // Descriptor 3 ('Intensity', uint32) becomes float64: 31 bytes described, 27 in each record.
  const std::size_t descriptor3 = 375 + 54 + 3 * 192;
  CHECK_EQ(int(b[descriptor3 + 2]), 5);
  b[descriptor3 + 2] = 10;
  Warnings w;
  const PointCloud c = readLas(variant("eb-over", b));
  CHECK(w.has({"extra bytes VLR describes 31 bytes", "27 extra bytes", "descriptors ignored"}));
  CHECK_EQ(c.size(), std::size_t(1065));
  CHECK(c.has("extra_bytes_0"));
  CHECK(c.has("extra_bytes_26"));
  CHECK(!c.has("extra_bytes_27"));
  CHECK(!c.has("Time"));
}

TEST_CASE("LAS 1.4 WKT bit without a WKT VLR: warned") {
  auto b = las14();
  CHECK(get<std::uint16_t>(b, 6) & 0x10);
  b[375 + 2 + 14] = 'Z';  // "LASF_Projection" -> "LASF_ProjectioZ": no longer the WKT VLR
  Warnings w;
  CHECK_EQ(readLas(variant("wkt-bit", b)).size(), std::size_t(1000));
  CHECK(w.has({"WKT bit", "no WKT VLR", "LASF_Projection:2112"}));
}
