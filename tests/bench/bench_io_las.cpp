// LAS read/write throughput against plain byte I/O of the same file, and peak memory per point.
// A random PF 3 cloud (default 10 M points; DC3DCD_BENCH_LAS_POINTS overrides) is written to a
// temporary folder. Each phase runs in its own child process so getrusage's peak RSS belongs to
// that phase alone. Prints one JSON object per line:
//   {"bench":"las_read","points":..,"seconds":..,"bytes_read_seconds":..,"ratio_to_cat":..,
//    "peak_rss_bytes_per_point":..}
//   {"bench":"las_write",..,"bytes_written_seconds":..,"ratio_to_cat":..,..}
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "common/rng.h"
#include "io/las.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU seconds (user + system) of this process: less disturbed than wall time when other jobs
// share the machine.
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Timing {
  double wall = 1e30, cpu = 1e30;
  template <class F>
  void best(F f) {
    const double w = now(), c = cpuSeconds();
    f();
    wall = std::min(wall, now() - w);
    cpu = std::min(cpu, cpuSeconds() - c);
  }
};

double peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) * 1024.0;
}

std::size_t pointCount() {
  if (const char* s = std::getenv("DC3DCD_BENCH_LAS_POINTS")) return std::size_t(std::atoll(s));
  return 10'000'000;
}

PointCloud randomCloud(std::size_t n) {
  Rng rng(deriveSeed(kDefaultSeed, 4242));
  PointCloud c;
  c.setOrigin({634000, 4831000, 70});
  c.resize(n);
  float* xyz = c.positions();
  for (std::size_t i = 0; i < 3 * n; i += 3) {
    xyz[i] = float(std::round(uniform01(rng) * 100000.0) / 100.0);  // 1 km, on the 1 cm grid
    xyz[i + 1] = float(std::round(uniform01(rng) * 100000.0) / 100.0);
    xyz[i + 2] = float(std::round(uniform01(rng) * 5000.0) / 100.0);
  }
  auto* intensity = c.add<std::uint16_t>(attr::Intensity);
  auto* ret = c.add<std::uint8_t>(attr::ReturnNumber);
  auto* nret = c.add<std::uint8_t>(attr::NumberOfReturns);
  auto* cls = c.add<std::uint8_t>(attr::Classification);
  auto* gps = c.add<double>(attr::GpsTime);
  auto* r = c.add<std::uint16_t>(attr::Red);
  auto* g = c.add<std::uint16_t>(attr::Green);
  auto* b = c.add<std::uint16_t>(attr::Blue);
  for (std::size_t i = 0; i < n; ++i) {
    intensity[i] = std::uint16_t(uniformIndex(rng, 4096));
    nret[i] = std::uint8_t(1 + uniformIndex(rng, 3));
    ret[i] = std::uint8_t(1 + uniformIndex(rng, nret[i]));
    cls[i] = std::uint8_t(1 + uniformIndex(rng, 9));
    gps[i] = 3e8 + double(i) * 1e-5;
    r[i] = g[i] = b[i] = std::uint16_t(uniformIndex(rng, 65536));
  }
  c.header().format = "LAS";
  c.header().hasScaleOffset = true;
  c.header().scale = {0.01, 0.01, 0.01};
  c.header().offset = {634000, 4831000, 0};
  return c;
}

// Plain fread of the whole file into one reused 16 MiB buffer: `cat file > /dev/null`.
void catFile(const std::string& path) {
  static std::vector<char> buf(16u << 20);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  while (std::fread(buf.data(), 1, buf.size(), f) == buf.size()) {
  }
  std::fclose(f);
}

// Plain fwrite of `bytes` bytes from one 16 MiB buffer, then fsync-free close.
void writeRaw(const std::string& path, std::size_t bytes) {
  static std::vector<char> buf(16u << 20, 1);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  for (std::size_t done = 0; done < bytes; done += buf.size())
    std::fwrite(buf.data(), 1, std::min(buf.size(), bytes - done), f);
  std::fclose(f);
  std::remove(path.c_str());
}

// Runs `body` in a child process (its own peak RSS); waits for it.
template <class F>
bool inChild(F body) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    int rc = 0;
    try {
      body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench failed: %s\n", e.what());
      rc = 1;
    }
    std::fflush(stdout);
    _exit(rc);  // no atexit: the parent owns the temporary folder
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

TEST_CASE("LAS read and write throughput vs plain byte I/O") {
  const std::size_t n = pointCount();
  const std::string path = test::tempDir() + "/bench.las";
  const bool wrote = inChild([&] {
    const PointCloud c = randomCloud(n);
    const double before = peakRssBytes();
    Timing las, raw;
    for (int k = 0; k < 3; ++k) las.best([&] { writeLas(c, path); });
    const double rss = (peakRssBytes() - before) / double(n);
    const std::size_t bytes = std::size_t(std::ifstream(path, std::ios::binary | std::ios::ate).tellg());
    for (int k = 0; k < 3; ++k) raw.best([&] { writeRaw(path + ".raw", bytes); });
    std::printf("{\"bench\":\"las_write\",\"points\":%zu,\"bytes\":%zu,\"seconds\":%.4f,"
                "\"bytes_written_seconds\":%.4f,\"ratio_to_cat\":%.3f,\"cpu_seconds\":%.4f,"
                "\"bytes_written_cpu_seconds\":%.4f,\"cpu_ratio_to_cat\":%.3f,\"mpoints_per_s\":%.2f,"
                "\"peak_rss_bytes_per_point\":%.2f}\n",
                n, bytes, las.wall, raw.wall, las.wall / raw.wall, las.cpu, raw.cpu, las.cpu / raw.cpu,
                double(n) / las.wall / 1e6, rss);
  });
  CHECK(wrote);
  const bool read = inChild([&] {
    catFile(path);  // warm the page cache: both sides then read from memory
    Timing las, cat;
    for (int k = 0; k < 3; ++k) cat.best([&] { catFile(path); });
    const double before = peakRssBytes();
    std::size_t got = 0;
    for (int k = 0; k < 3; ++k) las.best([&] { got = readLas(path).size(); });
    const double rss = (peakRssBytes() - before) / double(n);
    std::printf("{\"bench\":\"las_read\",\"points\":%zu,\"seconds\":%.4f,\"bytes_read_seconds\":%.4f,"
                "\"ratio_to_cat\":%.3f,\"cpu_seconds\":%.4f,\"bytes_read_cpu_seconds\":%.4f,"
                "\"cpu_ratio_to_cat\":%.3f,\"mpoints_per_s\":%.2f,\"peak_rss_bytes_per_point\":%.2f}\n",
                got, las.wall, cat.wall, las.wall / cat.wall, las.cpu, cat.cpu, las.cpu / cat.cpu,
                double(n) / las.wall / 1e6, rss);
    if (got != n) throw Error("read " + std::to_string(got) + " points, wrote " + std::to_string(n));
  });
  CHECK(read);
}
