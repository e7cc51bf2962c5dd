#include <cmath>

#include "cloud/epoch_pair.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("float offsets keep centimetres at UTM coordinates") {
  PointCloud c;
  c.setOrigin({634000.0, 4831000.0, 0.0});
  c.appendPoint({634123.45, 4831987.66, 75.01});
  const Eigen::Vector3d p = c.position(0);
  CHECK_NEAR(p.x(), 634123.45, 1e-4);
  CHECK_NEAR(p.y(), 4831987.66, 1e-4);
  CHECK_NEAR(p.z(), 75.01, 1e-5);
  c.rebase({0, 0, 0});  // float32 of 4.8e6 has a 0.5 m step: rebasing far away must lose it
  CHECK(std::fabs(c.position(0).y() - 4831987.66) > 1e-3);
}

TEST_CASE("attributes: typed access, rounding, gather, subset") {
  PointCloud c;
  c.resize(3);
  auto* cls = c.add<std::uint8_t>(attr::Classification);
  cls[0] = 2;
  cls[1] = 6;
  cls[2] = 200;
  AttributeChannel& f = c.addAttribute({"height", ScalarType::Int16, "", 0.01, 100.0});
  f.setValue(1, 101.234);
  CHECK_NEAR(f.value(1), 101.23, 1e-9);
  CHECK_EQ(f.data<std::int16_t>()[1], std::int16_t(123));
  CHECK_THROWS_WITH(f.data<float>(), "int16");
  f.setRaw(0, 1e9);  // clamps to the type's range instead of wrapping
  CHECK_EQ(f.data<std::int16_t>()[0], std::int16_t(32767));
  PointCloud s = c.subset({2, 1});
  CHECK_EQ(s.size(), std::size_t(2));
  CHECK_EQ(s.attribute(attr::Classification).data<std::uint8_t>()[0], std::uint8_t(200));
  CHECK_NEAR(s.attribute("height").value(1), 101.23, 1e-9);
  CHECK_THROWS_WITH(c.attribute("nope"), "nope");
}

TEST_CASE("addAttributes is addAttribute for each, in order, also for 65 k channels") {
  PointCloud c;
  c.resize(2);
  c.add<std::uint8_t>("kept")[1] = 7;
  c.add<std::uint8_t>("retyped")[1] = 9;
  std::vector<AttributeInfo> infos{{"kept", ScalarType::UInt8, ""}, {"retyped", ScalarType::Float32, ""}};
  for (int k = 0; k < 65000; ++k) infos.push_back({"extra_bytes_" + std::to_string(k), ScalarType::UInt8, ""});
  infos.push_back({"extra_bytes_5", ScalarType::UInt8, ""});  // a repeat: one channel, as addAttribute
  c.addAttributes(infos);
  REQUIRE(c.attributes().size() == std::size_t(2 + 65000));
  CHECK_EQ(c.attribute("kept").data<std::uint8_t>()[1], std::uint8_t(7));  // same type: kept
  CHECK(c.attribute("retyped").type() == ScalarType::Float32);              // other type: replaced
  CHECK_EQ(c.attribute("retyped").value(1), 0.0);
  CHECK_EQ(c.attributes()[2].name(), std::string("extra_bytes_0"));
  CHECK_EQ(c.attributes().back().name(), std::string("extra_bytes_64999"));
  CHECK_EQ(c.attribute("extra_bytes_64999").size(), std::size_t(2));
}

TEST_CASE("epoch pair shares one origin and rejects disjoint epochs") {
  PointCloud a, b;
  a.setOrigin({500000, 5000000, 0});
  b.setOrigin({500100, 5000100, 0});
  a.appendPoint({500000.5, 5000000.5, 10});
  a.appendPoint({500200, 5000200, 12});
  b.appendPoint({500150.25, 5000150.75, 11});
  EpochPair pair(a, b, "a.las", "b.las");
  CHECK((pair.epoch1().origin() - pair.epoch2().origin()).norm() == 0);
  CHECK_NEAR(pair.epoch2().position(0).x(), 500150.25, 1e-6);
  PointCloud far;
  far.appendPoint({10, 10, 0});
  CHECK_THROWS_WITH(EpochPair(a, far, "a.las", "far.las"), "do not overlap");
  CHECK_THROWS_WITH(EpochPair(a, PointCloud(), "a.las", "empty.las"), "empty.las: the epoch has no points");
}

TEST_CASE("non-finite coordinates are reported with the point index") {
  PointCloud c;
  c.appendPoint({1, 2, 3});
  c.appendPoint({1, std::nan(""), 3});
  CHECK_THROWS_WITH(c.checkFinite("x.ply"), "x.ply: point 1 has a non-finite y");
}

TEST_CASE("seeded generator is reproducible and uniform draws stay in range") {
  Rng a(deriveSeed(7, 1)), b(deriveSeed(7, 1)), c(deriveSeed(7, 2));
  CHECK_EQ(a(), b());
  CHECK(a() != c());
  double sum = 0;
  for (int i = 0; i < 10000; ++i) {
    const double u = uniform01(a);
    REQUIRE(u >= 0 && u < 1);
    sum += u;
    REQUIRE(uniformIndex(a, 7) < 7);
  }
  CHECK_NEAR(sum / 10000, 0.5, 0.02);
}
