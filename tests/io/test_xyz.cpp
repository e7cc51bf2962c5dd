// Text point clouds: the real Tommy Thompson Park file (against its LAS twin), separators, header
// or none, comments, CloudCompare and PTS layouts, column types, bad rows, writer round trips.
#include <cmath>
#include <sstream>

#include "common/error.h"
#include "io/las.h"
#include "io/xyz.h"
#include "test_ply_util.h"
#include "testing.h"

using namespace dc3dcd;
using plytest::tmp;

namespace {

const std::string kTtp = "/data/real/toronto-ttp/ttp_2015.txt";

PointCloud readText(const std::string& name, const std::string& text) {
  plytest::writeBytes(tmp(name), text);
  return readXyz(tmp(name));
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string l;
  while (std::getline(s, l)) out.push_back(l);
  return out;
}

}  // namespace

TEST_CASE("ttp_2015.txt: 89,815 points, header names mapped, integer columns, same as its LAS") {
  const std::string path = dc3dcd::test::sharedDir() + kTtp;
  const PointCloud c = readXyz(path);
  REQUIRE(c.size() == 89815);
  CHECK_EQ(c.header().format, std::string("XYZ"));
  const char* names[] = {attr::Intensity, attr::ReturnNumber, attr::NumberOfReturns, attr::Classification};
  const ScalarType types[] = {ScalarType::UInt16, ScalarType::UInt8, ScalarType::UInt8, ScalarType::UInt8};
  REQUIRE(c.attributes().size() == 4);
  for (int k = 0; k < 4; ++k) {
    CHECK_EQ(c.attributes()[std::size_t(k)].name(), std::string(names[k]));
    CHECK(c.attributes()[std::size_t(k)].type() == types[k]);
  }
  // First and last rows of the file.
  CHECK_NEAR(c.position(0).x(), 633994.12, 1e-4);
  CHECK_NEAR(c.position(0).y(), 4831994.15, 1e-4);
  CHECK_NEAR(c.position(0).z(), 78.98, 1e-5);
  CHECK_EQ(c.attribute(attr::Intensity).raw(0), 17.0);
  CHECK_EQ(c.attribute(attr::ReturnNumber).raw(1), 2.0);
  CHECK_EQ(c.attribute(attr::Classification).raw(1), 2.0);
  CHECK_NEAR(c.position(89814).x(), 634485.55, 1e-4);
  CHECK_EQ(c.attribute(attr::NumberOfReturns).raw(89814), 3.0);
  // Bounds (from awk over the file) and the origin at the min corner, to the metre.
  const Box3d b = c.bounds();
  CHECK_NEAR(b.min.x(), 633993.79, 1e-4);
  CHECK_NEAR(b.max.x(), 634499.97, 1e-4);
  CHECK_NEAR(b.min.y(), 4831297.20, 1e-4);
  CHECK_NEAR(b.max.y(), 4832056.63, 1e-4);
  CHECK_NEAR(b.min.z(), 74.30, 1e-5);
  CHECK_NEAR(b.max.z(), 101.13, 1e-5);
  CHECK_EQ(c.origin(), Eigen::Vector3d(633993, 4831297, 74));
  // The same points, in the same order, as the LAS twin.
  const PointCloud las = readLas(dc3dcd::test::sharedDir() + "/data/real/toronto-ttp/ttp_2015.las");
  REQUIRE(las.size() == c.size());
  double worst = 0;
  bool same = true;
  for (std::size_t i = 0; i < c.size(); i += 97) {
    worst = std::max(worst, (las.position(i) - c.position(i)).cwiseAbs().maxCoeff());
    same = same && las.attribute(attr::Intensity).raw(i) == c.attribute(attr::Intensity).raw(i) &&
           las.attribute(attr::Classification).raw(i) == c.attribute(attr::Classification).raw(i);
  }
  CHECK(worst < 1e-3);
  CHECK(same);
}

