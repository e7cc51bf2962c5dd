// Corrupt LAS files made from valid ones: each lie in the header must give one dc3dcd::Error line
// naming the file and the field, never a crash, a hang or a huge allocation (the address space is
// capped at 2 GiB here, so an absurd allocation would surface as std::bad_alloc and fail).

#include <cmath>
#include <limits>

#include "common/log.h"
#include "common/rng.h"
#include "io/las.h"
#include "test_las_util.h"

using namespace dc3dcd;
using namespace lastest;

namespace {

const lastest::AddressSpaceCap g_cap;

std::string variant(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = test::tempDir() + "/" + name + ".las";
  writeBytes(path, bytes);
  return path;
}

// readLas and inspectLas both throw an Error of one line naming the path and every `needle`.
void expectError(const std::string& path, std::initializer_list<std::string> needles, int line) {
  for (int inspect = 0; inspect < 2; ++inspect) {
    try {
      if (inspect)
        inspectLas(path);
      else
        readLas(path);
      test::recordFailure(__FILE__, line, path + ": no error" + (inspect ? " (inspect)" : ""));
    } catch (const Error& e) {
      const std::string m = e.what();
      bool ok = m.rfind(path + ": ", 0) == 0 && m.find('\n') == std::string::npos;
      for (const std::string& n : needles) ok = ok && m.find(n) != std::string::npos;
      if (!ok) test::recordFailure(__FILE__, line, "message \"" + m + "\" lacks the path or one of the expected words");
    } catch (const std::exception& e) {
      test::recordFailure(__FILE__, line, path + ": not a dc3dcd::Error: " + e.what());
    }
  }
}
#define EXPECT_ERROR(path, ...) expectError(path, {__VA_ARGS__}, __LINE__)

const std::string kLegacy = "pdal__autzen-utm.las";  // 1.2 PF3, 4 VLRs, points at byte 1207

std::vector<std::uint8_t> legacy() { return readBytes(ioDir() + kLegacy); }

// A 1.4 PF6 file with one EVLR after the points.
std::vector<std::uint8_t> withEvlr() {
  PointCloud c = readLas(ioDir() + "pdal__wontcompress3.las");
  Vlr v;
  v.userId = "dc3dcd";
  v.recordId = 1;
  v.extended = true;
  v.data.assign(100, 7);
  c.header().vlrs.push_back(v);
  const std::string p = test::tempDir() + "/evlr-source.las";
  writeLas(c, p);
  return readBytes(p);
}

}  // namespace

TEST_CASE("not LAS at all: empty, tiny, random garbage") {
  EXPECT_ERROR(variant("empty", {}), "empty file", "file signature");
  EXPECT_ERROR(variant("tiny", {'L', 'A', 'S'}), "file signature");
  Rng rng(1);
  std::vector<std::uint8_t> garbage(4096);
  for (auto& b : garbage) b = std::uint8_t(uniformIndex(rng, 256));
  EXPECT_ERROR(variant("garbage", garbage), "not a LAS file", "file signature");
  std::vector<std::uint8_t> shortHeader = {'L', 'A', 'S', 'F'};
  shortHeader.resize(100);
  EXPECT_ERROR(variant("short-header", shortHeader), "header size", "at least 227");
}

TEST_CASE("truncated at several offsets: expected vs actual size") {
  const auto full = legacy();
  for (std::size_t size : {std::size_t(4), std::size_t(100), std::size_t(226)}) {
    std::vector<std::uint8_t> b(full.begin(), full.begin() + long(size));
    EXPECT_ERROR(variant("cut" + std::to_string(size), b), "header size");
  }
  {
    std::vector<std::uint8_t> b(full.begin(), full.begin() + 500);  // inside the VLRs
    EXPECT_ERROR(variant("cut500", b), "offset to point data", "past the end of the file");
  }
  for (std::size_t size : {std::size_t(1207 + 5), std::size_t(20000), full.size() - 1}) {
    std::vector<std::uint8_t> b(full.begin(), full.begin() + long(size));
    EXPECT_ERROR(variant("cut" + std::to_string(size), b), "truncated", "number of point records",
                 "needs a file of " + std::to_string(full.size()) + " bytes",
                 "found " + std::to_string(size) + " bytes");
  }
}

