// One spelling on every command that reads a pair: `--register [vertical|icp|gicp]`, before or
// after the epochs, bare (the build's default method) or with a method; `--register
// --register-method M` still accepted; the offset warning without it. On the real Toronto pair,
// whose epoch 2 lies ~0.4 m below epoch 1 on open ground (README: registration).
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "io/cloud_io.h"
#include "registration/epoch_registration.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

const std::string& pair() {
  static const std::string p = sharedDir() + "/data/real/toronto-ttp/ttp_2015.las " + sharedDir() +
                               "/data/real/toronto-ttp/ttp_2023.las";
  return p;
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("--register [METHOD]: before or after the epochs, bare or with a method, and the older spelling") {
  const std::string t = tempDir();
  const CliResult before = runCli("distance c2c --register vertical " + pair() + " --txt " + t + "/before.txt");
  const CliResult after = runCli("distance c2c " + pair() + " --txt " + t + "/after.txt --register=vertical");
  const CliResult alias = runCli("distance c2c " + pair() + " --txt " + t + "/alias.txt --register --register-method vertical");
  const CliResult off = runCli("distance c2c " + pair() + " --txt " + t + "/off.txt");
  for (const CliResult* r : {&before, &after, &alias}) {
    CHECK_EQ(r->code, 0);
    CHECK(has(r->err, "registration (vertical)"));
    CHECK(!has(r->err, "consider --register"));
  }
  CHECK_EQ(off.code, 0);
  CHECK(has(off.err, "consider --register"));  // the offset warning: ~0.4 m
  CHECK(!has(off.err, "registration ("));
  const std::string moved = slurp(t + "/before.txt");
  CHECK(!moved.empty());
  CHECK(slurp(t + "/after.txt") == moved);
  CHECK(slurp(t + "/alias.txt") == moved);
  CHECK(slurp(t + "/off.txt") != moved);

  // A bare --register before the epochs keeps them as epochs and takes the default method.
  const CliResult bare = runCli("distance c2c --register " + pair() + " --txt " + t + "/bare.txt");
  CHECK_EQ(bare.code, 0);
  CHECK(has(bare.err, std::string("registration (") + registrationMethodName(defaultRegistrationMethod()) + ")"));
}

TEST_CASE("--register: one validator, one message naming the option; the older spelling needs --register") {
  const std::string t = tempDir();
  CliResult r = runCli("distance c2c " + pair() + " --txt " + t + "/x.txt --register ndt");
  CHECK_EQ(r.code, 2);
  CHECK(has(r.err, "--register: expected vertical, icp or gicp, found 'ndt'"));
  CHECK_EQ(r.errLines(), 1);
  r = runCli("baseline " + pair() + " --txt " + t + "/x.txt --register-method vertical");
  CHECK_EQ(r.code, 2);
  CHECK(has(r.err, "--register-method requires --register"));
  r = runCli("baseline " + pair() + " --txt " + t + "/x.txt --register icp --register-method vertical");
  CHECK_EQ(r.code, 2);
  CHECK(has(r.err, "give the method once"));
  r = runCli("register " + pair() + " -o " + t + "/x.las --method ndt");
  CHECK_EQ(r.code, 2);
  CHECK(has(r.err, "--method: expected vertical, icp or gicp, found 'ndt'"));
}

TEST_CASE("every command that reads a pair takes --register and --register-method") {
  for (const char* command : {"features", "baseline", "distance c2c", "distance m3c2", "train", "predict", "run"}) {
    const CliResult r = runCli(std::string(command) + " --help");
    CHECK_EQ(r.code, 0);
    if (!has(r.out, "--register ") || !has(r.out, "--register-method") || !has(r.out, "--offset-warning"))
      recordFailure(__FILE__, __LINE__, std::string(command) + " --help lacks --register / --register-method / --offset-warning");
  }
  const std::string t = tempDir();
  const CliResult features = runCli("features " + pair() + " -o " + t + "/features --register vertical");
  CHECK_EQ(features.code, 0);
  CHECK(has(features.err, "registration (vertical)"));
}

TEST_CASE("run E1 E2 --register on the Toronto pair, then predict with and without it") {
  const std::string t = tempDir();
  // The command (with the seconds-long preset).
  const CliResult run = runCli("run " + pair() + " --register --preset " + tinyPresetFile() + " -o " + t + "/run");
  REQUIRE(run.code == 0);
  CHECK(has(run.err, std::string("registration (") + registrationMethodName(defaultRegistrationMethod()) + ")"));
  const nlohmann::json model = nlohmann::json::parse(slurp(t + "/run/model.dc3dcd.json"));
  CHECK_EQ(model["config"]["inputs"][0]["preparation"]["registration"]["method"].get<std::string>(),
           std::string(registrationMethodName(defaultRegistrationMethod())));

  const CliResult registered =
      runCli("predict " + t + "/run/model.dc3dcd " + pair() + " --register vertical --stats " + t + "/registered.json");
  CHECK_EQ(registered.code, 0);
  CHECK(has(registered.err, "registration (vertical)"));
  const nlohmann::json stats = nlohmann::json::parse(slurp(t + "/registered.json"));
  CHECK_EQ(stats["run"]["config"]["preparation"]["registration"]["method"].get<std::string>(), std::string("vertical"));

  const CliResult plain = runCli("predict " + t + "/run/model.dc3dcd " + pair() + " --stats " + t + "/plain.json");
  CHECK_EQ(plain.code, 0);
  CHECK(has(plain.err, "consider --register"));
}

TEST_CASE("the offset check is advice: a pair with too little ground (a sliver tile) is a warning, --register an error") {
  const std::string t = tempDir();
  const std::string real = sharedDir() + "/data/real/toronto-ttp/";
  // Two and three of the same points: the epochs overlap, and neither has ground to compare.
  const PointCloud source = readCloud(real + "ttp_2015.las");
  writeCloud(source.subset({0, 1}), t + "/s1.las");
  writeCloud(source.subset({0, 1, 2}), t + "/s2.las");
  const std::string sliver = t + "/s1.las " + t + "/s2.las";
  const CliResult plain = runCli("distance c2c " + sliver + " --txt " + t + "/d.txt");
  CHECK_EQ(plain.code, 0);
  CHECK(has(plain.err, "s2.las: the ground dz between the epochs is not checked: registration: too little ground"));
  CHECK(slurp(t + "/d.txt").find('\n') != std::string::npos);
  const CliResult asked = runCli("distance c2c " + sliver + " --register vertical --txt " + t + "/r.txt");
  CHECK_EQ(asked.code, 1);
  CHECK_EQ(asked.errLines(), 1);
  CHECK(has(asked.err, "too little ground"));
}
