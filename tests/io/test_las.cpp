// LAS reader and writer against real files (shared/data/io/MANIFEST.tsv, the Toronto pair) and
// round trips: every manifest file read, checked against the manifest, written and read again.
#include <omp.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "common/log.h"
#include "io/crs.h"
#include "io/las.h"
#include "test_las_util.h"

using namespace dc3dcd;
using namespace lastest;

namespace {

double num(const Row& r, const char* key) { return std::strtod(r.at(key).c_str(), nullptr); }

// Everything the writer must reproduce when the source was LAS.
void checkSameHeader(const SourceHeader& a, const SourceHeader& b, const std::string& name) {
  CHECK_EQ(a.format, b.format);
  CHECK_EQ(a.versionMajor, b.versionMajor);
  CHECK_EQ(a.versionMinor, b.versionMinor);
  CHECK_EQ(a.pointFormat, b.pointFormat);
  CHECK_EQ(a.pointRecordLength, b.pointRecordLength);
  for (int d = 0; d < 3; ++d) {
    CHECK_EQ(a.scale[d], b.scale[d]);
    CHECK_EQ(a.offset[d], b.offset[d]);
  }
  CHECK_EQ(a.fileSourceId, b.fileSourceId);
  CHECK_EQ(a.globalEncoding, b.globalEncoding);
  CHECK(a.projectGuid == b.projectGuid);
  CHECK_EQ(a.systemIdentifier, b.systemIdentifier);
  CHECK_EQ(a.generatingSoftware, b.generatingSoftware);
  CHECK_EQ(a.creationDayOfYear, b.creationDayOfYear);
  CHECK_EQ(a.creationYear, b.creationYear);
  CHECK_EQ(a.crs, b.crs);
  CHECK_EQ(a.vlrs.size(), b.vlrs.size());
  for (std::size_t k = 0; k < std::min(a.vlrs.size(), b.vlrs.size()); ++k) {
    CHECK_EQ(a.vlrs[k].userId, b.vlrs[k].userId);
    CHECK_EQ(a.vlrs[k].recordId, b.vlrs[k].recordId);
    CHECK_EQ(a.vlrs[k].description, b.vlrs[k].description);
    CHECK_EQ(a.vlrs[k].extended, b.vlrs[k].extended);
    if (a.vlrs[k].data != b.vlrs[k].data)
      test::recordFailure(__FILE__, __LINE__, name + ": VLR " + std::to_string(k) + " data differs");
  }
}

// Header bytes of a written file that readLas does not expose.
struct RawHeader {
  int minor, pf, headerSize;
  std::uint32_t offset, legacyCount;
  std::uint16_t globalEncoding;
  std::uint64_t count64 = 0;
};
RawHeader rawHeader(const std::string& path) {
  const auto b = readBytes(path);
  RawHeader h{b[25], b[104], get<std::uint16_t>(b, 94), get<std::uint32_t>(b, 96),
              get<std::uint32_t>(b, 107), get<std::uint16_t>(b, 6)};
  if (h.minor >= 4) h.count64 = get<std::uint64_t>(b, 247);
  return h;
}

}  // namespace