TEST_CASE("lying counts are refused before any allocation") {
  auto b = legacy();
  put<std::uint32_t>(b, 107, 0xFFFFFFFFu);
  b.resize(b.size() + 5);  // a torn record: the count cannot be recovered from the file size
  EXPECT_ERROR(variant("count-huge", b), "number of point records", "at byte 107", "4294967295");
  b = legacy();
  put<std::uint32_t>(b, 107, 1066);  // one more than there is
  b.resize(b.size() + 5);  // likewise (test_lying_headers: whole records alone are recovered)
  EXPECT_ERROR(variant("count-plus-one", b), "number of point records", "expected at most 1065");
  auto e = withEvlr();
  put<std::uint64_t>(e, 247, std::uint64_t(1) << 60);
  EXPECT_ERROR(variant("count64-huge", e), "number of point records", "at byte 247");
}

TEST_CASE("offset to point data, record length, header size, version, point format") {
  auto patch16 = [](std::size_t at, std::uint16_t v) { auto b = legacy(); put(b, at, v); return b; };
  auto patch32 = [](std::size_t at, std::uint32_t v) { auto b = legacy(); put(b, at, v); return b; };
  const std::uint32_t size = std::uint32_t(legacy().size());
  EXPECT_ERROR(variant("offset-small", patch32(96, 10)), "offset to point data", "at byte 96");
  EXPECT_ERROR(variant("offset-past", patch32(96, size + 1)), "offset to point data", "past the end");
  EXPECT_ERROR(variant("offset-late", patch32(96, size - 3)), "offset to point data", "truncated");
  EXPECT_ERROR(variant("reclen-small", patch16(105, 10)), "point data record length", "at least 34");
  EXPECT_ERROR(variant("reclen-huge", patch16(105, 60000)), "point data record length", "truncated");
  EXPECT_ERROR(variant("hdr-small", patch16(94, 100)), "header size", "at least 227");
  EXPECT_ERROR(variant("hdr-huge", patch16(94, 65535)), "header size");
  auto v = legacy();
  v[24] = 2;
  EXPECT_ERROR(variant("major", v), "version major");
  v = legacy();
  v[25] = 9;
  EXPECT_ERROR(variant("minor", v), "version minor");
  v = legacy();
  v[25] = 4;  // a 1.4 header needs 375 bytes
  EXPECT_ERROR(variant("minor-vs-size", v), "header size", "at least 375");
  v = legacy();
  v[104] = 11;
  EXPECT_ERROR(variant("pf11", v), "unknown point data format", "point data format");
  v = legacy();
  v[104] = std::uint8_t(3 | 0x80);
  CHECK_THROWS_WITH(readLas(variant("laz-bit", v)), "compressed point format bit set but no laszip VLR");
  v[104] = std::uint8_t(3 | 0x40);
  const std::string laz6 = variant("laz-bit6", v);
  CHECK_THROWS_WITH(readLas(laz6), "no laszip VLR");
  CHECK(inspectLas(laz6).format == FileFormat::Laz);
}

TEST_CASE("number of VLRs and a VLR length") {
  auto b = legacy();
  put<std::uint32_t>(b, 100, 1000);
  EXPECT_ERROR(variant("nvlr", b), "number of variable length records", "at byte 100");
  put<std::uint32_t>(b, 100, 0xFFFFFFFFu);
  EXPECT_ERROR(variant("nvlr-huge", b), "number of variable length records");
  b = legacy();
  put<std::uint16_t>(b, 227 + 20, 60000);
  EXPECT_ERROR(variant("vlr-length", b), "VLR 0", "record length after header", "at byte 247");
  put<std::uint32_t>(b, 100, 5);  // one VLR more than there is
  b = legacy();
  put<std::uint32_t>(b, 100, 5);
  EXPECT_ERROR(variant("nvlr-plus-one", b), "VLR");
}

TEST_CASE("EVLR start, count and length") {
  const auto e = withEvlr();
  REQUIRE(e.size() > 375);
  const std::uint64_t start = get<std::uint64_t>(e, 235);
  REQUIRE(get<std::uint32_t>(e, 243) == 1u);
  auto b = e;
  put<std::uint64_t>(b, 235, 10);
  EXPECT_ERROR(variant("evlr-early", b), "start of first extended variable length record", "at byte 235");
  put<std::uint64_t>(b, 235, e.size() + 100);
  EXPECT_ERROR(variant("evlr-late", b), "start of first extended variable length record", "past the end");
  b = e;
  put<std::uint32_t>(b, 243, 1000);
  EXPECT_ERROR(variant("evlr-count", b), "number of extended variable length records");
  b = e;
  put<std::uint64_t>(b, std::size_t(start + 20), std::uint64_t(1) << 40);
  EXPECT_ERROR(variant("evlr-length", b), "record length after header", "extended VLR 0");
}

