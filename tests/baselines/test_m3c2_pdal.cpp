// `--convention pdal` (PDAL's filters.m3c2, filters/M3C2Filter.cpp) against ours on small exact
// pairs (coordinates on a 0.125 m lattice: positions, radii and distances stay exact): a flat
// epoch 1, epoch 2 the same surface 0.25 m higher where it is dense and one or two points
// elsewhere. The conventions must agree on the cylinder (boundary points counted by both), the
// normal (epoch 1, +z), the mean distance and the LoD where both epochs have >= 3 points, and
// differ exactly where PDAL's rules differ: min_points = 1 (a LoD from one or two points, and no
// result at all below min_points), a normal sphere that excludes its boundary, and the zero
// normal of fewer than 3 neighbours (a sphere, distance 0). The real-pair check against the
// definition is tests/cli/e2e_m3c2_pdal.cpp.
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

TEST_CASE("PDAL convention: the normal sphere excludes its boundary; fewer than 3 neighbours: a sphere, distance 0") {
  // Core (0, 0, 0), normal radius 0.5: epoch 1 holds it, (0.25, 0, 0) and a third point either
  // exactly on the sphere, (0, 0.5, 0), or just inside, (0, 0.375, 0). Epoch 2 is 0.25 m higher.
  for (double third : {0.5, 0.375}) {
    PointCloud e1, e2;
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.25, 0, 0), Eigen::Vector3d(0, third, 0)}) {
      e1.appendPoint(p);
      e2.appendPoint(p + Eigen::Vector3d(0, 0, 0.25));
    }
    const EpochPair p(std::move(e1), std::move(e2));
    M3C2Options pdal = options();
    applyM3C2Convention(pdal, M3C2Convention::Pdal);
    const PointCloud c = cores(p, {{0, 0, 0}});
    const M3C2Result ours = computeM3C2(p, c, options()), theirs = computeM3C2(p, c, pdal);
    // Ours counts the boundary point: a normal from 3 points, +z, and the 0.25 m rise.
    CHECK_EQ(ours.normal[2], 1.0f);
    CHECK_EQ(ours.distance[0], 0.25f);
    CHECK_EQ(ours.n1[0], std::uint32_t(3));
    if (third == 0.5) {
      // PDAL's d² < r² leaves 2 neighbours: a zero normal, so every point within the cylinder
      // radius of the core counts, each at 0 along it (epoch 2's third point, 0.56 m away, not).
      CHECK_EQ(theirs.degenerateNormalCount, std::size_t(1));
      CHECK_EQ(theirs.normal[0], 0.0f);
      CHECK_EQ(theirs.normal[2], 0.0f);
      CHECK_EQ(theirs.n1[0], std::uint32_t(3));
      CHECK_EQ(theirs.n2[0], std::uint32_t(2));
      CHECK_EQ(theirs.distance[0], 0.0f);
      CHECK_EQ(theirs.std1[0], 0.0f);
      CHECK_EQ(theirs.lod[0], 0.0f);
      CHECK_EQ(theirs.significant[0], std::uint8_t(0));
      CHECK_EQ(theirs.noNormalCount, std::size_t(0));
    } else {
      CHECK_EQ(theirs.degenerateNormalCount, std::size_t(0));
      CHECK_EQ(theirs.normal[2], 1.0f);
      CHECK_EQ(theirs.distance[0], 0.25f);
      CHECK_EQ(theirs.n2[0], std::uint32_t(3));
    }
  }
}

TEST_CASE("PDAL convention: cylinder boundaries inclusive at the radius and the half-length, nothing past them") {
  // Radius 0.625 = 5/8, so that (3/8, 4/8) lies exactly on the rim; half-length 1.
  const double r = 0.625, eps = 1.0 / 1024;  // all exact in float at these magnitudes
  auto disc = [&] {
    std::size_t n = 0;
    for (double x = -r; x <= r; x += kStep)
      for (double y = -r; y <= r; y += kStep) n += x * x + y * y <= r * r;
    return n;
  };
  PointCloud e2 = grid(-1, 1, -1, 1, 0.25);
  std::size_t inside = disc();
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(r, 0, 1.0), Eigen::Vector3d(0, -r, -1.0),
                                   Eigen::Vector3d(0.375, 0.5, 0.75), Eigen::Vector3d(0, 0, 1.0)})
    e2.appendPoint(q), ++inside;
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(r + eps, 0, 0.5), Eigen::Vector3d(0, 0, 1.0 + eps),
                                   Eigen::Vector3d(0, 0, -1.0 - eps), Eigen::Vector3d(0.375, 0.5 + eps, 0)})
    e2.appendPoint(q);
  const EpochPair p(grid(-3, 3, -3, 3, 0), std::move(e2));
  M3C2Options pdal = options();
  pdal.cylinderRadius = r;
  applyM3C2Convention(pdal, M3C2Convention::Pdal);
  const M3C2Result m = computeM3C2(p, cores(p, {{0, 0, 0}}), pdal);
  REQUIRE(m.normal[0] == 0.0f && m.normal[1] == 0.0f && m.normal[2] == 1.0f);  // exact axis, exact boundaries
  CHECK_EQ(m.n2[0], std::uint32_t(inside));
  CHECK_EQ(m.n1[0], std::uint32_t(disc()));
}

TEST_CASE("PDAL convention: min_points gates the whole result (no distance), where ours keeps the distance") {
  const EpochPair p = pair();
  M3C2Options pdal = options();
  applyM3C2Convention(pdal, M3C2Convention::Pdal);
  pdal.minPointsForLoD = 3;  // PDAL's min_points 3
  M3C2Options ours = options();
  const PointCloud c = cores(p, {{4, 0, 0}, {0, 0, 0}});
  const M3C2Result a = computeM3C2(p, c, pdal), b = computeM3C2(p, c, ours);
  CHECK(std::isnan(a.distance[0]) && std::isnan(a.lod[0]));  // 2 epoch-2 points < 3: PDAL writes nothing
  CHECK_EQ(b.distance[0], 0.3125f);                           // ours: the distance, no LoD
  CHECK_EQ(a.n2[0], std::uint32_t(2));
  CHECK_EQ(a.noLoDCount, std::size_t(1));
  CHECK_EQ(a.distance[1], 0.25f);  // enough points: the same as ours
  CHECK_EQ(a.distance[1], b.distance[1]);

  // Options set after the convention that it has no equivalent for are refused at compute time.
  pdal.normalSource = M3C2NormalSource::Both;
  CHECK_THROWS_WITH(computeM3C2(p, c, pdal), "normals from epoch 2");
}
