// `dc3dcd distance m3c2 --convention pdal` on the real Toronto pair (../shared/data/real/toronto-ttp,
// PDAL's default radii: normal 2 m, cylinder 2 m, half-length 5 m) against numbers derived here,
// by brute force, from PDAL's definition of filters.m3c2 (baselines/m3c2.h, M3C2Convention):
//   normal    = least-variance direction (SVD of the centred points) of the epoch-1 points
//               strictly within the normal radius, z >= 0; none (zero) for fewer than 3 points,
//               and then every point within the cylinder radius counts, at 0;
//   cylinder  = every point of an epoch with |t| <= half-length and distance to the axis <=
//               radius, t its signed position along the normal from the core;
//   distance  = mean t2 − mean t1, spreads the population deviations, LoD95 = 1.96 ·
//               sqrt(σ1²/n1 + σ2²/n2), no data where a cylinder is empty;
//   cores     = the epoch-1 points (the CLI's default for the convention).
// Every 211th epoch-1 point is checked (426 cores). The default convention on the same cores is
// measured against the same numbers and printed: it differs where PDAL's zero normal applies.
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "cli_runner.h"
#include "io/cloud_io.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

constexpr double kNormalRadius = 2, kCylinderRadius = 2, kHalfLength = 5;

struct Definition {
  bool data = false;
  double distance = 0, lod = 0;
  std::size_t n1 = 0, n2 = 0;
};

// Positions in the pair's frame (what the engine reads), in double.
std::vector<Eigen::Vector3d> framePositions(const PointCloud& c) {
  std::vector<Eigen::Vector3d> p(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    p[i] = Eigen::Vector3d(c.positions()[3 * i], c.positions()[3 * i + 1], c.positions()[3 * i + 2]);
  return p;
}

Eigen::Vector3d leastVarianceDirection(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& core) {
  std::vector<Eigen::Vector3d> near;
  for (const auto& p : points)
    if ((p - core).squaredNorm() < kNormalRadius * kNormalRadius) near.push_back(p);
  if (near.size() < 3) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : near) mean += p;
  mean /= double(near.size());
  Eigen::MatrixXd centred(near.size(), 3);
  for (std::size_t k = 0; k < near.size(); ++k) centred.row(Eigen::Index(k)) = (near[k] - mean).transpose();
  Eigen::Vector3d n = Eigen::JacobiSVD<Eigen::MatrixXd>(centred, Eigen::ComputeThinV).matrixV().col(2);
  return n.z() < 0 ? Eigen::Vector3d(-n) : n;
}

// Mean and population variance of the axial positions of the points inside the cylinder.
void cylinder(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& core, const Eigen::Vector3d& n,
              std::size_t& count, double& mean, double& variance) {
  std::vector<double> t;
  for (const auto& p : points) {
    const Eigen::Vector3d v = p - core;
    const double along = v.dot(n);
    if (std::fabs(along) <= kHalfLength && (v - along * n).squaredNorm() <= kCylinderRadius * kCylinderRadius)
      t.push_back(along);
  }
  count = t.size();
  mean = variance = 0;
  for (double x : t) mean += x;
  if (!t.empty()) mean /= double(t.size());
  for (double x : t) variance += (x - mean) * (x - mean);
  if (!t.empty()) variance /= double(t.size());
}

Definition pdalDefinition(const std::vector<Eigen::Vector3d>& e1, const std::vector<Eigen::Vector3d>& e2,
                          const Eigen::Vector3d& core) {
  const Eigen::Vector3d n = leastVarianceDirection(e1, core);
  Definition d;
  double m1, v1, m2, v2;
  cylinder(e1, core, n, d.n1, m1, v1);
  cylinder(e2, core, n, d.n2, m2, v2);
  d.data = d.n1 > 0 && d.n2 > 0;
  d.distance = m2 - m1;
  d.lod = 1.96 * std::sqrt(v1 / double(d.n1) + v2 / double(d.n2));
  return d;
}

const std::string kPair = "/data/real/toronto-ttp/";

}  // namespace

TEST_CASE("distance m3c2 --convention pdal on the Toronto pair: the definition's numbers at every core checked") {
  const std::string e1 = sharedDir() + kPair + "ttp_2015.las", e2 = sharedDir() + kPair + "ttp_2023.las";
  const std::string t = tempDir();
  const std::string radii = " --normal-radius 2 --cylinder-radius 2 --cylinder-half-length 5 --offset-warning 0 ";
  const CliResult pdal = runCli("--quiet distance m3c2 " + e1 + " " + e2 + radii + "--convention pdal -o " + t + "/pdal.las");
  REQUIRE(pdal.code == 0);
  // The default convention on the same cores (epoch 1 as the core file).
  const CliResult ours = runCli("--quiet distance m3c2 " + e1 + " " + e2 + radii + "--core " + e1 + " -o " + t + "/ours.las");
  REQUIRE(ours.code == 0);

  const EpochPair pair = loadEpochPair(e1, e2);
  const std::vector<Eigen::Vector3d> p1 = framePositions(pair.epoch1()), p2 = framePositions(pair.epoch2());
  const PointCloud outPdal = readCloud(t + "/pdal.las"), outOurs = readCloud(t + "/ours.las");
  REQUIRE(outPdal.size() == p1.size());  // every epoch-1 point is a core
  REQUIRE(outOurs.size() == p1.size());
  const auto& dist = outPdal.attribute("m3c2_distance");
  const auto& lod = outPdal.attribute("m3c2_uncertainty");
  const auto& n1 = outPdal.attribute("m3c2_count1");
  const auto& n2 = outPdal.attribute("m3c2_count2");
  const auto& ourDist = outOurs.attribute("m3c2_distance");

  std::size_t checked = 0, withData = 0, pdalWithin2cm = 0, oursWithin2cm = 0, oursNoData = 0, sameCounts = 0;
  double worst = 0, worstLod = 0;
  for (std::size_t i = 0; i < p1.size(); i += 211) {
    ++checked;
    const Definition d = pdalDefinition(p1, p2, p1[i]);
    if (std::size_t(n1.value(i)) == d.n1 && std::size_t(n2.value(i)) == d.n2) ++sameCounts;
    if (!d.data) {
      CHECK(std::isnan(dist.value(i)));  // no data: NaN (PDAL leaves its zeros)
      continue;
    }
    ++withData;
    const double e = std::fabs(dist.value(i) - d.distance);
    worst = std::max(worst, e);
    worstLod = std::max(worstLod, std::fabs(lod.value(i) - d.lod));
    pdalWithin2cm += e <= 0.02;
    oursWithin2cm += std::fabs(ourDist.value(i) - d.distance) <= 0.02;  // NaN counts as outside
    oursNoData += std::isnan(ourDist.value(i));
  }
  std::printf("M3C2 on ttp_2015/ttp_2023, %zu epoch-1 cores (%zu with data): --convention pdal %zu within 2 cm of "
              "the definition (max |d - def| %.2e m, max |LoD - def| %.2e m, counts equal at %zu); default "
              "convention %zu within 2 cm, %zu without a value (no normal)\n",
              checked, withData, pdalWithin2cm, worst, worstLod, sameCounts, oursWithin2cm, oursNoData);
  CHECK(checked > 400);
  CHECK(withData > 300);
  CHECK_EQ(sameCounts, checked);
  CHECK_EQ(pdalWithin2cm, withData);
  CHECK(worst < 1e-4);
  CHECK(worstLod < 1e-4);
}
