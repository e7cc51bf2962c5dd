// Format sniffing (content before extension), read/write dispatch, and `info` (inspectCloud,
// toText, toJson) for LAS, PLY and XYZ.
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "io/cloud_io.h"
#include "test_ply_util.h"
#include "testing.h"

using namespace dc3dcd;
using plytest::tmp;

namespace {

std::string copyAs(const std::string& source, const std::string& name) {
  plytest::writeBytes(tmp(name), plytest::readBytes(source));
  return tmp(name);
}

const std::string& ttpDir() {
  static const std::string d = dc3dcd::test::sharedDir() + "/data/real/toronto-ttp/";
  return d;
}

}  // namespace

TEST_CASE("format names and extensions") {
  CHECK_EQ(std::string(formatName(FileFormat::Las)), std::string("LAS"));
  CHECK_EQ(std::string(formatName(FileFormat::Laz)), std::string("LAZ"));
  CHECK_EQ(std::string(formatName(FileFormat::Ply)), std::string("PLY"));
  CHECK_EQ(std::string(formatName(FileFormat::Xyz)), std::string("XYZ"));
  CHECK(formatFromExtension("a/b.LAS") == FileFormat::Las);
  CHECK(formatFromExtension("b.laz") == FileFormat::Laz);
  CHECK(formatFromExtension("b.Ply") == FileFormat::Ply);
  for (const char* e : {"x.xyz", "x.txt", "x.csv", "x.asc", "x.pts"}) CHECK(formatFromExtension(e) == FileFormat::Xyz);
  CHECK(formatFromExtension("x.e57") == FileFormat::Unknown);
  CHECK(formatFromExtension("noext") == FileFormat::Unknown);
}

TEST_CASE("sniffing by content beats a wrong extension") {
  const std::string io = plytest::ioDir();
  const std::string plyAsLas = copyAs(io + "assimp__pond.0.ply", "pond.las");
  CHECK(sniffFormat(plyAsLas) == FileFormat::Ply);
  CHECK_EQ(readCloud(plyAsLas).size(), std::size_t(70051));
  const std::string lasAsTxt = copyAs(io + "laspy__simple.las", "simple.txt");
  CHECK(sniffFormat(lasAsTxt) == FileFormat::Las);
  CHECK_EQ(readCloud(lasAsTxt).size(), std::size_t(1065));
  const std::string txtAsDat = copyAs(ttpDir() + "ttp_2015.txt", "ttp.dat");
  CHECK(sniffFormat(txtAsDat) == FileFormat::Xyz);
  CHECK_EQ(readCloud(txtAsDat).size(), std::size_t(89815));
  CHECK(sniffFormat(copyAs(io + "jply__cube.ply", "cube.txt")) == FileFormat::Ply);
  // LAZ: the compressed bit of the point format byte, or the extension.
  std::string las = plytest::readBytes(io + "laspy__simple.las");
  las[104] = char(static_cast<unsigned char>(las[104]) | 0x80);
  plytest::writeBytes(tmp("compressed.las"), las);
  CHECK(sniffFormat(tmp("compressed.las")) == FileFormat::Laz);
  CHECK_THROWS_WITH(readCloud(tmp("compressed.las")), tmp("compressed.las") + ": ");
  CHECK(sniffFormat(copyAs(io + "laspy__simple.las", "renamed.laz")) == FileFormat::Laz);
  CHECK(sniffFormat(ttpDir() + "fmt/TTP_2019.laz") == FileFormat::Laz);
}

TEST_CASE("sniffing failures: binary junk, empty files, missing files") {
  std::string junk(4096, '\0');
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = char((i * 131 + 7) & 0xFF);
  plytest::writeBytes(tmp("junk.txt"), junk);
  CHECK(sniffFormat(tmp("junk.txt")) == FileFormat::Unknown);
  CHECK_THROWS_WITH(readCloud(tmp("junk.txt")), tmp("junk.txt") + ": not a LAS, PLY or text point cloud");
  plytest::writeBytes(tmp("junk.bin"), junk);
  CHECK_THROWS_WITH(readCloud(tmp("junk.bin")), "not a LAS, PLY or text point cloud");
  plytest::writeBytes(tmp("junk.ply"), junk);
  CHECK_THROWS_WITH(readCloud(tmp("junk.ply")), tmp("junk.ply") + ": not a PLY file");
  plytest::writeBytes(tmp("empty.txt"), "");
  CHECK_THROWS_WITH(readCloud(tmp("empty.txt")), tmp("empty.txt") + ": empty file");
  CHECK_THROWS_WITH(inspectCloud(tmp("empty.txt")), "empty file");
  plytest::writeBytes(tmp("header_only.txt"), "X Y Z Intensity\n");
  CHECK(sniffFormat(tmp("header_only.txt")) == FileFormat::Xyz);
  CHECK_THROWS_WITH(readCloud(tmp("header_only.txt")), "no points");
  CHECK_THROWS_WITH(sniffFormat(tmp("missing.las")), tmp("missing.las") + ": cannot open");
  CHECK_THROWS_WITH(readCloud(tmp("missing.las")), tmp("missing.las") + ": ");
}