TEST_CASE("scale factors 0, NaN, Inf and NaN offsets") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto b = legacy();
  put<double>(b, 131, 0.0);
  EXPECT_ERROR(variant("scale0", b), "x scale factor", "at byte 131", "found 0");
  b = legacy();
  put<double>(b, 147, nan);
  EXPECT_ERROR(variant("scalenan", b), "z scale factor", "nan");
  b = legacy();
  put<double>(b, 139, std::numeric_limits<double>::infinity());
  EXPECT_ERROR(variant("scaleinf", b), "y scale factor");
  b = legacy();
  put<double>(b, 163, nan);
  EXPECT_ERROR(variant("offsetnan", b), "y offset", "at byte 163");
}

TEST_CASE("valid oddities: 0 points, legacy != 64-bit count, broken EB VLR") {
  std::vector<std::string> warnings;
  setLogSink([&](LogLevel, const std::string& m) { warnings.push_back(m); });
  auto b = legacy();
  put<std::uint32_t>(b, 107, 0);
  CHECK_EQ(readLas(variant("zero", b)).size(), std::size_t(0));
  auto e = withEvlr();
  const std::uint64_t n = get<std::uint64_t>(e, 247);
  put<std::uint32_t>(e, 107, 5);
  warnings.clear();
  CHECK_EQ(readLas(variant("legacy-differs", e)).size(), std::size_t(n));
  bool warned = false;
  for (const auto& w : warnings) warned = warned || w.find("legacy point count 5") != std::string::npos;
  CHECK(warned);
  // EB VLR of a length that is no multiple of 192: ignored with a warning, bytes kept.
  auto x = readBytes(ioDir() + "pdal__extrabytes.las");
  put<std::uint16_t>(x, 375 + 20, 100);
  const PointCloud c = readLas(variant("eb-broken", x));
  CHECK(c.has("extra_bytes_0"));
  CHECK(c.has("extra_bytes_26"));
  setLogSink(nullptr);
}

TEST_CASE("300 random header and VLR byte flips: read or Error, nothing else") {
  setLogLevel(LogLevel::Silent);
  const std::vector<std::vector<std::uint8_t>> sources = {
      legacy(), withEvlr(), readBytes(ioDir() + "pdal__extrabytes.las"),
      readBytes(ioDir() + "pdal__autzen-bmx-2010.las")};
  Rng rng(deriveSeed(kDefaultSeed, 77));
  int read = 0, refused = 0;
  for (int k = 0; k < 300; ++k) {
    auto b = sources[std::size_t(k) % sources.size()];
    const std::size_t region = get<std::uint32_t>(b, 96);  // header and VLRs
    const int flips = 1 + int(uniformIndex(rng, 4));
    for (int f = 0; f < flips; ++f) {
      // Mostly the 375 header bytes, where every field lives.
      const std::size_t at = uniformIndex(rng, 4) ? uniformIndex(rng, std::min<std::size_t>(375, region))
                                                  : uniformIndex(rng, region);
      b[at] ^= std::uint8_t(1 + uniformIndex(rng, 255));
    }
    if (k % 10 == 0) b.resize(uniformIndex(rng, b.size()));  // and some truncations
    const std::string path = variant("fuzz" + std::to_string(k % 4), b);
    for (int inspect = 0; inspect < 2; ++inspect) {
      try {
        if (inspect)
          inspectLas(path);
        else
          readLas(path);
        ++read;
      } catch (const Error& e) {
        ++refused;
        if (std::string(e.what()).find(path) != 0)
          test::recordFailure(__FILE__, __LINE__, std::string("error without path: ") + e.what());
      } catch (const std::exception& e) {
        test::recordFailure(__FILE__, __LINE__, "case " + std::to_string(k) + ": not an Error: " + e.what());
      }
    }
  }
  std::printf("fuzz: %d read, %d refused\n", read, refused);
  CHECK(read > 0);
  CHECK(refused > 0);
  setLogLevel(LogLevel::Warning);
}
