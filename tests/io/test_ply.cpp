// PLY reader and writer: every PLY of shared/data/io (count, storage, properties, round trip
// binary and ASCII), every header and type variant on hand-made files, Urb3DCD `params` files,
// large files read in blocks, writer choices, progress and cancel.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"
#include "common/log.h"
#include "common/progress.h"
#include "io/ply.h"
#include "io/reader_support.h"
#include "test_ply_util.h"
#include "testing.h"

using namespace dc3dcd;
using plytest::tmp;

namespace {

template <class T>
void append(std::string& out, T v, bool bigEndian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (bigEndian) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// A file with every scalar type under both spellings, a list inside the vertex element, a face
// element BEFORE the vertices and an edge element after, CRLF line ends, comment and obj_info.
std::string allTypesFile(const std::string& storage) {
  const bool ascii = storage == "ascii", be = storage == "binary_big_endian";
  std::string h = "ply\r\nformat " + storage + " 1.0\r\ncomment CRLF header\r\nobj_info test\r\n"
                  "element face 2\r\nproperty list uchar int vertex_indices\r\nproperty uchar flag\r\n"
                  "element vertex 3\r\ncomment a comment among properties\r\n"
                  "property int8 ta\r\nproperty uchar tb\r\nproperty double y\r\nproperty int16 tc\r\n"
                  "property list uint8 float32 weights\r\nproperty uint16 td\r\nproperty float x\r\n"
                  "property int32 te\r\nproperty uint32 tf\r\nproperty float64 z\r\nproperty char tg\r\n"
                  "property short th\r\nproperty ushort tk\r\nproperty int tl\r\nproperty uint tm\r\n"
                  "property float32 tn\r\nelement edge 1\r\nproperty int v1\r\nproperty int v2\r\nend_header\r\n";
  std::string body;
  const int faces[2][5] = {{3, 0, 1, 2, 7}, {4, 0, 1, 2, 0}};
  for (const auto& f : faces) {
    if (ascii) {
      for (int k = 0; k <= f[0]; ++k) body += std::to_string(f[k]) + " ";
      body += "9\r\n";
    } else {
      append<std::uint8_t>(body, std::uint8_t(f[0]), be);
      for (int k = 1; k <= f[0]; ++k) append<std::int32_t>(body, f[k], be);
      append<std::uint8_t>(body, 9, be);
    }
  }
  for (int r = 0; r < 3; ++r) {
    if (ascii) {
      body += std::to_string(-1 - r) + " " + std::to_string(200 + r) + " " + num(4831000.25 + r) + " " +
              std::to_string(-300 - r) + " " + std::to_string(r + 1);
      for (int w = 0; w <= r; ++w) body += " 0.5";
      body += " " + std::to_string(60000 + r) + " " + num(1.5 + r) + " " + std::to_string(-100000 - r) +
              " " + std::to_string(4000000000u + unsigned(r)) + " " + num(-12.125 - r) +
              " 5 -5 7 8 9 " + num(0.25 * r) + "\r\n";
    } else {
      append<std::int8_t>(body, std::int8_t(-1 - r), be);
      append<std::uint8_t>(body, std::uint8_t(200 + r), be);
      append<double>(body, 4831000.25 + r, be);
      append<std::int16_t>(body, std::int16_t(-300 - r), be);
      append<std::uint8_t>(body, std::uint8_t(r + 1), be);
      for (int w = 0; w <= r; ++w) append<float>(body, 0.5f, be);
      append<std::uint16_t>(body, std::uint16_t(60000 + r), be);
      append<float>(body, 1.5f + float(r), be);
      append<std::int32_t>(body, -100000 - r, be);
      append<std::uint32_t>(body, 4000000000u + unsigned(r), be);
      append<double>(body, -12.125 - r, be);
      append<std::int8_t>(body, 5, be);
      append<std::int16_t>(body, -5, be);
      append<std::uint16_t>(body, 7, be);
      append<std::int32_t>(body, 8, be);
      append<std::uint32_t>(body, 9, be);
      append<float>(body, 0.25f * float(r), be);
    }
  }
  if (ascii) body += "0 1\r\n";
  else {
    append<std::int32_t>(body, 0, be);
    append<std::int32_t>(body, 1, be);
  }
  return h + body;
}

void checkAllTypes(const PointCloud& c, const std::string& storage) {
  REQUIRE(c.size() == 3);
  CHECK_EQ(c.header().plyStorage, storage);
  CHECK_EQ(c.header().plyElement, std::string("vertex"));
  const char* names[] = {"ta", "tb", "tc", "td", "te", "tf", "tg", "th", "tk", "tl", "tm", "tn"};
  const ScalarType types[] = {ScalarType::Int8, ScalarType::UInt8, ScalarType::Int16, ScalarType::UInt16,
                              ScalarType::Int32, ScalarType::UInt32, ScalarType::Int8, ScalarType::Int16,
                              ScalarType::UInt16, ScalarType::Int32, ScalarType::UInt32, ScalarType::Float32};
  REQUIRE(c.attributes().size() == 12);  // the list `weights` is skipped
  for (int k = 0; k < 12; ++k) {
    CHECK_EQ(c.attributes()[std::size_t(k)].name(), std::string(names[k]));
    CHECK(c.attributes()[std::size_t(k)].type() == types[k]);
  }
  for (int r = 0; r < 3; ++r) {
    const std::size_t i = std::size_t(r);
    CHECK_EQ(double(c.position(i).x()), 1.5 + r);
    CHECK_NEAR(c.position(i).y(), 4831000.25 + r, 1e-9);
    CHECK_EQ(double(c.position(i).z()), -12.125 - r);
    CHECK_EQ(c.attribute("ta").raw(i), -1.0 - r);
    CHECK_EQ(c.attribute("tb").raw(i), 200.0 + r);
    CHECK_EQ(c.attribute("tc").raw(i), -300.0 - r);
    CHECK_EQ(c.attribute("td").raw(i), 60000.0 + r);
    CHECK_EQ(c.attribute("te").raw(i), -100000.0 - r);
    CHECK_EQ(c.attribute("tf").raw(i), 4000000000.0 + r);
    CHECK_EQ(c.attribute("tg").raw(i), 5.0);
    CHECK_EQ(c.attribute("th").raw(i), -5.0);
    CHECK_EQ(c.attribute("tk").raw(i), 7.0);
    CHECK_EQ(c.attribute("tl").raw(i), 8.0);
    CHECK_EQ(c.attribute("tm").raw(i), 9.0);
    CHECK_EQ(c.attribute("tn").raw(i), 0.25 * r);
  }
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

// The offset just after the n-th line end.
std::size_t nthLineEnd(const std::string& s, std::size_t n) {
  std::size_t at = 0;
  for (std::size_t k = 0; k < n; ++k) at = s.find('\n', at) + 1;
  return at;
}

// A cloud like an Urb3DCD epoch file: `params` element, x y z label_ch, features f0..f9, colour.
PointCloud urbLikeCloud(std::size_t n) {
  PointCloud c;
  c.setOrigin({651000, 6861000, 30});
  c.header().plyElement = "params";
  c.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    c.setPosition(i, {651000 + 0.37 * double(i % 1000), 6861000 + 0.11 * double(i / 1000), 30 + 0.01 * double(i % 97)});
  auto* label = c.add<std::int32_t>(attr::ChangeLabel);
  for (std::size_t i = 0; i < n; ++i) label[i] = int(i % 7);
  for (int k = 0; k < 10; ++k) {
    float* v = c.add<float>("f" + std::to_string(k));
    for (std::size_t i = 0; i < n; ++i) v[i] = float(std::sin(double(i * std::size_t(k + 1)))) * 3.0f;
  }
  for (const char* name : {attr::Red, attr::Green, attr::Blue}) c.add<std::uint8_t>(name);
  auto* red = c.attribute(attr::Red).data<std::uint8_t>();
  auto* green = c.attribute(attr::Green).data<std::uint8_t>();
  auto* blue = c.attribute(attr::Blue).data<std::uint8_t>();
  for (std::size_t i = 0; i < n; ++i) {
    red[i] = std::uint8_t(i);
    green[i] = std::uint8_t(i * 3);
    blue[i] = std::uint8_t(255 - i % 256);
  }
  return c;
}

struct CountingProgress : Progress {
  int reports = 0;
  double last = 0;
  int cancelAfter = -1;
  void report(double f, const std::string&) override {
    ++reports;
    last = f;
  }
  bool cancelRequested() const override { return cancelAfter >= 0 && reports >= cancelAfter; }
};

}  // namespace

TEST_CASE("every PLY of the manifest reads with its count, storage and properties") {
  const auto rows = plytest::manifest("PLY");
  REQUIRE(rows.size() >= 30);
  for (const auto& row : rows) {
    const std::string path = plytest::ioDir() + row.at("file");
    PointCloud c;
    try {
      c = readPly(path);
    } catch (const std::exception& e) {
      dc3dcd::test::recordFailure(__FILE__, __LINE__, e.what());
      continue;
    }
    CHECK_EQ(std::to_string(c.size()), row.at("point_count"));
    CHECK_EQ(c.header().format, std::string("PLY"));
    CHECK_EQ(c.header().plyStorage, row.at("version_or_variant"));
    CHECK_EQ(c.header().plyElement, std::string("vertex"));
    if (!row.at("min_x").empty()) {
      const Box3d b = c.bounds();
      CHECK_NEAR(b.min.x(), std::stod(row.at("min_x")), 1e-4);
      CHECK_NEAR(b.max.z(), std::stod(row.at("max_z")), 1e-4);
    }
    // Every noted vertex property is there: x y z as positions, the others as channels (under
    // their standard name where they stand for one).
    const auto props = plytest::notedProperties(row.at("notes"), "vertex");
    CHECK(!props.empty());
    std::size_t channels = 0;
    for (const auto& p : props) {
      if (p == "x" || p == "y" || p == "z") continue;
      ++channels;
      const std::string std = readers::standardFieldName(p);
      if (!c.has(p) && !(std.size() && c.has(std)))
        dc3dcd::test::recordFailure(__FILE__, __LINE__, row.at("file") + ": no channel for " + p);
    }
    CHECK_EQ(c.attributes().size(), channels);
    CHECK(c.size() == 0 || !c.bounds().empty());
  }
}

TEST_CASE("manifest PLY values: cube corners, PDAL doubles, colours, Gaussian splats") {
  const PointCloud cube = readPly(plytest::ioDir() + "jply__cube.ply");
  REQUIRE(cube.size() == 8);
  CHECK_EQ(cube.position(2), Eigen::Vector3d(0, 1, 1));
  CHECK_EQ(cube.position(7), Eigen::Vector3d(1, 1, 0));
  const PointCloud pdal = readPly(plytest::ioDir() + "pdal__issue_2421.ply");
  REQUIRE(pdal.size() == 1);
  CHECK_NEAR(pdal.position(0).x(), 1.23457, 1e-6);
  CHECK_NEAR(pdal.position(0).y(), 12345.6789, 1e-6);
  CHECK_NEAR(pdal.position(0).z(), 1234567890.12345, 1e-5);  // double in the file, float offset
  CHECK_EQ(pdal.attribute("i").raw(0), 1234567890.0);
  CHECK(pdal.attribute("i").type() == ScalarType::Int32);
  const PointCloud pts = readPly(plytest::ioDir() + "assimp__points.ply");
  CHECK(pts.attribute(attr::Red).type() == ScalarType::UInt8);  // not rescaled
  CHECK_EQ(pts.attribute(attr::Green).raw(1), 0.0);
  CHECK_EQ(pts.attribute("nz").raw(1), 1.0);
  const PointCloud pond = readPly(plytest::ioDir() + "assimp__pond.0.ply");
  CHECK(pond.has(attr::Red) && pond.has(attr::Green) && pond.has(attr::Blue) && pond.has("psz"));
  CHECK(!pond.has("diffuse_red"));
  const PointCloud bunny = readPly(plytest::ioDir() + "trimesh__bunny.ply");
  CHECK(bunny.has(attr::Intensity) && bunny.has("confidence"));
  CHECK(bunny.attribute(attr::Intensity).type() == ScalarType::Float32);  // the file's type
}

TEST_CASE("every PLY of the manifest round-trips binary and ASCII") {
  for (const auto& row : plytest::manifest("PLY")) {
    const std::string path = plytest::ioDir() + row.at("file");
    const PointCloud a = readPly(path);
    for (bool binary : {true, false}) {
      WriteOptions o;
      o.plyBinary = binary;
      const std::string out = tmp(std::string(binary ? "bin_" : "asc_") + row.at("file"));
      writePly(a, out, o);
      const PointCloud b = readPly(out);
      CHECK_EQ(b.size(), a.size());
      CHECK_EQ(b.header().plyStorage, std::string(binary ? "binary_little_endian" : "ascii"));
      // Exact: float32 files stay float32, double files are written as double.
      const double d = plytest::maxPositionDifference(a, b);
      if (!(d == 0)) dc3dcd::test::recordFailure(__FILE__, __LINE__, out + ": positions differ by " + std::to_string(d));
      CHECK(a.origin() == b.origin());
      std::string why;
      if (!plytest::sameAttributes(a, b, true, &why)) dc3dcd::test::recordFailure(__FILE__, __LINE__, out + ": " + why);
    }
  }
}

TEST_CASE("every type, alias, list and element order, in ascii and both byte orders") {
  for (std::string storage : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    const std::string path = tmp("types_" + storage + ".ply");
    plytest::writeBytes(path, allTypesFile(storage));
    checkAllTypes(readPly(path), storage);
  }
}

TEST_CASE("Urb3DCD params files: x y z label_ch f0..f9 colour round trip") {
  const PointCloud c = urbLikeCloud(2000);
  for (bool binary : {true, false}) {
    WriteOptions o;
    o.plyBinary = binary;
    const std::string path = tmp(binary ? "urb_bin.ply" : "urb_asc.ply");
    writePly(c, path, o);
    const std::string head = plytest::readBytes(path).substr(0, 600);
    CHECK(head.find("element params 2000") != std::string::npos);
    CHECK(head.find("property double x") != std::string::npos);  // UTM: float32 is not enough
    CHECK(head.find("property int label_ch") != std::string::npos);
    CHECK(head.find("property uchar red") != std::string::npos);
    const PointCloud r = readPly(path);
    CHECK_EQ(r.header().plyElement, std::string("params"));
    CHECK(plytest::maxPositionDifference(c, r) < 1e-6);
    std::string why;
    if (!plytest::sameAttributes(c, r, true, &why)) dc3dcd::test::recordFailure(__FILE__, __LINE__, why);
  }
  // A hand-written Urb3DCD header: params element, double coordinates, int label.
  const std::string path = tmp("urb_hand.ply");
  plytest::writeBytes(path, "ply\nformat ascii 1.0\nelement params 2\nproperty float64 x\nproperty float64 y\n"
                            "property float64 z\nproperty int32 label_ch\nend_header\n"
                            "651234.5 6861234.25 35.5 3\n651235.5 6861235.25 36.5 0\n");
  const PointCloud h = readPly(path);
  REQUIRE(h.size() == 2);
  CHECK_EQ(h.position(0), Eigen::Vector3d(651234.5, 6861234.25, 35.5));
  CHECK_EQ(h.attribute(attr::ChangeLabel).raw(0), 3.0);
  CHECK_EQ(h.origin(), Eigen::Vector3d(651234, 6861234, 35));  // min corner, to the metre
  WriteOptions o;
  o.plyElement = "vertex";
  writePly(h, tmp("urb_as_vertex.ply"), o);
  CHECK_EQ(readPly(tmp("urb_as_vertex.ply")).header().plyElement, std::string("vertex"));
}

TEST_CASE("writer: float coordinates when exact, colour type kept, scaled channels physical") {
  PointCloud c;
  c.appendPoint({0.5, -1.25, 3.0});
  c.appendPoint({1.5, 2.25, -3.0});
  c.add<std::uint16_t>(attr::Red)[1] = 65535;  // LAS colour: 16-bit, not rescaled
  AttributeChannel& h = c.addAttribute({"height", ScalarType::Int16, "", 0.01, 100.0});
  h.setValue(0, 101.25);
  writePly(c, tmp("w.ply"));
  const std::string head = plytest::readBytes(tmp("w.ply")).substr(0, 300);
  CHECK(head.find("property float x") != std::string::npos);
  CHECK(head.find("property ushort red") != std::string::npos);
  CHECK(head.find("property double height") != std::string::npos);
  const PointCloud r = readPly(tmp("w.ply"));
  CHECK_EQ(r.position(1), Eigen::Vector3d(1.5, 2.25, -3.0));
  CHECK_EQ(r.attribute(attr::Red).raw(1), 65535.0);
  CHECK_NEAR(r.attribute("height").raw(0), 101.25, 1e-9);
}

TEST_CASE("large files are read in blocks: fixed and list-bearing records, progress, cancel") {
  PointCloud c;
  const std::size_t n = 1000000;  // several 4 MiB blocks
  c.resize(n);
  auto* cls = c.add<std::uint8_t>(attr::Classification);
  for (std::size_t i = 0; i < n; ++i) {
    c.setPosition(i, {double(i % 1000) * 0.25, double(i / 1000) * 0.5, double(i % 7)});
    cls[i] = std::uint8_t(i % 32);
  }
  CountingProgress wp;
  writePly(c, tmp("big.ply"), {}, wp);
  CHECK(wp.reports > 1);
  CountingProgress rp;
  const PointCloud r = readPly(tmp("big.ply"), rp);
  CHECK(rp.reports > 2);
  CHECK_EQ(rp.last, 1.0);
  CHECK(plytest::maxPositionDifference(c, r) == 0);
  CHECK(plytest::sameAttributes(c, r, true));
  CountingProgress cancel;
  cancel.cancelAfter = 1;
  bool cancelled = false;
  try {
    readPly(tmp("big.ply"), cancel);
  } catch (const Cancelled&) {
    cancelled = true;
  }
  CHECK(cancelled);

  // Records with a list inside the vertex element go through the packing path, across chunks.
  const std::size_t m = 60000;
  std::string f = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(m) +
                  "\nproperty float x\nproperty list uchar int ids\nproperty float y\nproperty float z\n"
                  "property ushort intensity\nend_header\n";
  for (std::size_t i = 0; i < m; ++i) {
    append<float>(f, float(i), false);
    append<std::uint8_t>(f, std::uint8_t(i % 4), false);
    for (std::size_t k = 0; k < i % 4; ++k) append<std::int32_t>(f, 7, false);
    append<float>(f, 2.0f, false);
    append<float>(f, -float(i % 100), false);
    append<std::uint16_t>(f, std::uint16_t(i), false);
  }
  plytest::writeBytes(tmp("lists.ply"), f);
  const PointCloud l = readPly(tmp("lists.ply"));
  REQUIRE(l.size() == m);
  bool ok = true;
  for (std::size_t i = 0; i < m; ++i)
    ok = ok && l.position(i) == Eigen::Vector3d(double(i), 2.0, -double(i % 100)) &&
         l.attribute(attr::Intensity).raw(i) == double(std::uint16_t(i));
  CHECK(ok);
}

TEST_CASE("corrupt PLY files throw one Error naming the file") {
  const std::string dir = plytest::ioDir();
  const std::string kitchen = plytest::readBytes(dir + "tp3d__redkitchen_000.ply");
  const std::string sofa = plytest::readBytes(dir + "tinyply__sofa_ascii.ply");
  const std::string cube = plytest::readBytes(dir + "jply__cube.ply");
  struct Case {
    std::string name, bytes, expected;
  };
  const std::vector<Case> cases = {
      {"truncated.ply", kitchen.substr(0, kitchen.size() - 100), "truncated binary body: expected 3100104 bytes for 258342"},
      {"count_lie.ply", replaced(kitchen, "vertex 258342", "vertex 258343"), "truncated binary body"},
      {"absurd_count.ply", replaced(kitchen, "vertex 258342", "vertex 999999999999999"), "999999999999999"},
      {"absurd_ascii.ply", replaced(sofa, "vertex 12103", "vertex 1000000000000"), "1000000000000 records"},
      {"no_end.ply", replaced(cube, "end_header\n", ""), "end_header"},
      {"no_end_bin.ply", replaced(kitchen, "end_header\n", ""), "end_header"},
      {"bad_type.ply", replaced(cube, "property float y", "property half y"), "unknown property type 'half'"},
      {"bad_format.ply", replaced(cube, "format ascii", "format binary_middle_endian"), "unknown format 'binary_middle_endian'"},
      {"no_z.ply", replaced(cube, "property float z\n", ""), "no 'z' property"},
      {"garbage.ply", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "not a PLY file"},
      {"empty.ply", "", "empty file"},
      {"nan.ply", replaced(cube, "0 1 1\n", "0 nan 1\n"), "line 14, value 2: the y coordinate is not finite"},
      {"inf.ply", replaced(cube, "0 1 1\n", "0 1 inf\n"), "not finite"},
      {"word.ply", replaced(cube, "0 1 1\n", "0 abc 1\n"), "line 14, value 2: expected a number"},
      {"short_row.ply", replaced(cube, "0 1 1\n", "0 1\n"), "line 14: expected 3 values"},
      {"ascii_truncated.ply", sofa.substr(0, nthLineEnd(sofa, 7000 + 10)), "ends after 7000 of the 12103 records"},
      {"ascii_cut.ply", cube.substr(0, cube.find("1 1 0\n4")), "declares 8 records (at least 48 bytes as ascii), but only 42"},
      {"ascii_extra.ply", replaced(plytest::readBytes(dir + "trimesh__points_ascii.ply"), "vertex 5", "vertex 4"), "more records than the 4"},
      {"uchar_range.ply", replaced(plytest::readBytes(dir + "assimp__points.ply"), "255 0 255", "256 0 255"), "uchar"},
      {"no_vertex.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n3 0 1 2\n", "no 'vertex' or 'params' element"},
  };
  for (const auto& c : cases) {
    const std::string path = tmp(c.name);
    plytest::writeBytes(path, c.bytes);
    CHECK_THROWS_WITH(readPly(path), path + ": ");
    CHECK_THROWS_WITH(readPly(path), c.expected);
  }
  // A negative list length in a binary element before the vertices.
  std::string neg = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list char int v\n"
                    "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  append<std::int8_t>(neg, -2, false);
  for (int k = 0; k < 5; ++k) append<float>(neg, 0.f, false);
  plytest::writeBytes(tmp("neg_list.ply"), neg);
  CHECK_THROWS_WITH(readPly(tmp("neg_list.ply")), "list 'v' has a negative length (-2)");
  // Binary NaN coordinate and a binary body cut inside the faces after the vertices.
  std::string nanFile = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (float v : {0.f, 1.f, 2.f, 3.f, std::numeric_limits<float>::quiet_NaN(), 5.f}) append<float>(nanFile, v, false);
  plytest::writeBytes(tmp("nan_bin.ply"), nanFile);
  CHECK_THROWS_WITH(readPly(tmp("nan_bin.ply")), "record 1 of element 'vertex' has a non-finite y coordinate");
  const std::string mirror = plytest::readBytes(dir + "trimesh__mirror.ply");
  plytest::writeBytes(tmp("cut_faces.ply"), mirror.substr(0, mirror.size() - 7));
  CHECK_THROWS_WITH(readPly(tmp("cut_faces.ply")), "truncated binary body: element 'face'");
}

TEST_CASE("every prefix of a binary PLY and random byte damage: an Error or a cloud, never a crash") {
  const std::string simple = plytest::readBytes(plytest::ioDir() + "jply__simple-littleendian.ply");
  for (std::size_t n = 0; n < simple.size(); ++n) {
    plytest::writeBytes(tmp("prefix.ply"), simple.substr(0, n));
    CHECK_THROWS_WITH(readPly(tmp("prefix.ply")), tmp("prefix.ply"));
  }
  std::uint64_t state = 12345;
  auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return std::size_t(state >> 33);
  };
  const std::string cube = plytest::readBytes(plytest::ioDir() + "trimesh__tet.ply");
  int errors = 0;
  for (int k = 0; k < 400; ++k) {
    std::string s = cube;
    for (int j = 0; j < 3; ++j) s[next() % s.size()] = char(next() & 0xFF);
    plytest::writeBytes(tmp("damaged.ply"), s);
    try {
      const PointCloud c = readPly(tmp("damaged.ply"));
      CHECK(c.size() <= 1000);
    } catch (const Error& e) {
      ++errors;
      CHECK(std::string(e.what()).find(tmp("damaged.ply")) == 0);
    }
  }
  CHECK(errors > 0);
}

TEST_CASE("a bare text line in the header (Blender 2.4x) is read as a comment, with a warning") {
  const std::string cube = plytest::readBytes(plytest::ioDir() + "jply__cube.ply");
  const std::string path = tmp("bare_text.ply");
  plytest::writeBytes(path, replaced(cube, "comment made by Greg Turk\n",
                                     "Created by Blender3D 249 - www.blender.org, source file: ''\n"));
  std::vector<std::string> warnings;
  setLogSink([&](LogLevel, const std::string& m) { warnings.push_back(m); });
  const PointCloud c = readPly(path);
  setLogSink(nullptr);
  CHECK_EQ(c.size(), std::size_t(8));
  CHECK_EQ(plytest::maxPositionDifference(c, readPly(plytest::ioDir() + "jply__cube.ply")), 0.0);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find(path + ": PLY header line 3 is text without a keyword ('Created by Blender3D") == 0);
  CHECK(warnings[0].find("read as a comment") != std::string::npos);
  // A data row where the header should go is still the "no end_header" error, not a comment.
  plytest::writeBytes(tmp("bare_number.ply"), replaced(cube, "comment made by Greg Turk\n", "0.5 0.5 0.5\n"));
  CHECK_THROWS_WITH(readPly(tmp("bare_number.ply")), "expected a header line");
  // A misspelt end_header (after the elements) is an error, not text.
  plytest::writeBytes(tmp("end_headex.ply"), replaced(cube, "end_header", "end_headex"));
  CHECK_THROWS_WITH(readPly(tmp("end_headex.ply")), "expected a header line");
  // After the first element a text line may be a damaged element or property line: an error.
  plytest::writeBytes(tmp("damaged_element.ply"), replaced(cube, "element face 6", "elem!nt face 6"));
  CHECK_THROWS_WITH(readPly(tmp("damaged_element.ply")), "found 'elem!nt face 6'");
  // Before it, a misspelt keyword passes for text and the error says so.
  plytest::writeBytes(tmp("damaged_vertex.ply"), replaced(cube, "element vertex 8", "elemen vertex 8"));
  CHECK_THROWS_WITH(readPly(tmp("damaged_vertex.ply")), "line 5 was read as a bare text line");
}