TEST_CASE("dispatch round trip PLY -> XYZ -> PLY keeps points and attributes") {
  for (const char* name : {"assimp__points.ply", "assimp__pond.0.ply", "trimesh__reference.ply"}) {
    const PointCloud a = readCloud(plytest::ioDir() + name);
    writeCloud(a, tmp("rt.txt"));
    const PointCloud b = readCloud(tmp("rt.txt"));
    writeCloud(b, tmp("rt.ply"));
    const PointCloud c = readCloud(tmp("rt.ply"));
    CHECK_EQ(c.size(), a.size());
    // The text holds the float32 digits; reading them rebases once (at most one float32 step).
    CHECK(plytest::maxPositionDifference(a, c) <= 1e-6 * std::max(1.0, a.bounds().max.cwiseAbs().maxCoeff()));
    std::string why;
    if (!plytest::sameAttributes(a, c, false, &why)) dc3dcd::test::recordFailure(__FILE__, __LINE__, name + (": " + why));
  }
  // And the real LAS through PLY and text.
  const PointCloud las = readCloud(ttpDir() + "ttp_2015.las");
  writeCloud(las, tmp("ttp.ply"));
  const PointCloud ply = readCloud(tmp("ttp.ply"));
  CHECK(plytest::maxPositionDifference(las, ply) < 1e-4);  // a float32 step of 760 m offsets
  CHECK(plytest::sameAttributes(las, ply, true));
  WriteOptions csv;
  csv.format = FileFormat::Xyz;
  csv.xyzSeparator = ';';
  writeCloud(ply, tmp("ttp.dat"), csv);
  const PointCloud txt = readCloud(tmp("ttp.dat"));
  CHECK(plytest::maxPositionDifference(las, txt) < 1e-3);
  CHECK_EQ(txt.attribute(attr::Classification).raw(7), las.attribute(attr::Classification).raw(7));
}

TEST_CASE("writeCloud: unknown extension lists the supported ones, .laz writes LAZ") {
  PointCloud c;
  c.appendPoint({1, 2, 3});
  bool usage = false;
  try {
    writeCloud(c, tmp("out.e57"));
  } catch (const UsageError& e) {
    usage = std::string(e.what()).find(".las, .ply, .xyz, .txt, .csv") != std::string::npos &&
            std::string(e.what()).find("'.e57'") != std::string::npos;
  }
  CHECK(usage);
  writeCloud(c, tmp("out.laz"));
  CHECK(inspectCloud(tmp("out.laz")).format == FileFormat::Laz);
  CHECK_THROWS_WITH(writeCloud(c, tmp("noext")), "supported");
  WriteOptions o;
  o.format = FileFormat::Ply;
  writeCloud(c, tmp("forced.bin"), o);
  CHECK(sniffFormat(tmp("forced.bin")) == FileFormat::Ply);
}

// The writers ask file_kind.h too: an upper-case ".LAZ" compresses, ".CSV" gets commas.
TEST_CASE("writeCloud: the extension's case does not change the output kind") {
  PointCloud c;
  c.appendPoint({1, 2, 3});
  writeCloud(c, tmp("UPPER.LAZ"));
  CHECK(inspectCloud(tmp("UPPER.LAZ")).format == FileFormat::Laz);
  writeCloud(c, tmp("UPPER.CSV"));
  CHECK_EQ(plytest::readBytes(tmp("UPPER.CSV")).substr(0, 6), std::string("x,y,z\n"));
  CHECK_EQ(lowerExtension("dir.v2/Scan.LaZ"), std::string(".laz"));
  CHECK_EQ(lowerExtension("dir.v2/noext"), std::string());
}

