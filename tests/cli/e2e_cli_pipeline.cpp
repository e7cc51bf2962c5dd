// End-to-end: simulate → features → baseline → eval through the command line, as a user runs it;
// same seed gives the same clusters, and every output carries its run record.
#include <filesystem>

#include "cli_runner.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {
std::string simDir() { return simulatedPairDir(5, 120); }
}  // namespace

TEST_CASE("simulate writes LAS, Urb3DCD PLY and the truth, deterministically") {
  const std::string d = simDir();
  for (const char* f : {"epoch1.las", "epoch2.las", "pointCloud0.ply", "pointCloud1.ply", "truth_epoch2.txt", "simulation.json"})
    CHECK(fs::exists(d + "/" + f));
  const CliResult again = runCli("--quiet simulate --seed 5 --size 120 -o " + tempDir() + "/sim_again");
  REQUIRE(again.code == 0);
  CHECK(slurp(d + "/truth_epoch2.txt") == slurp(tempDir() + "/sim_again/truth_epoch2.txt"));
  CHECK(slurp(d + "/pointCloud1.ply") == slurp(tempDir() + "/sim_again/pointCloud1.ply"));
  const CliResult info = runCli("info " + d + "/pointCloud1.ply");
  CHECK_EQ(info.code, 0);
  CHECK(info.out.find("params") != std::string::npos);
  CHECK(info.out.find("label_ch") != std::string::npos);
  CHECK_EQ(runCli("simulate --size 5 -o " + tempDir() + "/bad").code, 2);
}

TEST_CASE("features then baseline then eval") {
  const std::string d = simDir(), t = tempDir();
  CliResult f = runCli("--quiet features " + d + "/epoch1.las " + d + "/epoch2.las -o " + t + "/feats");
  REQUIRE(f.code == 0);
  const CliResult fi = runCli("info " + t + "/feats/epoch2_features.las");
  for (const char* name : {"f0", "f5", "f9"}) CHECK(fi.out.find(name) != std::string::npos);

  const std::string base = "--quiet baseline " + t + "/feats/epoch1_features.las " + t + "/feats/epoch2_features.las --k 30 --seed 11";
  CliResult b = runCli(base + " -o " + t + "/km.las --txt " + t + "/km.txt");
  REQUIRE(b.code == 0);
  CHECK(b.out.find("cluster sizes") != std::string::npos);
  CliResult b2 = runCli(base + " --txt " + t + "/km2.txt");
  REQUIRE(b2.code == 0);
  CHECK(slurp(t + "/km.txt") == slurp(t + "/km2.txt"));  // same seed, same result
  CliResult b3 = runCli("--quiet baseline " + t + "/feats/epoch1_features.las " + t +
                        "/feats/epoch2_features.las --k 30 --seed 12 --txt " + t + "/km3.txt");
  REQUIRE(b3.code == 0);
  CHECK(slurp(t + "/km.txt") != slurp(t + "/km3.txt"));

  CliResult e = runCli("eval --pred " + t + "/km.txt --truth " + d + "/truth_epoch2.txt --classes urb3dcd --k 30");
  REQUIRE(e.code == 0);
  CHECK(e.out.find("mIoU") != std::string::npos);
  CHECK(e.out.find("New building") != std::string::npos);
  // The cluster ids can also come from the LAS written by baseline, the truth from the PLY.
  CliResult e2 = runCli("eval --json --pred " + t + "/km.las --truth " + d + "/pointCloud1.ply");
  REQUIRE(e2.code == 0);
  CHECK(e2.out.find("\"mIoU_ch\"") != std::string::npos);
  // Mismatched lengths: one line, exit 1.
  CliResult bad = runCli("eval --pred " + t + "/km.txt --truth " + d + "/pointCloud0.ply");
  CHECK_EQ(bad.code, 1);
  CHECK_EQ(bad.errLines(), 1);
}

TEST_CASE("distances: c2c with Otsu, m3c2 at subsampled core points") {
  const std::string d = simDir(), t = tempDir();
  CliResult c = runCli("--quiet distance c2c " + d + "/epoch1.las " + d + "/epoch2.las --split --otsu -o " + t + "/c2c.las --txt " + t + "/c2c.txt");
  REQUIRE(c.code == 0);
  const CliResult ci = runCli("info " + t + "/c2c.las");
  for (const char* name : {"c2c", "c2c_dz", "c2c_otsu_changed"}) CHECK(ci.out.find(name) != std::string::npos);
  CliResult m = runCli("--quiet distance m3c2 " + d + "/epoch1.las " + d + "/epoch2.las --normal-radius 1.5 "
                       "--cylinder-radius 1.5 --cylinder-half-length 5 --core-spacing 4 -o " + t + "/m3c2.ply");
  REQUIRE(m.code == 0);
  CHECK(runCli("info " + t + "/m3c2.ply").out.find("m3c2_distance") != std::string::npos);
  CHECK_EQ(runCli("distance m3c2 " + d + "/epoch1.las " + d + "/epoch2.las --normal-radius 1 -o x.las").code, 2);
}

TEST_CASE("demo runs the main job on a small tile") {
  const std::string t = tempDir() + "/demo";
  CliResult r = runCli("--quiet demo --size 100 --k 20 --preset " + tinyPresetFile() + " -o " + t);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("mIoU_ch") != std::string::npos);
  CHECK(r.out.find("DC3DCD") != std::string::npos);
  for (const char* f : {"baseline_k20.las", "baseline_k20_eval.json", "model.dc3dcd", "clusters.las", "clusters_stats.json",
                        "dc3dcd_eval.json", "change_map.las", "mapping.json", "change_report.json"})
    CHECK(fs::exists(t + "/" + f));
  // The change map carries a change class on every point, read back by our reader.
  const CliResult info = runCli("info " + t + "/change_map.las");
  CHECK(info.out.find("change_class") != std::string::npos);
}
