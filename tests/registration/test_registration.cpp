// Registration helpers on small hand-made clouds: residual statistics, coverage, the vertical
// shift of a tilted ground plane, and the clear errors for pairs that cannot be registered.
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "registration/coverage.h"
#include "registration/epoch_registration.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// A gently tilted, slightly wavy ground of `side` x `sideY` metres (default square) at 1 point / m^2
// (jittered deterministically), lifted by `dz`, starting at x = `x0`.
PointCloud ground(double x0, double side, double dz, double sideY = 0) {
  PointCloud c;
  if (sideY <= 0) sideY = side;
  for (int i = 0; i < int(side); ++i)
    for (int j = 0; j < int(sideY); ++j) {
      const double x = x0 + i + 0.37 * std::sin(1.7 * j + i), y = j + 0.41 * std::cos(2.3 * i + j);
      c.appendPoint({500000.0 + x, 4800000.0 + y, 100.0 + 0.02 * x + 0.01 * y + 0.05 * std::sin(0.3 * x) + dz});
    }
  return c;
}

}  // namespace

TEST_CASE("residual statistics: median, NMAD and RMS") {
  const ResidualStats s = residualStats({1, 2, 3, 4, 100});
  CHECK(s.count == 5);
  CHECK_NEAR(s.median, 3.0, 1e-12);
  CHECK_NEAR(s.nmad, 1.4826 * 1.0, 1e-12);  // |r - 3| = 2 1 0 1 97 -> median 1
  CHECK_NEAR(s.rms, std::sqrt((1 + 4 + 9 + 16 + 10000) / 5.0), 1e-12);
  CHECK_NEAR(residualStats({1, 2, 3, 4}).median, 2.5, 1e-12);
  CHECK(residualStats({}).count == 0);
}

TEST_CASE("coverage: epoch-2 points beyond the radius of any epoch-1 point are uncovered") {
  // Epoch 1 covers x in [0, 40), epoch 2 x in [20, 80) (both y in [0, 40)): points beyond
  // x = 40 + 5 are uncovered.
  EpochPair pair(ground(0, 40, 0), ground(20, 60, 0, 40));
  const std::vector<std::uint8_t> cov = epoch2Coverage(pair, 5.0f);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < cov.size(); ++i) {
    const double x = pair.epoch2().position(i).x() - 500000.0;
    if (x < 43.0 && !cov[i]) ++wrong;   // within ~1 m of epoch 1's edge (jitter): covered
    if (x > 46.0 && cov[i]) ++wrong;    // 5 m beyond it and more: not covered
  }
  CHECK(wrong == 0);
  const std::size_t out = uncoveredCount(cov);
  CHECK(out > 34 * 40 && out < 37 * 40);
  const std::vector<float> masked = coveredOnly(std::vector<float>(cov.size(), 1.0f), cov);
  std::size_t nans = 0;
  for (float v : masked) nans += std::isnan(v);
  CHECK(nans == out);
  CHECK_THROWS_WITH(coveredOnly({1.0f}, cov), "coverage");
}

TEST_CASE("vertical registration finds the height offset of a tilted ground") {
  EpochPair pair(ground(0, 60, 0), ground(0.5, 60, -0.41));
  RegistrationOptions o;
  o.method = RegistrationMethod::Vertical;
  const RegistrationResult r = estimateRegistration(pair, o);
  CHECK(r.groundPoints1 > 3000);
  CHECK_NEAR(r.groundDzBefore.median, -0.41, 0.01);
  CHECK_NEAR(r.translation().z(), 0.41, 0.01);
  CHECK(std::abs(r.groundDzAfter.median) < 0.01);
  CHECK(r.groundDzAfter.rms < r.groundDzBefore.rms);
  EpochPair moved = pair;
  applyRegistration(moved, r);
  CHECK_NEAR(moved.epoch2().position(7).z() - pair.epoch2().position(7).z(), r.translation().z(), 1e-4);
  const nlohmann::json j = toJson(r);
  CHECK(j["method"] == "vertical");
  CHECK(j["transform"].size() == 4);
}

TEST_CASE("registration refuses epochs without common ground, naming them") {
  EpochPair pair(ground(0, 30, 0), ground(25, 30, 0), "a.las", "b.las");
  // Overlapping boxes, but the ground search radius of 0.01 m finds no epoch-1 ground near epoch 2.
  RegistrationOptions o;
  o.method = RegistrationMethod::Vertical;
  o.groundSearchRadius = 0.01;
  CHECK_THROWS_WITH(estimateRegistration(pair, o), "b.las");
  CHECK_THROWS_WITH(parseRegistrationMethod("ndt"), "--register: expected vertical, icp or gicp, found 'ndt'");
}

TEST_CASE("one validator of method names; the word after --register is its method unless it is a path or an option") {
  CHECK(registrationMethodNamed("vertical", "x") == RegistrationMethod::Vertical);
  CHECK(registrationMethodNamed("icp", "x") == RegistrationMethod::Icp);
  CHECK(registrationMethodNamed("gicp", "x") == RegistrationMethod::Gicp);
  CHECK_THROWS_WITH(registrationMethodNamed("GICP", "inputs.registration"),
                    "inputs.registration: expected vertical, icp or gicp, found 'GICP'");
  CHECK(isRegisterMethodWord("vertical"));
  CHECK(isRegisterMethodWord("ndt"));  // refused by name afterwards, not taken for an epoch
  CHECK(!isRegisterMethodWord("e1.las"));
  CHECK(!isRegisterMethodWord("tiles/"));
  CHECK(!isRegisterMethodWord("-o"));
  CHECK(!isRegisterMethodWord(""));
  // A folder of pairs named without '.' or '/' (train --register tiles) is an input, not a method.
  const std::string folder = "register_word_" + std::to_string(::getpid());
  std::filesystem::create_directory(folder);
  CHECK(!isRegisterMethodWord(folder));
  std::filesystem::remove(folder);
  CHECK(isRegisterMethodWord(folder));
}