TEST_CASE("inspectCloud + toText + toJson: PLY") {
  const std::string path = plytest::ioDir() + "trimesh__reference.ply";
  const CloudInfo info = inspectCloud(path);
  CHECK(info.format == FileFormat::Ply);
  CHECK_EQ(info.version, std::string("binary_little_endian"));
  CHECK_EQ(info.plyElement, std::string("vertex"));
  CHECK_EQ(info.pointCount, std::uint64_t(845));
  CHECK_EQ(info.pointRecordLength, 16);
  REQUIRE(info.attributes.size() == 4);
  CHECK_EQ(info.attributes[0].name, std::string("red"));
  CHECK_EQ(info.attributes[0].type, std::string("uint8"));
  CHECK(!info.attributes[0].extra);
  CHECK_EQ(info.attributes[3].name, std::string("alpha"));
  CHECK(info.attributes[3].extra);
  REQUIRE(info.warnings.size() == 1);
  CHECK(info.warnings[0].find("element 'face' (1610 records) ignored") != std::string::npos);
  CHECK(!info.bounds.empty());
  const std::string text = toText(info);
  CHECK(text.find("Format               PLY binary_little_endian\n") != std::string::npos);
  CHECK(text.find("Points               845\n") != std::string::npos);
  CHECK(text.find("Bounds X") != std::string::npos);
  CHECK(text.find("  alpha") != std::string::npos);
  const auto j = nlohmann::json::parse(toJson(info));
  CHECK_EQ(j["format"].get<std::string>(), std::string("PLY"));
  CHECK_EQ(j["point_count"].get<std::uint64_t>(), std::uint64_t(845));
  CHECK_EQ(j["ply_element"].get<std::string>(), std::string("vertex"));
  CHECK_EQ(j["attributes"].size(), std::size_t(4));
  CHECK(j["point_format"].is_null());
  CHECK(j["scale"].is_null());
  CHECK_EQ(j["bounds"]["min"].size(), std::size_t(3));
  // Mapped names say what the file called them.
  const CloudInfo pond = inspectCloud(plytest::ioDir() + "assimp__pond.0.ply");
  bool described = false;
  for (const auto& a : pond.attributes) described = described || (a.name == "red" && a.description == "PLY property 'diffuse_red'");
  CHECK(described);
  const CloudInfo kitchen = inspectCloud(plytest::ioDir() + "tp3d__redkitchen_000.ply");
  CHECK_EQ(kitchen.pointCount, std::uint64_t(258342));
  CHECK(kitchen.attributes.empty());
}

TEST_CASE("inspectCloud + toText + toJson: XYZ and LAS") {
  const CloudInfo xyz = inspectCloud(ttpDir() + "ttp_2015.txt");
  CHECK(xyz.format == FileFormat::Xyz);
  CHECK_EQ(xyz.pointCount, std::uint64_t(89815));
  CHECK_EQ(xyz.bounds.min.x(), 633993.79);  // as the file writes it, no float32 noise
  CHECK_EQ(xyz.bounds.max.y(), 4832056.63);
  CHECK_EQ(xyz.attributes.size(), std::size_t(4));
  const std::string text = toText(xyz);
  CHECK(text.find("Bounds X             633993.790 .. 634499.970\n") != std::string::npos);
  CHECK(text.find("classification") != std::string::npos);
  const auto j = nlohmann::json::parse(toJson(xyz));
  CHECK_EQ(j["bounds"]["min"][0].get<double>(), 633993.79);
  CHECK_EQ(j["attributes"][0]["name"].get<std::string>(), std::string("intensity"));
  CHECK_EQ(j["attributes"][0]["type"].get<std::string>(), std::string("uint16"));

  const CloudInfo las = inspectCloud(ttpDir() + "ttp_2015.las");
  CHECK(las.format == FileFormat::Las);
  CHECK_EQ(las.pointFormat, 1);
  CHECK_EQ(las.pointCount, std::uint64_t(89815));
  const std::string lt = toText(las);
  CHECK(lt.find("Point format         1 (28 bytes per record)") != std::string::npos);
  CHECK(lt.find("Scale                0.01 0.01 0.01") != std::string::npos);
  CHECK(lt.find("CRS") != std::string::npos);
  const auto lj = nlohmann::json::parse(toJson(las));
  CHECK_EQ(lj["point_format"].get<int>(), 1);
  CHECK_EQ(lj["version"].get<std::string>(), std::string("1.2"));
  CHECK(lj["scale"].is_array());
  CHECK(lj.contains("vlrs") && lj.contains("crs") && lj.contains("generating_software"));
}