TEST_CASE("every LAS file of the manifest reads as the manifest says and round-trips") {
  setLogLevel(LogLevel::Error);
  const auto rows = lasManifest();
  REQUIRE(rows.size() >= 30);
  for (const Row& r : rows) {
    const std::string path = ioDir() + r.at("file");
    PointCloud c;
    try {
      c = readLas(path);
    } catch (const std::exception& e) {
      test::recordFailure(__FILE__, __LINE__, std::string("reading ") + e.what());
      continue;
    }
    const SourceHeader& h = c.header();
    const std::string version = std::to_string(h.versionMajor) + "." + std::to_string(h.versionMinor);
    CHECK_EQ(version, r.at("version_or_variant"));
    CHECK_EQ(h.pointFormat, std::atoi(r.at("point_format").c_str()));
    CHECK_EQ(c.size(), std::size_t(std::atoll(r.at("point_count").c_str())));
    const char* axes[] = {"x", "y", "z"};
    const CloudInfo info = inspectLas(path);
    CHECK_EQ(info.pointCount, std::uint64_t(c.size()));
    const Box3d pts = pointBounds(c), rec = recordBounds(path);
    for (int d = 0; d < 3; ++d) {
      const std::string a = axes[d];
      CHECK_NEAR(h.scale[d], num(r, ("scale_" + a).c_str()), 1e-15);
      CHECK_NEAR(h.offset[d], num(r, ("offset_" + a).c_str()), 1e-9);
      // Header bounds as the manifest gives them.
      const double exact = 1e-9 * std::max(1.0, std::fabs(num(r, ("max_" + a).c_str())));
      CHECK_NEAR(info.bounds.min[d], num(r, ("min_" + a).c_str()), exact);
      CHECK_NEAR(info.bounds.max[d], num(r, ("max_" + a).c_str()), exact);
      // The points' bounds as the record bytes give them, within scale/2 (or float32 steps).
      const double tol = positionTolerance(c, h.scale[d]);
      CHECK_NEAR(pts.min[d], rec.min[d], tol);
      CHECK_NEAR(pts.max[d], rec.max[d], tol);
      // ... and inside the header's box, up to one LAS step: some writers store unquantized
      // bounds (liblas 1.2_0: 470692.447538 at scale 0.01). certainty3d's header box is larger
      // than its points (stale), so only containment is checked.
      CHECK(pts.min[d] >= info.bounds.min[d] - std::fabs(h.scale[d]) - tol);
      CHECK(pts.max[d] <= info.bounds.max[d] + std::fabs(h.scale[d]) + tol);
      if (r.at("file").find("certainty3d") == std::string::npos) {
        CHECK_NEAR(pts.min[d], info.bounds.min[d], std::fabs(h.scale[d]) + tol);
        CHECK_NEAR(pts.max[d], info.bounds.max[d], std::fabs(h.scale[d]) + tol);
      }
      // The origin lies near the data, whatever the LAS offset (often 0).
      CHECK(std::fabs(c.origin()[d] - pts.min[d]) <= 1.0 + (pts.max[d] - pts.min[d]));
    }

    const std::string out = test::tempDir() + "/" + r.at("file");
    writeLas(c, out);
    const PointCloud back = readLas(out);
    checkSameHeader(h, back.header(), r.at("file"));
    checkSameCloud(c, back, positionTolerance(c, h.scale[0]), r.at("file"));
    // The point records come back byte for byte, coordinates aside where float32 cannot hold
    // the LAS step (certainty3d, ripple: sub-micrometre scales).
    const auto a = readBytes(path), b = readBytes(out);
    const RawHeader ha = rawHeader(path), hb = rawHeader(out);
    const std::size_t len = std::size_t(h.pointRecordLength);
    std::size_t diffs = 0;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (std::memcmp(&a[ha.offset + i * len + 12], &b[hb.offset + i * len + 12], len - 12) != 0) ++diffs;
    if (diffs) test::recordFailure(__FILE__, __LINE__, r.at("file") + ": " + std::to_string(diffs) +
                                                           " records differ beyond x, y, z");
    if (h.scale[0] >= 1e-4 && std::memcmp(&a[ha.offset], &b[hb.offset], c.size() * len) != 0)
      test::recordFailure(__FILE__, __LINE__, r.at("file") + ": point records differ");
  }
}

TEST_CASE("standard channels: names, types, PF 0-5 flags and PF 6+ full class byte") {
  setLogLevel(LogLevel::Error);
  const PointCloud a = readLas(ioDir() + "pdal__autzen-thin.las");  // PF3
  for (const char* n : {attr::Intensity, attr::ReturnNumber, attr::NumberOfReturns, attr::Classification,
                        attr::Synthetic, attr::KeyPoint, attr::Withheld, attr::ScanDirection,
                        attr::EdgeOfFlightLine, attr::UserData, attr::PointSourceId, attr::GpsTime,
                        attr::Red, attr::Green, attr::Blue})
    CHECK(a.has(n));
  CHECK(!a.has(attr::Overlap));
  CHECK(!a.has(attr::Nir));
  CHECK_EQ(int(a.attribute(attr::ScanAngle).type()), int(ScalarType::Int8));
  CHECK_EQ(int(a.attribute(attr::GpsTime).type()), int(ScalarType::Float64));
  const std::uint8_t* cls = a.attribute(attr::Classification).data<std::uint8_t>();
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(cls[i] < 32);

  const PointCloud b = readLas(ioDir() + "pdal__autzen-bmx-2010.las");  // 1.4 PF7, legacy count 0
  CHECK_EQ(b.size(), std::size_t(829));
  CHECK(b.has(attr::Overlap));
  CHECK(b.has(attr::ScannerChannel));
  CHECK_EQ(int(b.attribute(attr::ScanAngle).type()), int(ScalarType::Int16));
  CHECK(b.header().crs.rfind("PROJCS[", 0) == 0 || b.header().crs.rfind("COMPD_CS[", 0) == 0);
}

