// `--convention pdal` (PDAL's filters.m3c2, filters/M3C2Filter.cpp) against ours on a small exact
// pair: a flat epoch 1, epoch 2 the same surface 0.25 m higher where it is dense and one or two
// points elsewhere. The conventions must agree on the cylinder (boundary points counted by both),
// the normal (epoch 1, +z), the mean distance and the LoD where both epochs have >= 3 points,
// and differ exactly where PDAL's min_points = 1 gives a LoD from one or two points.
#include <cmath>

#include "baselines/m3c2.h"
#include "common/error.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

constexpr double kStep = 0.125;  // exact in binary: positions, radii and distances stay exact

PointCloud grid(double x0, double x1, double y0, double y1, double z) {
  PointCloud c;
  for (double x = x0; x <= x1; x += kStep)
    for (double y = y0; y <= y1; y += kStep) c.appendPoint({x, y, z});
  return c;
}

EpochPair pair() {
  PointCloud e2 = grid(-3, 2, -3, 5, 0.25);
  e2.appendPoint({4, 0, 0.25});  // two points in the cylinder of core (4, 0)
  e2.appendPoint({4.125, 0, 0.375});
  e2.appendPoint({4, 3, 0.25});  // one point in the cylinder of core (4, 3)
  return EpochPair(grid(-3, 6, -3, 5, 0), std::move(e2));
}

M3C2Options options() {
  M3C2Options o;
  o.normalRadius = 0.5;
  o.cylinderRadius = 0.5;
  o.cylinderHalfLength = 1.0;
  return o;
}

PointCloud cores(const EpochPair& p, std::initializer_list<Eigen::Vector3d> at) {
  PointCloud c;
  c.setOrigin(p.origin());
  for (const auto& a : at) c.appendPoint(a);
  return c;
}

}  // namespace

TEST_CASE("PDAL convention: same cylinder (boundary inclusive), normal, distance and LoD where n >= 3") {
  const EpochPair p = pair();
  M3C2Options pdal = options();
  applyM3C2Convention(pdal, M3C2Convention::Pdal);
  CHECK_EQ(pdal.minPointsForLoD, std::size_t(1));
  PointCloud c;
  c.setOrigin(p.origin());
  for (double x = -1; x <= 1; x += 0.5)
    for (double y = -1; y <= 1; y += 0.5) c.appendPoint({x, y, 0});
  const M3C2Result ours = computeM3C2(p, c, options()), theirs = computeM3C2(p, c, pdal);
  for (std::size_t i = 0; i < c.size(); ++i) {
    // i² + j² <= 16 on the 0.125 m lattice: 49 points, 4 of them exactly on the 0.5 m radius.
    CHECK_EQ(ours.n1[i], std::uint32_t(49));
    CHECK_EQ(theirs.n1[i], std::uint32_t(49));
    CHECK_EQ(ours.n2[i], theirs.n2[i]);
    CHECK_EQ(ours.normal[3 * i + 2], 1.0f);  // from epoch 1 in both, flipped up
    CHECK_EQ(ours.normal[3 * i + 2], theirs.normal[3 * i + 2]);
    CHECK_EQ(ours.distance[i], 0.25f);
    CHECK_EQ(ours.distance[i], theirs.distance[i]);
    CHECK_EQ(ours.lod[i], theirs.lod[i]);
    CHECK_EQ(ours.significant[i], theirs.significant[i]);
  }
}

TEST_CASE("PDAL convention: a LoD and a significance from one or two points, where ours has none") {
  const EpochPair p = pair();
  M3C2Options pdal = options();
  applyM3C2Convention(pdal, M3C2Convention::Pdal);
  const PointCloud c = cores(p, {{4, 0, 0}, {4, 3, 0}});
  const M3C2Result ours = computeM3C2(p, c, options()), theirs = computeM3C2(p, c, pdal);
  // Two epoch-2 points at 0.25 and 0.375 m: mean 0.3125, population deviation 0.0625.
  CHECK_EQ(ours.n2[0], std::uint32_t(2));
  CHECK_EQ(ours.distance[0], 0.3125f);
  CHECK_EQ(theirs.distance[0], 0.3125f);
  CHECK(std::isnan(ours.lod[0]));
  CHECK_EQ(ours.significant[0], std::uint8_t(0));
  CHECK_NEAR(theirs.lod[0], 1.96 * 0.0625 / std::sqrt(2.0), 1e-6);
  CHECK_EQ(theirs.significant[0], std::uint8_t(1));
  // One point: spread 0, so PDAL's LoD is 1.96 × reg_error = 0 and any change is significant.
  CHECK_EQ(ours.n2[1], std::uint32_t(1));
  CHECK(std::isnan(ours.lod[1]));
  CHECK_EQ(theirs.lod[1], 0.0f);
  CHECK_EQ(theirs.significant[1], std::uint8_t(1));
  CHECK_EQ(ours.noLoDCount, std::size_t(2));
  CHECK_EQ(theirs.noLoDCount, std::size_t(0));
  // Neither invents data where a cylinder is empty (PDAL would leave 0 there).
  const M3C2Result empty = computeM3C2(p, cores(p, {{5, -2, 0}}), pdal);
  CHECK(std::isnan(empty.distance[0]));
}

TEST_CASE("PDAL convention: options it has no equivalent for are refused; PDAL's dimension names") {
  M3C2Options o = options();
  o.normalSource = M3C2NormalSource::Epoch2;
  CHECK_THROWS_WITH(applyM3C2Convention(o, M3C2Convention::Pdal), "normals from epoch 2");
  o = options();
  o.statistic = M3C2Statistic::Median;
  CHECK_THROWS_WITH(applyM3C2Convention(o, M3C2Convention::Pdal), "median");
  o = options();
  o.orientation = M3C2Orientation::Vertical;
  CHECK_THROWS_WITH(applyM3C2Convention(o, M3C2Convention::Pdal), "orientation");
  o = options();
  applyM3C2Convention(o, M3C2Convention::Dc3dcd);
  CHECK_EQ(o.minPointsForLoD, std::size_t(3));

  const EpochPair p = pair();
  PointCloud c = cores(p, {{0, 0, 0}});
  const M3C2Result r = computeM3C2(p, c, options());
  addM3C2Channels(c, r, M3C2Convention::Pdal);
  for (const char* name : {"m3c2_distance", "m3c2_uncertainty", "m3c2_significant", "m3c2_std_dev1",
                           "m3c2_std_dev2", "m3c2_count1", "m3c2_count2"})
    CHECK(c.has(name));
  CHECK(!c.has(attr::M3C2Lod));
  CHECK_EQ(c.attribute("m3c2_count1").value(0), 49.0);
}
