// CRS of the epochs: comparison (strings, EPSG codes, PROJ), the pair check (same, one missing,
// different: refused or reprojected), WKT written for LAS 1.4 from GeoTIFF keys. Real files: the
// Toronto pair (EPSG:26917 both) and PDAL's same ten points in NAD83 / UTM 16N, WGS 84 / UTM 17N and WGS 84.
#include <cmath>

#include "common/error.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "io/crs.h"
#include "io/las.h"
#include "io_manifest.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

std::string io(const std::string& name) { return iotest::ioDir() + name; }
std::string real(const std::string& name) { return test::sharedDir() + "/data/real/toronto-ttp/" + name; }

struct Warnings {
  std::vector<std::string> lines;
  Warnings() {
    setLogSink([this](LogLevel level, const std::string& m) {
      if (level == LogLevel::Warning) lines.push_back(m);
    });
  }
  ~Warnings() { setLogSink(nullptr); }
  bool any(const std::string& needle) const {
    for (const auto& l : lines)
      if (l.find(needle) != std::string::npos) return true;
    return false;
  }
};

}  // namespace

TEST_CASE("EPSG codes and names: from GeoTIFF keys and from a WKT's own AUTHORITY") {
  const PointCloud utm17 = readLas(io("pdal__test_utm17.las"));
  CHECK_EQ(utm17.header().crs, std::string("EPSG:32617"));  // WGS 84 / UTM 17N
  CHECK_EQ(crsEpsgCode("EPSG:26917+5703"), 26917);
  const PointCloud wkt = readLas(io("pdal__wontcompress3.las"));  // 1.4, WKT bit set
  REQUIRE(wkt.header().crs.find('[') != std::string::npos);
  const int code = crsEpsgCode(wkt.header().crs);
  CHECK(code > 1000);  // the PROJCS's own code, not its datum's (6269) or unit's (9001)
  CHECK(code != 6269 && code != 9001 && code != 7019);
  CHECK(crsDisplayName(wkt.header().crs).find("(EPSG:" + std::to_string(code) + ")") != std::string::npos);
  CHECK_EQ(crsDisplayName(""), std::string("(none)"));
  // `info` names a WKT CRS in one short line; --json keeps the whole WKT.
  const CloudInfo info = inspectCloud(io("pdal__wontcompress3.las"));
  const std::string text = toText(info);
  CHECK(text.find("CRS                  'NAD83 / UTM zone 19N' (EPSG:26919)\n") != std::string::npos);
  CHECK(toJson(info).find("PROJCS[") != std::string::npos);
}

TEST_CASE("compareCrs: same, one missing, different, vertical on one side only") {
  CHECK(compareCrs("EPSG:26917", "EPSG:26917").match == CrsMatch::Same);
  CHECK(compareCrs("EPSG:26917", "").match == CrsMatch::Unknown);
  CHECK(compareCrs("EPSG:26917", "EPSG:26916").match == CrsMatch::Different);
  const CrsComparison v = compareCrs("EPSG:26917+5703", "EPSG:26917");
  CHECK(v.match == CrsMatch::Same);
  CHECK(v.note.find("EPSG:5703") != std::string::npos);
  CHECK(compareCrs("EPSG:26917+5703", "EPSG:26917+6647").match == CrsMatch::Different);
  CHECK(compareCrs("GeoTIFF keys without an EPSG code", "EPSG:26917").match == CrsMatch::Unknown);
  // A WKT and the EPSG code it states are the same CRS, with or without PROJ.
  const std::string wkt = readLas(io("pdal__wontcompress3.las")).header().crs;
  const std::string code = "EPSG:" + std::to_string(crsEpsgCode(wkt));
  CHECK(compareCrs(wkt, code).match == CrsMatch::Same);
  CHECK(compareCrs(code, "EPSG:4326").match == CrsMatch::Different);
}

TEST_CASE("the Toronto pair shares EPSG:26917: no warning, nothing changed") {
  PointCloud a = readLas(real("ttp_2015.las")), b = readLas(real("ttp_2023.las"));
  const Eigen::Vector3d p = b.position(100);
  Warnings w;
  reconcileEpochCrs(a, b, "ttp_2015.las", "ttp_2023.las", false);
  CHECK(w.lines.empty());
  CHECK_EQ(b.position(100), p);
}

TEST_CASE("one epoch without a CRS: a warning naming both, assumed the same") {
  PointCloud a = readLas(real("ttp_2015.las"));
  PointCloud b = a;
  b.header() = SourceHeader{};  // as from a PLY or XYZ file
  Warnings w;
  reconcileEpochCrs(a, b, "a.las", "b.ply", false);
  CHECK(w.any("a.las is in EPSG:26917, b.ply in (none): no CRS given; assuming"));
}

TEST_CASE("different CRSs: refused naming both; --reproject: epoch 2 lands on epoch 1's points") {
  PointCloud e1 = readLas(io("pdal__test_utm17.las")), e2 = readLas(io("pdal__test_utm16.las"));
  CHECK_THROWS_WITH(reconcileEpochCrs(e1, e2, "utm17.las", "utm16.las", false),
                    "utm17.las is in EPSG:32617, utm16.las in EPSG:26916: the epochs must share one CRS");
  if (!projAvailable()) {
    CHECK_THROWS_WITH(reconcileEpochCrs(e1, e2, "utm17.las", "utm16.las", true), "PROJ");
    return;
  }
  reconcileEpochCrs(e1, e2, "utm17.las", "utm16.las", true);
  REQUIRE(e2.size() == e1.size());
  double worst = 0;
  for (std::size_t i = 0; i < e1.size(); ++i) worst = std::max(worst, (e2.position(i) - e1.position(i)).norm());
  CHECK(worst < 0.05);  // the same ten points, stored at 1 cm in each zone
  CHECK_EQ(e2.header().crs, std::string("EPSG:32617"));
  CHECK(compareCrs(e2.header().crs, e1.header().crs).match == CrsMatch::Same);
  // Geographic WGS 84 into UTM 17N: axis order east, north.
  PointCloud g = readLas(io("pdal__test_epsg_4326.las"));
  reconcileEpochCrs(e1, g, "utm17.las", "wgs84.las", true);
  worst = 0;
  for (std::size_t i = 0; i < e1.size(); ++i) worst = std::max(worst, (g.position(i) - e1.position(i)).head<2>().norm());
  CHECK(worst < 12);  // stored at 1e-4 degree (about 11 m); a swapped axis would be 1000s of km off
}

TEST_CASE("LAS 1.4 PF6 output from GeoTIFF keys only: WKT written, WKT bit set") {
  PointCloud c = readLas(io("pdal__test_utm17.las"));
  const std::string out = test::tempDir() + "/utm17-14.las";
  WriteOptions o;
  o.lasMinorVersion = 4;
  o.lasPointFormat = 6;
  writeLas(c, out, o);
  const CloudInfo info = inspectLas(out);
  if (!projAvailable()) {
    CHECK_EQ(info.crs, std::string("EPSG:32617"));  // the keys kept, the bit clear
    return;
  }
  REQUIRE(info.crs.find('[') != std::string::npos);  // the WKT bit makes the WKT authoritative
  CHECK_EQ(crsEpsgCode(info.crs), 32617);
  bool wktVlr = false;
  for (const auto& v : info.vlrs) wktVlr = wktVlr || v.find("LASF_Projection:2112") == 0;
  CHECK(wktVlr);
}