TEST_CASE("extra bytes VLR of pdal extrabytes.las becomes typed channels") {
  setLogLevel(LogLevel::Error);
  const std::string path = ioDir() + "pdal__extrabytes.las";
  const PointCloud c = readLas(path);
  int extras = 0;
  for (const auto& a : c.attributes())
    if (!isStandardLasField(a.name())) ++extras;
  // 5 descriptors: Colors (3 x ushort, deprecated array type 23), Reserved (7 undocumented
  // bytes), Flags (2 x char, type 12), Intensity (ulong), Time (ulonglong): 27 bytes.
  CHECK_EQ(extras, 3 + 7 + 2 + 1 + 1);
  CHECK_EQ(int(c.attribute("Colors_2").type()), int(ScalarType::UInt16));
  CHECK_EQ(int(c.attribute("Flags_1").type()), int(ScalarType::Int8));
  CHECK_EQ(int(c.attribute("Intensity").type()), int(ScalarType::UInt32));
  CHECK_EQ(int(c.attribute("Time").type()), int(ScalarType::UInt64));
  CHECK_EQ(int(c.attribute("Reserved_6").type()), int(ScalarType::UInt8));
  CHECK_EQ(c.attribute("Intensity").info().description, std::string("Brightness"));
  for (const auto& a : c.attributes()) CHECK(a.name().rfind("extra_bytes_", 0) != 0);
  const CloudInfo info = inspectLas(path);
  int flagged = 0;
  for (const auto& a : info.attributes) flagged += a.extra;
  CHECK_EQ(flagged, 14);
  for (const auto& v : c.header().vlrs) CHECK(!(v.userId == "LASF_Spec" && v.recordId == 4));
}

TEST_CASE("CRS: GeoTIFF keys give EPSG codes, WKT is kept as text") {
  setLogLevel(LogLevel::Error);
  CHECK_EQ(readLas(ioDir() + "pdal__test_utm17.las").header().crs.substr(0, 5), std::string("EPSG:"));
  CHECK_EQ(inspectLas(ioDir() + "pdal__epsg_4326.las").crs.substr(0, 9), std::string("EPSG:4326"));
  const std::string wkt = readLas(ioDir() + "laspy__test1_4.las").header().crs;
  CHECK(wkt.find("[") != std::string::npos);
}

TEST_CASE("Toronto ttp_2015.las: 89,815 PF1 points, EPSG:26917, same as its .txt") {
  setLogLevel(LogLevel::Error);
  const std::string dir = test::sharedDir() + "/data/real/toronto-ttp/";
  const PointCloud c = readLas(dir + "ttp_2015.las");
  REQUIRE(c.size() == 89815);
  CHECK_EQ(c.header().pointFormat, 1);
  CHECK_EQ(c.header().crs, std::string("EPSG:26917"));
  std::ifstream txt(dir + "ttp_2015.txt");
  std::string line;
  std::getline(txt, line);  // X Y Z Intensity ReturnNumber NumberOfReturns Classification
  const auto* intensity = c.attribute(attr::Intensity).data<std::uint16_t>();
  const auto* ret = c.attribute(attr::ReturnNumber).data<std::uint8_t>();
  const auto* nret = c.attribute(attr::NumberOfReturns).data<std::uint8_t>();
  const auto* cls = c.attribute(attr::Classification).data<std::uint8_t>();
  std::size_t i = 0, bad = 0;
  double x, y, z;
  int in, rn, nr, cl;
  while (txt >> x >> y >> z >> in >> rn >> nr >> cl) {
    if (i >= c.size()) break;
    const Eigen::Vector3d p = c.position(i);
    if (std::fabs(p.x() - x) > 0.006 || std::fabs(p.y() - y) > 0.006 || std::fabs(p.z() - z) > 0.006 ||
        intensity[i] != in || ret[i] != rn || nret[i] != nr || cls[i] != cl)
      ++bad;
    ++i;
  }
  CHECK_EQ(i, c.size());
  CHECK_EQ(bad, std::size_t(0));
}

