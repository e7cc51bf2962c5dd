// Our LAS files as an independent reader sees them: copc.js (PDAL authors, npm "copc") via
// tests/io/js/read_las.mjs (support/copc_reader.h). Without node or node_modules the cases print
// skipped (CTest's skip status), unless CI=true, where they fail.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/log.h"
#include "copc_reader.h"
#include "io/las.h"
#include "test_las_util.h"

using namespace dc3dcd;
using namespace lastest;

namespace {

using test::copcView;
using test::haveCopc;

// Count, scale/offset, header bounds and the first points' coordinates and classes.
void checkAgainstCopc(const PointCloud& ours, const std::string& file, int minor, int pf) {
  const nlohmann::json v = copcView(file, 5);
  const PointCloud back = readLas(file);
  CHECK_EQ(v["version"].get<std::string>(), "1." + std::to_string(minor));
  CHECK_EQ(v["pointFormat"].get<int>(), pf);
  CHECK_EQ(v["pointCount"].get<std::size_t>(), ours.size());
  const Box3d box = pointBounds(ours);
  for (int d = 0; d < 3; ++d) {
    CHECK_EQ(v["scale"][d].get<double>(), back.header().scale[d]);
    CHECK_EQ(v["offset"][d].get<double>(), back.header().offset[d]);
    const double tol = positionTolerance(ours, back.header().scale[d]);
    CHECK_NEAR(v["min"][d].get<double>(), box.min[d], tol);
    CHECK_NEAR(v["max"][d].get<double>(), box.max[d], tol);
  }
  const auto* cls = ours.attribute(attr::Classification).data<std::uint8_t>();
  const char* axes[] = {"X", "Y", "Z"};
  for (std::size_t i = 0; i < v["points"].size(); ++i) {
    const auto& p = v["points"][i];
    for (int d = 0; d < 3; ++d)
      CHECK_NEAR(p[axes[d]].get<double>(), ours.position(i)[d], positionTolerance(ours, back.header().scale[d]));
    CHECK_EQ(p["Classification"].get<int>(), int(cls[i]));
  }
}

}  // namespace

TEST_CASE("copc.js reads our LAS 1.2 PF 3") {
  if (!haveCopc()) return;
  setLogLevel(LogLevel::Error);
  const PointCloud c = readLas(ioDir() + "pdal__1.2-with-color.las");
  const std::string out = test::tempDir() + "/pf3.las";
  writeLas(c, out);
  checkAgainstCopc(c, out, 2, 3);
}

TEST_CASE("copc.js reads our LAS 1.4 PF 6 with class 200 and extra bytes") {
  if (!haveCopc()) return;
  setLogLevel(LogLevel::Error);
  PointCloud c = readLas(test::sharedDir() + "/data/real/toronto-ttp/ttp_2015.las");  // 1.2 PF1
  auto* cls = c.attribute(attr::Classification).data<std::uint8_t>();
  for (std::size_t i = 0; i < c.size(); i += 2) cls[i] = 200;
  AttributeChannel& cluster = c.addAttribute({attr::ClusterId, ScalarType::UInt16, "cluster", 1.0, 0.0, 65535.0});
  AttributeChannel& height = c.addAttribute({"height_cm", ScalarType::Int16, "scaled height", 0.01, 100.0});
  AttributeChannel& conf = c.addAttribute({"label_confidence", ScalarType::Float32, "confidence"});
  for (std::size_t i = 0; i < c.size(); ++i) {
    cluster.setRaw(i, double(i % 1000));
    height.setValue(i, c.position(i).z());
    conf.setRaw(i, 0.001 * double(i % 1000));
  }
  const std::string out = test::tempDir() + "/pf6.las";
  writeLas(c, out);
  checkAgainstCopc(c, out, 4, 6);
  const nlohmann::json v = copcView(out, 5);
  REQUIRE(v["extraBytes"].size() == 3);
  CHECK_EQ(v["extraBytes"][1]["name"].get<std::string>(), "height_cm");
  CHECK_EQ(v["extraBytes"][1]["scale"].get<double>(), 0.01);
  CHECK_EQ(v["extraBytes"][1]["offset"].get<double>(), 100.0);
  for (std::size_t i = 0; i < v["points"].size(); ++i) {
    const auto& p = v["points"][i];
    CHECK_EQ(p[attr::ClusterId].get<double>(), cluster.raw(i));
    CHECK_NEAR(p["height_cm"].get<double>(), height.value(i), 1e-9);
    CHECK_NEAR(p["label_confidence"].get<double>(), conf.raw(i), 1e-7);
  }
}