TEST_CASE("ttp_2015.txt written back gives the file's own numbers") {
  const std::string path = dc3dcd::test::sharedDir() + kTtp;
  const PointCloud c = readXyz(path);
  writeXyz(c, tmp("ttp.txt"));
  const auto original = lines(plytest::readBytes(path));
  const auto written = lines(plytest::readBytes(tmp("ttp.txt")));
  REQUIRE(written.size() == original.size());
  CHECK_EQ(written[0], std::string("x y z intensity return_number number_of_returns classification"));
  // "633994.12", not "633994.11999998", and the same digits as the source for every row.
  CHECK_EQ(written[1], std::string("633994.12 4831994.15 78.98 17 1 2 5"));
  std::size_t differ = 0;
  for (std::size_t k = 1; k < original.size(); ++k) {
    std::stringstream a(original[k]), b(written[k]);
    double va, vb;
    while (a >> va && b >> vb)
      if (std::fabs(va - vb) > 1e-9) ++differ;
  }
  CHECK_EQ(differ, std::size_t(0));
  const PointCloud r = readXyz(tmp("ttp.txt"));
  CHECK(plytest::maxPositionDifference(c, r) < 1e-4);
  CHECK(plytest::sameAttributes(c, r, true));
}

TEST_CASE("separators, headers, comments, CRLF, CloudCompare and PTS layouts") {
  const char* variants[][2] = {
      {"space.xyz", "1 2 3\n4 5 6\n"},
      {"tabs.txt", "1\t2\t3\n4\t5\t6\n"},
      {"mixed_blanks.xyz", "  1   2\t 3  \n4 5 6\n"},
      {"comma.csv", "x,y,z\n1,2,3\n4, 5 ,6\n"},
      {"semicolon.csv", "X;Y;Z\n1;2;3\n4;5;6\n"},
      {"crlf.txt", "X Y Z\r\n1 2 3\r\n4 5 6\r\n"},
      {"comments.txt", "# exported\n// by hand\n\n1 2 3\n# middle\n4 5 6\n\n"},
      {"cloudcompare.asc", "//X,Y,Z\n1,2,3\n4,5,6\n"},
      {"pts.pts", "2\n1 2 3\n4 5 6\n"},
      {"no_final_newline.xyz", "1 2 3\n4 5 6"},
      {"plus_exponent.xyz", "+1 2e0 0.3E1\n4 5 6\n"},
  };
  for (const auto& v : variants) {
    const PointCloud c = readText(v[0], v[1]);
    if (c.size() != 2) {
      dc3dcd::test::recordFailure(__FILE__, __LINE__, std::string(v[0]) + ": " + std::to_string(c.size()) + " points");
      continue;
    }
    CHECK_EQ(c.position(0), Eigen::Vector3d(1, 2, 3));
    CHECK_EQ(c.position(1), Eigen::Vector3d(4, 5, 6));
    CHECK(c.attributes().empty());
  }
}

TEST_CASE("columns: names mapped, x y z found by name, unnamed scalar_<k>, integer or float types") {
  const PointCloud named = readText("named.csv",
      "Intensity,Z,X,Y,ReturnNumber,NumberOfReturns,Classification,R,G,B,GpsTime,Label_ch,deviation\n"
      "120,3.5,1.25,2.5,1,2,6,255,128,0,312345678.123456,3,0.5\n"
      "65535,4.5,2.25,3.5,2,2,2,0,0,65535,312345679.5,0,-0.25\n");
  REQUIRE(named.size() == 2);
  CHECK_EQ(named.position(0), Eigen::Vector3d(1.25, 2.5, 3.5));
  const std::pair<const char*, ScalarType> expected[] = {
      {attr::Intensity, ScalarType::UInt16}, {attr::ReturnNumber, ScalarType::UInt8},
      {attr::NumberOfReturns, ScalarType::UInt8}, {attr::Classification, ScalarType::UInt8},
      {attr::Red, ScalarType::UInt16}, {attr::Green, ScalarType::UInt16}, {attr::Blue, ScalarType::UInt16},
      {attr::GpsTime, ScalarType::Float64}, {attr::ChangeLabel, ScalarType::UInt8},
      {"deviation", ScalarType::Float32}};
  REQUIRE(named.attributes().size() == 10);
  for (std::size_t k = 0; k < 10; ++k) {
    CHECK_EQ(named.attributes()[k].name(), std::string(expected[k].first));
    CHECK(named.attributes()[k].type() == expected[k].second);
  }
  CHECK_EQ(named.attribute(attr::Intensity).raw(1), 65535.0);
  CHECK_EQ(named.attribute(attr::GpsTime).raw(0), 312345678.123456);
  CHECK_EQ(named.attribute("deviation").raw(1), -0.25);

  const PointCloud unnamed = readText("unnamed.xyz", "1 2 3 0.5 7\n4 5 6 1.5 8\n");
  REQUIRE(unnamed.attributes().size() == 2);
  CHECK_EQ(unnamed.attributes()[0].name(), std::string("scalar_4"));
  CHECK_EQ(unnamed.attributes()[1].name(), std::string("scalar_5"));
  CHECK(unnamed.attributes()[1].type() == ScalarType::Float32);
  CHECK_EQ(unnamed.attribute("scalar_5").raw(1), 8.0);

  // A standard integer field whose values are not integers of its type becomes float32, no value
  // lost (the ones read before the odd one included).
  const PointCloud odd = readText("odd.txt", "x y z classification intensity\n1 2 3 2 10\n4 5 6 2.5 70000\n7 8 9 4 -3\n");
  CHECK(odd.attribute(attr::Classification).type() == ScalarType::Float32);
  CHECK_EQ(odd.attribute(attr::Classification).raw(0), 2.0);
  CHECK_EQ(odd.attribute(attr::Classification).raw(1), 2.5);
  CHECK_EQ(odd.attribute(attr::Classification).raw(2), 4.0);
  CHECK(odd.attribute(attr::Intensity).type() == ScalarType::Float32);
  CHECK_EQ(odd.attribute(attr::Intensity).raw(1), 70000.0);
  CHECK_EQ(odd.attribute(attr::Intensity).raw(2), -3.0);
}

