// Runs the dc3dcd executable (path from env DC3DCD_CLI, set by CTest) and captures its exit code,
// stdout and stderr, for the end-to-end tests of the command line.
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "testing.h"

namespace dc3dcd::test {

struct CliResult {
  int code = -1;
  std::string out, err;
  int errLines() const {
    int n = 0;
    for (char c : err) n += c == '\n';
    return n;
  }
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string cliPath() {
  const char* p = std::getenv("DC3DCD_CLI");
  return p ? p : binaryDir() + "/app/dc3dcd";
}

// `args` is appended to the command line as is (quote paths yourself if needed).
inline CliResult runCli(const std::string& args) {
  static int counter = 0;
  const std::string base = tempDir() + "/cli" + std::to_string(counter++);
  const std::string cmd = cliPath() + " " + args + " </dev/null >" + base + ".out 2>" + base + ".err";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  return r;
}

// `dc3dcd simulate --seed S --size M` into a folder of this test process, once per (seed, size).
inline std::string simulatedPairDir(int seed, int size) {
  const std::string d = tempDir() + "/sim_" + std::to_string(seed) + "_" + std::to_string(size);
  if (std::ifstream(d + "/truth_epoch2.txt").good()) return d;
  const CliResult r = runCli("--quiet simulate --seed " + std::to_string(seed) + " --size " + std::to_string(size) + " -o " + d);
  if (r.code != 0) recordFailure(__FILE__, __LINE__, "simulate failed: " + r.err);
  return d;
}

// The cpu preset shrunk to seconds (2 levels, narrow layers, K = 40, 2 epochs of 3 steps), as a
// preset file for --preset: DC3DCD end to end through the binary without minutes of training.
inline std::string tinyPresetFile() {
  const std::string path = tempDir() + "/tiny.json";
  std::ofstream(path) << R"({"name": "tiny",
    "network": {"levels": 2, "encoderWidths": [8, 16], "simpleWidth": 8, "decoderWidths": [8], "headWidth": 16,
                "clusters": 40, "kernelPoints": 15, "maxNeighbours": [16, 16]},
    "data": {"cylinderRadius": 10, "batchSize": 2, "samplesPerEpoch": 6, "gridCentres": "column2d", "gridSpacing": 12},
    "training": {"epochs": 2, "kmeansInitBatches": 4, "kmeansChunkBatches": 4, "kmeansIterations": 5}})";
  return path;
}

}  // namespace dc3dcd::test