TEST_CASE("LAZ: readLas decodes it (tests/io/test_laz*.cpp check the values); inspect says LAZ") {
  const std::string laz = test::sharedDir() + "/data/real/toronto-ttp/fmt/TTP_2019.laz";
  const CloudInfo info = inspectLas(laz);
  CHECK(info.format == FileFormat::Laz);
  CHECK_EQ(info.pointCount, std::uint64_t(367068));
  CHECK_EQ(readLas(laz).size(), std::size_t(367068));
}

TEST_CASE("classes 32, 64, 200 go to LAS 1.4 PF 6 and come back (PDAL#4278)") {
  setLogLevel(LogLevel::Error);
  PointCloud c = readLas(ioDir() + "pdal__test_utm17.las");  // 1.2 PF3, GeoTIFF keys
  c.removeAttribute(attr::Red);
  c.removeAttribute(attr::Green);
  c.removeAttribute(attr::Blue);
  auto* cls = c.attribute(attr::Classification).data<std::uint8_t>();
  const std::uint8_t codes[] = {32, 64, 200, 255, 2};
  for (std::size_t i = 0; i < c.size(); ++i) cls[i] = codes[i % 5];
  const std::string out = test::tempDir() + "/classes.las";
  writeLas(c, out);
  const RawHeader h = rawHeader(out);
  CHECK_EQ(h.minor, 4);
  CHECK_EQ(h.pf, 6);
  CHECK_EQ(h.headerSize, 375);
  CHECK_EQ(h.legacyCount, 0u);
  CHECK_EQ(h.count64, std::uint64_t(c.size()));
  // GeoTIFF keys only: PF 6 must state its CRS as WKT, so the WKT PROJ gives for the EPSG code
  // is added and the WKT bit set; without PROJ the bit stays clear (it would hide the keys).
  CHECK_EQ((h.globalEncoding & 0x10) != 0, projAvailable());
  const PointCloud back = readLas(out);
  CHECK(compareCrs(back.header().crs, c.header().crs).match == CrsMatch::Same);
  const auto* b = back.attribute(attr::Classification).data<std::uint8_t>();
  for (std::size_t i = 0; i < c.size(); ++i) CHECK_EQ(int(b[i]), int(codes[i % 5]));
  // Asking for a legacy format with such classes is an error, not a silent clamp.
  WriteOptions legacy;
  legacy.lasPointFormat = 1;
  CHECK_THROWS_WITH(writeLas(c, test::tempDir() + "/bad.las", legacy), "classes up to 255");
  WriteOptions v12;
  v12.lasMinorVersion = 2;
  v12.lasPointFormat = 6;
  CHECK_THROWS_WITH(writeLas(c, test::tempDir() + "/bad.las", v12), "needs LAS 1.4");
}