TEST_CASE("bad text input: one Error with the path, the line and the column") {
  const std::pair<std::string, std::string> cases[][1] = {
      {{"1 2 3\n4 5 6\n7 abc 9\n", "line 3, column 2: expected a number, found 'abc'"}},
      {{"x y z i\n1 2 3 4\n4 5 6\n", "line 3: expected 4 columns, found 3"}},
      {{"1 2 3\n4 5 6 7\n", "line 2: expected 3 columns, found 4"}},
      {{"1 2 3\n4 nan 6\n", "line 2, column 2: the y coordinate is not finite ('nan')"}},
      {{"1 2 3\n4 5 -inf\n", "line 2, column 3: the z coordinate is not finite"}},
      {{"1 2 3\n4 5 1e999\n", "line 2, column 3: expected a number, found '1e999'"}},
      {{"", "empty file"}},
      {{"x y z\n", "no points after the header line"}},
      {{"# nothing\n\n", "no points"}},
      {{"1 2\n3 4\n", "line 1: expected at least 3 columns (x y z), found 2"}},
      {{"a b c d\n1 2 3\n", "the header names 4 columns but line 2 has 3"}},
      {{"x y z intensity\n1 2 3 7\n4 5 6 seven\n", "line 3, column 4: expected a number, found 'seven'"}},
      {{std::string("\x00\x01\x02\x03", 4) + "1 2 3", "no points after the header line"}},
  };
  int k = 0;
  for (const auto& c : cases) {
    const std::string path = tmp("bad" + std::to_string(k++) + ".txt");
    plytest::writeBytes(path, c[0].first);
    CHECK_THROWS_WITH(readXyz(path), path + ": ");
    CHECK_THROWS_WITH(readXyz(path), c[0].second);
  }
  CHECK_THROWS_WITH(readXyz(tmp("does_not_exist.txt")), "does_not_exist.txt: cannot read");
}

TEST_CASE("writer: header, separators, .csv commas, no header, value types, round trip") {
  PointCloud c;
  c.setOrigin({500000, 4000000, 100});
  for (int i = 0; i < 5; ++i) c.appendPoint({500000.25 + i, 4000000.5 - i, 100.125 * (i + 1)});
  auto* cls = c.add<std::uint8_t>(attr::Classification);
  cls[3] = 6;
  c.add<float>("deviation")[2] = -0.125f;
  c.add<double>(attr::GpsTime)[4] = 312345678.123456;
  for (char sep : {' ', '\t', ',', ';'}) {
    WriteOptions o;
    o.xyzSeparator = sep;
    writeXyz(c, tmp("w.txt"), o);
    const auto l = lines(plytest::readBytes(tmp("w.txt")));
    REQUIRE(l.size() == 6);
    const std::string s(1, sep);
    CHECK_EQ(l[0], "x" + s + "y" + s + "z" + s + "classification" + s + "deviation" + s + "gps_time");
    CHECK_EQ(l[5], "500004.25" + s + "3999996.5" + s + "500.625" + s + "0" + s + "0" + s + "312345678.123456");
    const PointCloud r = readXyz(tmp("w.txt"));
    CHECK(plytest::maxPositionDifference(c, r) < 1e-6);
    CHECK(plytest::sameAttributes(c, r, true));
  }
  writeXyz(c, tmp("w.csv"));
  const auto csv = lines(plytest::readBytes(tmp("w.csv")));
  CHECK_EQ(csv[0], std::string("x,y,z,classification,deviation,gps_time"));
  WriteOptions bare;
  bare.xyzHeader = false;
  writeXyz(c, tmp("bare.xyz"), bare);
  const auto l = lines(plytest::readBytes(tmp("bare.xyz")));
  CHECK_EQ(l.size(), std::size_t(5));
  CHECK_EQ(l[0], std::string("500000.25 4000000.5 100.125 0 0 0"));
  const PointCloud r = readXyz(tmp("bare.xyz"));
  CHECK_EQ(r.attributes()[0].name(), std::string("scalar_4"));
  WriteOptions badSep;
  badSep.xyzSeparator = '|';
  CHECK_THROWS_WITH(writeXyz(c, tmp("bad.txt"), badSep), "separator");
}

