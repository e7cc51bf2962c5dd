// `dc3dcd simulate --vary SEED` and the survey and city options through the binary: what was drawn
// is in simulation.json and the log, explicit options win over the draw, the same vary seed gives
// the same files, --target-points sizes the tile, bad values name the option and exit 2.
#include <nlohmann/json.hpp>

#include "cli_runner.h"

using namespace dc3dcd::test;

namespace {

nlohmann::json simulationJson(const std::string& dir) {
  return nlohmann::json::parse(slurp(dir + "/simulation.json"), nullptr, false);
}

}  // namespace

TEST_CASE("simulate --vary: drawn parameters recorded and logged, explicit ones kept, deterministic") {
  const std::string t = tempDir();
  const std::string args = "simulate --vary 3 --size 60 --density1 2 --cross-heading2 none";
  const CliResult r = runCli(args + " -o " + t + "/a");
  REQUIRE(r.code == 0);
  const nlohmann::json j = simulationJson(t + "/a");
  REQUIRE(j.is_object());
  const nlohmann::json& c = j["config"];
  CHECK_EQ(c.value("density1", 0.0), 2.0);      // given: kept
  CHECK(c["cross_heading2_deg"].is_null());      // given as none: no cross strips
  CHECK_EQ(c.value("vary_seed", 0), 3);
  CHECK(c.value("altitude1_m", 0.0) != 500.0);   // drawn
  CHECK(c.value("max_building_height_m", 0.0) != 30.0);
  CHECK(c["heading1_deg"].is_number());          // the heading flown, not "from the seed"
  CHECK_EQ(c.value("edge_changes", false), true);
  const std::string description = j.value("description", std::string());
  CHECK(description.find("drawn by --vary 3") != std::string::npos);
  CHECK(description.find("--density1 2 ") != std::string::npos);
  CHECK(r.err.find("survey 1: --density1 2") != std::string::npos);  // the log names them too

  REQUIRE(runCli("--quiet " + args + " -o " + t + "/b").code == 0);
  CHECK(slurp(t + "/a/pointCloud1.ply") == slurp(t + "/b/pointCloud1.ply"));
  REQUIRE(runCli("--quiet simulate --vary 4 --size 60 -o " + t + "/c").code == 0);
  CHECK(slurp(t + "/a/pointCloud1.ply") != slurp(t + "/c/pointCloud1.ply"));
  // Without --vary, the options as given (a heading may be left to the seed by name).
  REQUIRE(runCli("--quiet simulate --size 40 --heading1 seed --side-lap2 0.3 -o " + t + "/d").code == 0);
  CHECK_EQ(simulationJson(t + "/d")["config"].value("side_lap2", 0.0), 0.3);
}

TEST_CASE("simulate --target-points: the tile sized for the epoch-2 points asked") {
  const std::string d = tempDir() + "/target";
  REQUIRE(runCli("--quiet simulate --vary 2 --target-points 20000 -o " + d).code == 0);
  const nlohmann::json j = simulationJson(d);
  const double points = j["points"][1].get<double>();
  CHECK(std::fabs(points / 20000 - 1) < 0.15);
  CHECK(j["config"].value("size_m", 0.0) != 200.0);
  CHECK(j.value("description", std::string()).find("--target-points 2e+04") != std::string::npos);
}

TEST_CASE("simulate: a value out of range or not a number is refused naming the option, exit 2") {
  const std::string t = tempDir();
  for (const char* bad : {"--side-lap1 0.9", "--scan-angle2 60", "--foliage1 0", "--jitter2 -0.1", "--heading1 abc",
                          "--target-points 10"}) {
    const CliResult r = runCli(std::string("simulate --size 40 ") + bad + " -o " + t + "/bad");
    CHECK_EQ(r.code, 2);
    CHECK(r.errLines() <= 2);  // the parser adds "Run with --help" to a word where a number goes
    const std::string option = std::string(bad).substr(0, std::string(bad).find(' '));
    if (r.err.find(option) == std::string::npos) recordFailure(__FILE__, __LINE__, bad + (": " + r.err));
  }
  const CliResult help = runCli("simulate --help");
  for (const char* option : {"--vary", "--target-points", "--side-lap1", "--foliage2", "--courtyard-share"})
    CHECK(help.out.find(option) != std::string::npos);
}
