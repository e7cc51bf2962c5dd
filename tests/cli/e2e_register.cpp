// Registration end to end: a simulated city pair whose epoch 2 was moved by a known rigid motion
// (0.4 m up, 1.5 m in x, 0.05 deg about z) must be moved back within 2 cm and 0.01 deg, in the
// library and through `dc3dcd register`; distances and coverage on the command line.
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "io/cloud_io.h"
#include "registration/coverage.h"
#include "registration/epoch_registration.h"
#include "sim/city_simulator.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

// The motion applied to epoch 2 (about the pair's origin).
Eigen::Matrix4d knownMotion() {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.05 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.block<3, 1>(0, 3) = Eigen::Vector3d(1.5, 0.0, 0.4);
  return m;
}

void move(PointCloud& cloud, const Eigen::Matrix4d& m) {
  float* xyz = cloud.positions();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = m.block<3, 3>(0, 0) * Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]) +
                              m.block<3, 1>(0, 3);
    for (int c = 0; c < 3; ++c) xyz[3 * i + c] = float(p[c]);
  }
}

// The simulated pair (150 m tile), with epoch 2 moved; `original` receives the unmoved epoch 2.
EpochPair movedPair(PointCloud* original = nullptr) {
  CitySimOptions o;
  o.size = 150;
  SimulatedPair sim = simulateCityPair(o);
  EpochPair pair(std::move(sim.epoch1), std::move(sim.epoch2));
  if (original) *original = pair.epoch2();
  move(pair.epoch2(), knownMotion());
  return pair;
}

double rotationZDegrees(const Eigen::Matrix4d& m) { return std::atan2(m(1, 0), m(0, 0)) * 180.0 / M_PI; }

}  // namespace

TEST_CASE("gicp recovers a known shift and rotation of a simulated epoch") {
  if (!fullRegistrationAvailable()) return;  // vertical only: covered below
  const EpochPair pair = movedPair();
  RegistrationOptions o;
  o.method = RegistrationMethod::Gicp;
  const RegistrationResult r = estimateRegistration(pair, o);
  const Eigen::Matrix4d expected = knownMotion().inverse();
  const Eigen::Vector3d dt = r.translation() - expected.block<3, 1>(0, 3);
  std::printf("gicp: translation error %.4f %.4f %.4f m, rotation z error %.5f deg, ground dz %.3f -> %.3f m\n", dt.x(),
              dt.y(), dt.z(), rotationZDegrees(r.transform) - rotationZDegrees(expected), r.groundDzBefore.median,
              r.groundDzAfter.median);
  CHECK(r.converged);
  CHECK(dt.norm() < 0.02);
  CHECK(std::abs(rotationZDegrees(r.transform) - rotationZDegrees(expected)) < 0.01);
  CHECK(std::abs(r.rotationDegrees().x()) < 0.01);
  CHECK(std::abs(r.rotationDegrees().y()) < 0.01);
  CHECK(std::abs(r.groundDzBefore.median - 0.4) < 0.05);
  CHECK(std::abs(r.groundDzAfter.median) < 0.02);
  CHECK(r.planeAfter.rms < r.planeBefore.rms);
}

TEST_CASE("vertical registration removes the height offset only") {
  const EpochPair pair = movedPair();
  RegistrationOptions o;
  o.method = RegistrationMethod::Vertical;
  const RegistrationResult r = estimateRegistration(pair, o);
  CHECK(std::abs(r.translation().z() + 0.4) < 0.03);
  CHECK(r.translation().x() == 0.0);
  CHECK((r.transform.block<3, 3>(0, 0).isIdentity()));
  CHECK(std::abs(r.groundDzAfter.median) < 0.03);
  CHECK(std::abs(groundOffset(pair).median - 0.4) < 0.05);
}

TEST_CASE("dc3dcd register writes the aligned epoch, its coverage and the run record") {
  PointCloud original;
  EpochPair pair = movedPair(&original);
  const std::string dir = tempDir();
  writeCloud(pair.epoch1(), dir + "/e1.las");
  writeCloud(pair.epoch2(), dir + "/e2_moved.las");
  const std::string method = fullRegistrationAvailable() ? "gicp" : "vertical";
  const CliResult r = runCli("--quiet register " + dir + "/e1.las " + dir + "/e2_moved.las -o " + dir +
                             "/e2_aligned.las --method " + method);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("translation") != std::string::npos);
  const nlohmann::json record = nlohmann::json::parse(slurp(dir + "/e2_aligned.json"));
  CHECK(record["config"]["registration"]["method"] == method);
  CHECK(record["config"]["registration"]["ground_dz_after"]["median_m"].get<double>() < 0.03);
  const PointCloud aligned = readCloud(dir + "/e2_aligned.las");
  REQUIRE(aligned.size() == original.size());
  REQUIRE(aligned.has(attr::Coverage));
  double worst = 0;
  for (std::size_t i = 0; i < aligned.size(); i += 97) {
    const double dz = std::abs(aligned.position(i).z() - original.position(i).z());
    worst = std::max(worst, dz);
  }
  CHECK(worst < 0.05);
  if (method == "gicp") {
    double worstXY = 0;
    for (std::size_t i = 0; i < aligned.size(); i += 97)
      worstXY = std::max(worstXY, (aligned.position(i) - original.position(i)).head<2>().norm());
    CHECK(worstXY < 0.05);
  }
}

TEST_CASE("dc3dcd register refuses a bad method and a missing output") {
  const std::string dir = simulatedPairDir(3, 60);
  CHECK(runCli("register " + dir + "/epoch1.las " + dir + "/epoch2.las -o " + tempDir() + "/x.las --method ndt").code == 2);
  CHECK(runCli("register " + dir + "/epoch1.las " + dir + "/epoch2.las").code == 2);
}