TEST_CASE("extra bytes of every type round-trip with scale, offset and no_data") {
  setLogLevel(LogLevel::Error);
  PointCloud c;
  c.setOrigin({634000, 4831000, 70});
  for (int i = 0; i < 50; ++i) c.appendPoint({634000.0 + i * 0.37, 4831000.0 + i * 0.11, 70.0 + i * 0.01});
  const ScalarType types[] = {ScalarType::UInt8, ScalarType::Int8, ScalarType::UInt16, ScalarType::Int16,
                              ScalarType::UInt32, ScalarType::Int32, ScalarType::UInt64, ScalarType::Int64,
                              ScalarType::Float32, ScalarType::Float64};
  for (ScalarType t : types) {
    AttributeInfo info;
    info.name = std::string("eb_") + scalarTypeName(t);
    info.type = t;
    info.description = std::string("a ") + scalarTypeName(t);
    info.scale = t == ScalarType::Float64 ? 1.0 : 0.25;
    info.offset = t == ScalarType::UInt8 ? 0.0 : -3.5;
    if (t != ScalarType::Float32) info.noData = t == ScalarType::Int8 ? -128.0 : 7.0;
    AttributeChannel& a = c.addAttribute(info);
    for (std::size_t i = 0; i < c.size(); ++i) a.setRaw(i, double(i) * (t == ScalarType::Int8 ? -1 : 3));
  }
  c.addAttribute({std::string(attr::ClusterId), ScalarType::UInt16, "cluster", 1.0, 0.0, 65535.0});
  const std::string out = test::tempDir() + "/extras.las";
  writeLas(c, out);
  CHECK_EQ(rawHeader(out).pf, 0);
  CHECK_EQ(rawHeader(out).minor, 2);
  const PointCloud back = readLas(out);
  checkSameCloud(c, back, 1e-3, "extras", false);
  CHECK_EQ(back.attribute("eb_int16").info().description, std::string("a int16"));
  CHECK_EQ(back.header().generatingSoftware.rfind("dc3dcd", 0), std::size_t(0));
  // Written again, the EB VLR is regenerated, never duplicated.
  const std::string again = test::tempDir() + "/extras2.las";
  writeLas(back, again);
  const PointCloud third = readLas(again);
  checkSameCloud(back, third, 1e-3, "extras twice");
  CHECK_EQ(third.header().vlrs.size(), std::size_t(0));
  CHECK_EQ(third.header().pointRecordLength, back.header().pointRecordLength);
}

TEST_CASE("writer picks the point format from the content") {
  setLogLevel(LogLevel::Error);
  auto base = [] {
    PointCloud c;
    c.setOrigin({500000, 5000000, 0});
    for (int i = 0; i < 20; ++i) c.appendPoint({500000.0 + i, 5000000.0 + 2 * i, 1.0 * i});
    return c;
  };
  auto pfOf = [](const PointCloud& c, const std::string& name) {
    const std::string out = test::tempDir() + "/" + name + ".las";
    writeLas(c, out);
    return std::make_pair(rawHeader(out).minor, rawHeader(out).pf);
  };
  PointCloud c = base();
  CHECK(pfOf(c, "pf0") == std::make_pair(2, 0));
  c.add<double>(attr::GpsTime);
  CHECK(pfOf(c, "pf1") == std::make_pair(2, 1));
  c.add<std::uint16_t>(attr::Red);
  CHECK(pfOf(c, "pf3") == std::make_pair(2, 3));
  c.add<std::uint16_t>(attr::Nir);
  CHECK(pfOf(c, "pf8") == std::make_pair(4, 8));
  PointCloud o = base();
  o.add<std::uint8_t>(attr::Overlap)[3] = 1;
  CHECK(pfOf(o, "overlap") == std::make_pair(4, 6));
  PointCloud r = base();
  r.add<std::uint16_t>(attr::Green);
  CHECK(pfOf(r, "pf2") == std::make_pair(2, 2));
  // A float intensity from a text file is converted; one out of range is an error.
  PointCloud f = base();
  f.addAttribute({attr::Intensity, ScalarType::Float32}).setRaw(2, 1234.4);
  const std::string fo = test::tempDir() + "/float.las";
  writeLas(f, fo);
  const PointCloud fb = readLas(fo);
  CHECK_EQ(fb.attribute(attr::Intensity).data<std::uint16_t>()[2], 1234);
  f.attribute(attr::Intensity).setRaw(3, 70000.0);
  CHECK_THROWS_WITH(writeLas(f, fo), "intensity");
  writeLas(base(), test::tempDir() + "/x.laz");  // LAZ (tests/io/test_laz_write.cpp)
  CHECK_EQ(readLas(test::tempDir() + "/x.laz").size(), base().size());
}