TEST_CASE("a large text file is streamed in blocks, with progress and cancel") {
  std::string text = "X Y Z Intensity\n";
  const std::size_t n = 200000;
  for (std::size_t i = 0; i < n; ++i)
    text += std::to_string(634000 + i % 500) + "." + std::to_string(i % 100) + " " +
            std::to_string(4831000 + i / 500) + ".5 " + std::to_string(70 + i % 30) + " " + std::to_string(i % 2000) + "\n";
  plytest::writeBytes(tmp("big.txt"), text);
  struct P : Progress {
    int reports = 0;
    bool cancel = false;
    void report(double, const std::string&) override { ++reports; }
    bool cancelRequested() const override { return cancel && reports > 0; }
  } p;
  const PointCloud c = readXyz(tmp("big.txt"), p);
  CHECK_EQ(c.size(), n);
  CHECK(p.reports >= 3);
  CHECK_EQ(c.attribute(attr::Intensity).raw(n - 1), double((n - 1) % 2000));
  P cancel;
  cancel.cancel = true;
  cancel.reports = 1;
  bool cancelled = false;
  try {
    readXyz(tmp("big.txt"), cancel);
  } catch (const Cancelled&) {
    cancelled = true;
  }
  CHECK(cancelled);
}

TEST_CASE("separators that mix spaces, tabs and commas are one layout, not an error") {
  const char* variants[][2] = {
      {"mixed_in_row.xyz", "1, 2 3\n4 ,5\t6\n"},
      {"comma_then_blank.txt", "1,2,3\n4 5 6\n"},
      {"blank_then_comma.txt", "1 2 3\n4,5,6\n"},
      {"header_mixed.csv", "x, y z\n1,\t2 3\n4, 5, 6\n"},
      {"blank_then_comma_blank.txt", "1 2 3\n4, 5, 6\n"},  // same field count split at blanks: "4," "5," "6"
      {"tab_then_comma_blank.txt", "1\t2\t3\n4 ,5 , 6\n"},
      {"comma_then_inner_blank.csv", "1,2,3\n4 5,6\n"},
  };
  for (const auto& v : variants) {
    const PointCloud c = readText(v[0], v[1]);
    if (c.size() != 2) {
      dc3dcd::test::recordFailure(__FILE__, __LINE__, std::string(v[0]) + ": " + std::to_string(c.size()) + " points");
      continue;
    }
    CHECK_EQ(c.position(0), Eigen::Vector3d(1, 2, 3));
    CHECK_EQ(c.position(1), Eigen::Vector3d(4, 5, 6));
    CHECK(c.attributes().empty());
  }
  // Rows separated by spaces, tabs and bare commas, then by a comma and a space, with an attribute.
  const PointCloud every = readText("every_kind.xyz", "1 2 3 10\n4\t5\t6\t11\n7,8,9,12\n6.467, 13.431, 42.366, 13\n");
  REQUIRE(every.size() == 4);
  CHECK_NEAR(every.position(3).x(), 6.467, 1e-5);
  CHECK_NEAR(every.position(3).y(), 13.431, 1e-5);
  CHECK_NEAR(every.position(3).z(), 42.366, 1e-5);
  CHECK_EQ(every.attribute("scalar_4").value(3), 13.0);
  CHECK_EQ(every.position(2), Eigen::Vector3d(7, 8, 9));
  // An empty field between two commas is still a missing value, and a short row still short.
  CHECK_THROWS_WITH(readText("double_comma.csv", "1,2,3\n4,,6\n"), "line 2");
  CHECK_THROWS_WITH(readText("short_mixed.csv", "1,2,3\n4 5\n"), "line 2: expected 3 columns, found 2");
}
