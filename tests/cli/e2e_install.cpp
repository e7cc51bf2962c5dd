// The installed layout (`cmake --install`): bin/dc3dcd, its modules in lib/dc3dcd/, the presets,
// kernels and schemas in share/dc3dcd/. The prefix is then moved to another folder, and the moved
// binary must still find its network module and its presets there (no path is compiled in).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "testing.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out, err;
};

std::string slurpFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `command` runs with no DC3DCD_RESOURCES_DIR, so only the binary's own lookup can find the files.
Run run(const std::string& command) {
  static int counter = 0;
  const std::string base = dc3dcd::test::tempDir() + "/run" + std::to_string(counter++);
  const std::string cmd = "env -u DC3DCD_RESOURCES_DIR " + command + " </dev/null >" + base + ".out 2>" + base + ".err";
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurpFile(base + ".out");
  r.err = slurpFile(base + ".err");
  return r;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("an installed prefix moved to another folder still runs: --help, info, the network module, presets") {
  const std::string prefix = dc3dcd::test::tempDir() + "/prefix";
  const std::string moved = dc3dcd::test::tempDir() + "/moved/elsewhere";
  // The command line's part of the install (the studio is the rest of the default component set).
  const Run install = run("cmake --install " + dc3dcd::test::binaryDir() + " --component cli --prefix " + prefix);
  REQUIRE(install.code == 0);
  fs::create_directories(fs::path(moved).parent_path());
  fs::copy(prefix, moved, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  fs::remove_all(prefix);
  for (const char* f : {"bin/dc3dcd", "lib/dc3dcd/dc3dcd-network.so", "share/dc3dcd/presets/cpu.json",
                        "share/dc3dcd/presets/paper.json", "share/dc3dcd/kernels/k_015_center.ply",
                        "share/dc3dcd/schemas/urb3dcd.json"})
    CHECK(fs::is_regular_file(fs::path(moved) / f));
  const std::string exe = moved + "/bin/dc3dcd";

  const Run help = run(exe + " --help");
  CHECK(help.code == 0);
  CHECK(contains(help.out, "train"));
  CHECK(contains(help.out, "info"));

  const std::string las = dc3dcd::test::sharedDir() + "/data/io/laspy__simple.las";
  const Run info = run(exe + " info " + las);
  CHECK(info.code == 0);
  CHECK(contains(info.out, "1065"));

  // The network module loads (train's own options are listed) ...
  const Run trainHelp = run(exe + " train --help");
  CHECK(trainHelp.code == 0);
  CHECK(contains(trainHelp.out, "--preset"));
  // ... and looks presets up in the moved share/dc3dcd.
  const Run unknown = run(exe + " --quiet train " + las + " " + las + " --preset nosuch -o " + moved + "/m.dc3dcd");
  CHECK(unknown.code == 2);
  CHECK(contains(unknown.err, moved + "/share/dc3dcd/presets/nosuch.json"));
  // The cpu preset resolves; the job then stops at the (empty) epoch file, before any training.
  const std::string empty = moved + "/empty.las";
  std::ofstream{empty};
  const Run known = run(exe + " --quiet train " + empty + " " + empty + " --preset cpu -o " + moved + "/m.dc3dcd");
  CHECK(known.code == 1);
  CHECK(!contains(known.err, "preset"));
  CHECK(contains(known.err, "empty.las"));
}

TEST_CASE("the network commands fail with one clear line when the module is missing") {
  const std::string dir = dc3dcd::test::tempDir() + "/nomodule";
  fs::create_directories(dir + "/bin");
  const std::string exe = dir + "/bin/dc3dcd";
  fs::copy_file(dc3dcd::test::binaryDir() + "/app/dc3dcd", exe);
  const Run help = run(exe + " --help");
  CHECK(help.code == 0);
  CHECK(contains(help.out, "train"));  // still listed
  const Run train = run(exe + " train a b -o m");
  CHECK(train.code == 1);
  CHECK(contains(train.err, "this build has no network support"));
  CHECK(contains(train.err, dir + "/lib/dc3dcd/dc3dcd-network.so"));
}
