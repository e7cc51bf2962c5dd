// Start-up cost of the dc3dcd executable: each command on a small input, run N times as a whole
// process (posix_spawn + wait, output to /dev/null), one JSON line per command with the median
// wall milliseconds, side by side with `train --help`, which loads the network module (LibTorch):
// the Torch-free commands must not pay that. Environment: DC3DCD_BENCH_STARTUP_RUNS (default 15).
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "testing.h"

extern char** environ;

namespace {

std::string cli() {
  const char* p = std::getenv("DC3DCD_CLI");
  return p ? p : dc3dcd::test::binaryDir() + "/app/dc3dcd";
}

std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> w;
  std::istringstream in(line);
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

// One run of `dc3dcd <args>`: wall milliseconds, or -1 when it did not exit with 0.
double runOnce(const std::string& args) {
  std::vector<std::string> w = words(args);
  w.insert(w.begin(), cli());
  std::vector<char*> argv;
  for (std::string& s : w) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&io, 2, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  int status = -1;
  const bool started = posix_spawn(&pid, argv[0], &io, nullptr, argv.data(), environ) == 0;
  if (started) waitpid(pid, &status, 0);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  posix_spawn_file_actions_destroy(&io);
  return started && WIFEXITED(status) && WEXITSTATUS(status) == 0 ? ms : -1;
}

}  // namespace

TEST_CASE("dc3dcd start-up: Torch-free commands against one that loads the network module") {
  const char* env = std::getenv("DC3DCD_BENCH_STARTUP_RUNS");
  const int runs = std::max(1, env ? std::atoi(env) : 15);
  const std::string t = dc3dcd::test::tempDir();
  const std::string sim = t + "/sim";
  REQUIRE(runOnce("--quiet simulate --seed 3 --size 30 -o " + sim) >= 0);
  const std::string e1 = sim + "/epoch1.las", e2 = sim + "/epoch2.las", truth = sim + "/truth_epoch2.txt";
  std::ofstream(t + "/map.json") << R"({"schema": "urb3dcd", "mapping": {"0": 0, "1": 1, "2": 2, "3": 3, "4": 4, "5": 5, "6": 6}})";
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"--help", "--help"},
      {"info", "info " + e2},
      {"convert", "--quiet convert " + e2 + " " + t + "/e2.ply"},
      {"distance c2c", "--quiet distance c2c " + e1 + " " + e2 + " --txt " + t + "/c2c.txt"},
      {"eval", "--quiet eval --pred " + truth + " --truth " + truth},
      {"apply-mapping", "--quiet apply-mapping " + t + "/map.json " + truth + " --epoch2 " + e2 + " -o " + t + "/map.las --allow-unassigned"},
      {"train --help (loads LibTorch)", "train --help"},
  };
  double torchMs = 0;
  std::vector<double> medians;
  for (const auto& [name, args] : commands) {
    std::vector<double> ms;
    runOnce(args);  // warm-up (page cache)
    for (int i = 0; i < runs; ++i) ms.push_back(runOnce(args));
    const bool ok = std::none_of(ms.begin(), ms.end(), [](double v) { return v < 0; });
    CHECK(ok);
    std::sort(ms.begin(), ms.end());
    const double median = ms[ms.size() / 2];
    medians.push_back(median);
    if (name.rfind("train", 0) == 0) torchMs = median;
    std::printf("{\"bench\": \"cli_startup\", \"command\": \"%s\", \"runs\": %d, \"median_ms\": %.1f, \"min_ms\": %.1f, \"max_ms\": %.1f}\n",
                name.c_str(), runs, median, ms.front(), ms.back());
  }
  std::printf("{\"bench\": \"cli_startup\", \"torch_loading_median_ms\": %.1f, \"slowest_torch_free_median_ms\": %.1f}\n",
              torchMs, *std::max_element(medians.begin(), medians.end() - 1));
}
