// Campaign scale: time and peak memory of `train` (its default: a pair of more than 3 M epoch-2
// points trained on tiles cut on the fly) and `predict --tile-size` against the area of a
// simulated pair (should be linear in time and flat in memory once the area exceeds a tile), and
// `mpirun -np 1` against `-np 2` on predict and on training (a directory of 2 tiles, time per epoch). Each step runs the dc3dcd executable as a child;
// its wall time and peak resident memory (wait4's ru_maxrss) are one JSON line, with bytes per
// point of both epochs. Environment:
//   DC3DCD_SCALE_SIZES   (500,1000,2000) tile sides in m: 0.25, 1 and 4 km²
//   DC3DCD_SCALE_EPOCHS  (1) training epochs (cpu preset otherwise)
//   DC3DCD_SCALE_TILE    (500) predict --tile-size, m
//   DC3DCD_SCALE_MODEL   (unset) a model to predict with at every size, instead of training one
//                        per size (no train lines: a 4 km² training takes long)
//   DC3DCD_SCALE_RANKS   (2) mpirun ranks for the MPI line (skipped without mpirun or the module)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench_env.h"
#include "testing.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

std::string cli() {
  const char* p = std::getenv("DC3DCD_CLI");
  return p ? p : binaryDir() + "/app/dc3dcd";
}

struct Measured {
  double seconds = -1;
  double peakMb = 0;
  int code = -1;
};

// `sh -c "exec COMMAND"`: the command is the child itself, so wait4 gives its own peak memory.
Measured measure(const std::string& command) {
  Measured m;
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command + " </dev/null >/dev/null 2>>" + tempDir() + "/bench_scale.err").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (pid > 0 && wait4(pid, &status, 0, &usage) == pid) {
    m.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.peakMb = double(usage.ru_maxrss) / 1024.0;  // kB on Linux
  }
  return m;
}

// Points of both epochs, from the simulation's description.
double pointsOf(const std::string& dir) {
  std::ifstream in(dir + "/simulation.json");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  double n = 0;
  if (j.is_object() && j.contains("points"))
    for (const nlohmann::json& epoch : j["points"]) n += epoch.get<double>();
  return n;
}

void line(const std::string& step, double size, double points, const Measured& m) {
  nlohmann::json j = {{"step", step}, {"size_m", size}, {"area_km2", size * size / 1e6}, {"points", points},
                      {"seconds", m.seconds}, {"peak_mb", m.peakMb}, {"exit", m.code}};
  if (points > 0) j["peak_bytes_per_point"] = m.peakMb * 1048576.0 / points;
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

TEST_CASE("scale: train and tiled predict against the area; mpirun 1 -> N ranks") {
  const std::vector<double> sizes = envList<double>("DC3DCD_SCALE_SIZES", {500, 1000, 2000});
  const std::string epochs = envText("DC3DCD_SCALE_EPOCHS", "1"), tile = envText("DC3DCD_SCALE_TILE", "500");
  const std::string ranks = envText("DC3DCD_SCALE_RANKS", "2"), root = tempDir();
  std::string firstPair, firstModel, firstOut;
  double firstSize = 0;
  for (double size : sizes) {
    const std::string dir = root + "/sim_" + std::to_string(int(size)), out = root + "/out_" + std::to_string(int(size));
    const Measured sim = measure(cli() + " --quiet simulate --seed 7 --size " + std::to_string(size) + " -o " + dir);
    REQUIRE(sim.code == 0);
    const double points = pointsOf(dir);
    const std::string given = envText("DC3DCD_SCALE_MODEL", "");
    const std::string pair = dir + "/epoch1.las " + dir + "/epoch2.las", model = given.empty() ? out + "/model.dc3dcd" : given;
    fs::create_directories(out);
    if (given.empty()) {
      const Measured train = measure(cli() + " --quiet train " + pair + " --preset cpu --epochs " + epochs + " -o " + model);
      line("train", size, points, train);
      CHECK_EQ(train.code, 0);
    }
    const Measured predict = measure(cli() + " --quiet predict " + model + " " + pair + " --tile-size " + tile + " --txt " + out + "/tiles");
    line("predict --tile-size " + tile, size, points, predict);
    CHECK_EQ(predict.code, 0);
    if (firstPair.empty()) {
      firstPair = pair;
      firstModel = model;
      firstOut = out;
      firstSize = size;
    }
  }
  if (firstPair.empty() || !fs::exists(binaryDir() + "/lib/dc3dcd/dc3dcd-mpi.so") ||
      std::system("command -v mpirun >/dev/null 2>&1") != 0) {
    std::printf("{\"step\": \"mpirun\", \"skipped\": \"no dc3dcd-mpi.so or no mpirun\"}\n");
    return;
  }
  for (const std::string& n : {std::string("1"), ranks}) {
    const Measured m = measure("mpirun --allow-run-as-root --oversubscribe -np " + n + " " + cli() + " --quiet predict " +
                               firstModel + " " + firstPair + " --tile-size " + tile + " --txt " + firstOut + "/mpi" + n);
    line("mpirun -np " + n + " predict --tile-size " + tile, firstSize, 0, m);
    CHECK_EQ(m.code, 0);
  }
  // Data-parallel training on a directory of 2 tiles of the first size (seeds 7 and 8): 1 rank
  // against N, the same cores in all (threads = cores / ranks); the mean epoch from the log.
  const std::string campaign = root + "/campaign";
  for (int t = 0; t < 2; ++t)
    REQUIRE(measure(cli() + " --quiet simulate --seed " + std::to_string(7 + t) + " --size " + std::to_string(firstSize) +
                    " -o " + campaign + "/t" + std::to_string(t)).code == 0);
  const int cores = std::max(1, int(std::thread::hardware_concurrency()));
  for (const std::string& n : {std::string("1"), ranks}) {
    const std::string model = root + "/mpi_train" + n + ".dc3dcd";
    const Measured m = measure("mpirun --allow-run-as-root --oversubscribe -np " + n + " " + cli() + " --quiet --threads " +
                               std::to_string(std::max(1, cores / std::stoi(n))) + " train " + campaign +
                               " --preset cpu --epochs " + epochs + " -o " + model);
    CHECK_EQ(m.code, 0);
    const nlohmann::json record = nlohmann::json::parse(std::ifstream(model + ".json"), nullptr, false);
    double epochSeconds = 0, steps = 0;
    if (record.is_object() && record.contains("log"))
      for (const nlohmann::json& e : record["log"]) {
        epochSeconds += e.value("total_seconds", 0.0) / double(record["log"].size());
        steps = e.value("steps", 0.0);
      }
    nlohmann::json j = {{"step", "mpirun -np " + n + " train (2 tiles)"}, {"size_m", firstSize}, {"seconds", m.seconds},
                        {"epoch_seconds", epochSeconds}, {"steps_per_epoch", steps},
                        {"exit", m.code}};
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
  }
}
