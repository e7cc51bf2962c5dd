// "Same seed, same result; log the seed and the configuration with every output"
// (workflow/run_record.h): each command that writes a point cloud attaches its run record to the
// LAS output (VLR "dc3dcd"/1), and the JSON outputs carry it too. Runs the commands through the
// binary and reads every output back.
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "io/cloud_io.h"
#include "testing.h"
#include "workflow/run_record.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

// A run record: tool and version, the command, a numeric seed, a configuration object, the time.
void checkRecord(const nlohmann::json& r, const std::string& what, const std::string& command, std::uint64_t seed) {
  if (!r.is_object()) {
    recordFailure(__FILE__, __LINE__, what + ": no run record");
    return;
  }
  CHECK(r.value("tool", std::string()).rfind("dc3dcd ", 0) == 0);
  if (r.value("command", std::string()) != command)
    recordFailure(__FILE__, __LINE__, what + ": command " + r.value("command", std::string("?")) + ", expected " + command);
  if (!r.contains("seed") || !r["seed"].is_number_unsigned() || r["seed"].get<std::uint64_t>() != seed)
    recordFailure(__FILE__, __LINE__, what + ": seed " + (r.contains("seed") ? r["seed"].dump() : "missing") +
                                          ", expected " + std::to_string(seed));
  if (!r.contains("config") || !r["config"].is_object() || r["config"].empty())
    recordFailure(__FILE__, __LINE__, what + ": no configuration");
  CHECK(r.value("utc", std::string()).size() == 20);  // 2026-01-01T00:00:00Z
}

void checkLasRecord(const std::string& path, const std::string& command, std::uint64_t seed) {
  checkRecord(runRecordOf(readCloud(path)), path, command, seed);
}

nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(slurp(path), nullptr, false);
}

}  // namespace

TEST_CASE("simulate, features, baseline, distances, register, eval, apply-mapping: every output has its record") {
  const std::string t = tempDir(), d = t + "/sim";
  REQUIRE(runCli("--quiet simulate --seed 7 --size 80 -o " + d).code == 0);
  for (const char* e : {"/epoch1.las", "/epoch2.las"}) checkLasRecord(d + e, "simulate", 7);
  const nlohmann::json sim = readJson(d + "/simulation.json");
  checkRecord(sim, "simulation.json", "simulate", 7);
  CHECK_EQ(sim["config"].value("size_m", 0.0), 80.0);

  const std::string pair = d + "/epoch1.las " + d + "/epoch2.las";
  REQUIRE(runCli("--quiet features " + pair + " --knn 12 -o " + t + "/feats").code == 0);
  for (const char* e : {"/feats/epoch1_features.las", "/feats/epoch2_features.las"}) {
    checkLasRecord(t + e, "features", 0);
    CHECK_EQ(runRecordOf(readCloud(t + e))["config"].value("knn", 0), 12);
  }

  REQUIRE(runCli("--quiet baseline " + pair + " --k 9 --seed 11 -o " + t + "/km.las --txt " + t + "/km.txt").code == 0);
  checkLasRecord(t + "/km.las", "baseline", 11);
  CHECK_EQ(runRecordOf(readCloud(t + "/km.las"))["config"].value("k", 0), 9);

  REQUIRE(runCli("--quiet distance c2c " + pair + " -o " + t + "/c2c.las").code == 0);
  checkLasRecord(t + "/c2c.las", "distance c2c", 0);
  REQUIRE(runCli("--quiet distance m3c2 " + pair + " --normal-radius 1.5 --cylinder-radius 1.5 "
                 "--cylinder-half-length 5 --core-spacing 4 -o " + t + "/m3c2.las").code == 0);
  checkLasRecord(t + "/m3c2.las", "distance m3c2", 0);

  REQUIRE(runCli("--quiet register " + pair + " -o " + t + "/aligned.las").code == 0);
  checkLasRecord(t + "/aligned.las", "register", 0);
  checkRecord(readJson(t + "/aligned.json"), "aligned.json", "register", 0);

  REQUIRE(runCli("--quiet eval --pred " + t + "/km.txt --truth " + d + "/truth_epoch2.txt --seed 5 --report " + t +
                 "/eval.json").code == 0);
  const nlohmann::json eval = readJson(t + "/eval.json");
  REQUIRE(eval.is_object());
  checkRecord(eval["run"], "eval.json", "eval", 5);

  std::ofstream(t + "/map.json") << R"({"schema": "urb3dcd", "mapping": {"0": 1}})";
  REQUIRE(runCli("--quiet apply-mapping " + t + "/map.json " + t + "/km.las --allow-unassigned -o " + t +
                 "/final.las").code == 0);
  checkLasRecord(t + "/final.las", "apply-mapping", 0);
}

TEST_CASE("a computing command runs with sleeping OpenMP waits, and a user's policy is kept") {
  // libgomp reads OMP_WAIT_POLICY when it loads: the command re-executes itself with PASSIVE when
  // it is unset (compute/compute_threads.h), and the run record says what it ran with.
  const std::string t = tempDir();
  REQUIRE(std::system(("env -u OMP_WAIT_POLICY " + cliPath() + " --quiet --threads 2 simulate --seed 3 --size 40 -o " + t +
                       "/unset </dev/null >/dev/null 2>&1").c_str()) == 0);
  const nlohmann::json unset = readJson(t + "/unset/simulation.json");
  CHECK_EQ(unset.value("openmp_wait_policy", std::string()), std::string("PASSIVE"));
  CHECK_EQ(unset.value("threads", 0), 2);
  REQUIRE(std::system(("OMP_WAIT_POLICY=active " + cliPath() + " --quiet simulate --seed 3 --size 40 -o " + t +
                       "/active </dev/null >/dev/null 2>&1").c_str()) == 0);
  CHECK_EQ(readJson(t + "/active/simulation.json").value("openmp_wait_policy", std::string()), std::string("active"));
}