TEST_CASE("offset near the data: no int32 overflow at UTM northings (CC#2371)") {
  setLogLevel(LogLevel::Error);
  PointCloud c;
  c.setOrigin({634000, 4831000, 0});
  c.appendPoint({634001.234, 4831999.876, 75.01});
  c.appendPoint({634401.5, 4832500.25, 80.5});
  c.header().format = "LAS";
  c.header().hasScaleOffset = true;
  c.header().scale = {0.001, 0.001, 0.001};
  c.header().offset = {0, 0, 0};  // 4.8e9 steps of 1 mm: would overflow int32
  const std::string out = test::tempDir() + "/utm.las";
  writeLas(c, out);
  const PointCloud back = readLas(out);
  CHECK(back.header().offset[1] > 4.8e6);
  CHECK_NEAR(back.position(0).y(), 4831999.876, 6e-4);
  CHECK_NEAR(back.position(1).x(), 634401.5, 6e-4);
  // An extent no int32 holds at the asked scale is an error naming the remedy.
  PointCloud wide = c;
  wide.appendPoint({634000.0 + 5e6, 4831000.0, 0.0});
  WriteOptions fine;
  fine.lasScale = std::array<double, 3>{0.0001, 0.0001, 0.0001};
  CHECK_THROWS_WITH(writeLas(wide, out, fine), "coarser LAS scale");
}

TEST_CASE("0-point files are valid; EVLRs survive a 1.4 round trip") {
  setLogLevel(LogLevel::Error);
  PointCloud empty;
  const std::string out = test::tempDir() + "/empty.las";
  writeLas(empty, out);
  CHECK_EQ(readLas(out).size(), std::size_t(0));
  CHECK_EQ(inspectLas(out).pointCount, std::uint64_t(0));

  PointCloud c = readLas(ioDir() + "pdal__wontcompress3.las");  // 1.4 PF6
  Vlr big;
  big.userId = "dc3dcd";
  big.recordId = 7;
  big.description = "large";
  big.extended = true;
  big.data.assign(70000, 0x5A);
  c.header().vlrs.push_back(big);
  const std::string e = test::tempDir() + "/evlr.las";
  writeLas(c, e);
  const PointCloud back = readLas(e);
  REQUIRE(!back.header().vlrs.empty());
  CHECK(back.header().vlrs.back().extended);
  CHECK(back.header().vlrs.back().data == big.data);
  CHECK_EQ(back.size(), c.size());
}

TEST_CASE("scanLas: LAS and LAZ blocks in file order hold readLas's points; a block not wanted is skipped") {
  // One thread: a LAZ block is a batch of 2 × threads chunks of 50 000 points (LAS: 1 MiB of
  // 20-byte records).
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  PointCloud cloud;
  const std::size_t n = 320000;
  cloud.setOrigin({431000.0, 5411000.0, 100.0});
  for (std::size_t i = 0; i < n; ++i)
    cloud.appendPoint({431000.0 + double(i % 700) * 0.5, 5411000.0 + double(i / 700) * 0.5, 100.0 + double(i % 13) * 0.25});
  for (const char* ext : {".las", ".laz"}) {
    const std::string path = dc3dcd::test::tempDir() + "/scan" + ext;
    writeCloud(cloud, path);
    const PointCloud whole = readCloud(path);
    std::vector<std::pair<std::size_t, std::size_t>> asked, taken;
    std::size_t visited = 0, points = 0;
    scanLas(path, [&](PointCloud& block) {
      REQUIRE(visited < taken.size());
      const auto [first, count] = taken[visited++];
      CHECK_EQ(block.size(), count);
      CHECK(block.origin() == whole.origin());
      for (std::size_t i = 0; i < block.size(); ++i) REQUIRE(block.offsetAt(i) == whole.offsetAt(first + i));
      points += block.size();
    }, noProgress(), false, [&](std::size_t first, std::size_t count) {
      asked.push_back({first, count});
      if (asked.size() % 2 == 0) return false;  // every other block
      taken.push_back({first, count});
      return true;
    });
    CHECK(asked.size() >= 3);
    CHECK_EQ(visited, taken.size());
    std::size_t all = 0;
    for (const auto& [first, count] : asked) {
      CHECK_EQ(first, all);  // the blocks tile the file
      all += count;
    }
    CHECK_EQ(all, n);
    CHECK(points < n);
  }
  omp_set_num_threads(threads);
}
