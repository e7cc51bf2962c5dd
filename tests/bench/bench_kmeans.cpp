// k-means speed against faiss (the reference's library) on the same data in one run:
// n × 64 floats from a Gaussian mixture, K = 50 and 1000, 20 iterations, random init, 2 threads.
// The same points are written to a .npy file for tests/bench/faiss_kmeans.py. Like faiss's
// train(), the timed call does the 20 iterations and no extra final assignment. Wall times
// (ours_s, faiss_s, ratio) and process CPU times (ours_cpu_s, faiss_cpu_s: less sensitive to a
// busy machine, but they count OpenMP spin-waiting too).
// Environment: DC3DCD_BENCH_KMEANS_N (points, default 1000000), DC3DCD_BENCH_KMEANS_K (comma list,
// default "50,1000"), DC3DCD_BENCH_KMEANS_TILE (tile rows, default automatic),
// DC3DCD_BENCH_KMEANS_FAISS=0 to skip faiss.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cluster/kmeans.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

std::int64_t envInt(const char* name, std::int64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoll(v) : fallback;
}

std::vector<int> envKs() {
  const char* v = std::getenv("DC3DCD_BENCH_KMEANS_K");
  std::string s = v && *v ? v : "50,1000";
  std::vector<int> ks;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) ks.push_back(std::stoi(item));
  return ks;
}

// 100 Gaussian components, centres uniform in [0, 10)^d, σ = 1.
std::vector<float> mixture(std::int64_t n, int d, std::uint64_t seed) {
  Rng rng(seed);
  const int components = 100;
  std::vector<float> centres(std::size_t(components) * d);
  for (float& c : centres) c = float(10 * uniform01(rng));
  std::vector<float> x(std::size_t(n) * d);
  for (std::int64_t i = 0; i < n; ++i) {
    const std::size_t c = uniformIndex(rng, components);
    for (int j = 0; j < d; ++j) x[i * d + j] = centres[c * d + j] + float(standardNormal(rng));
  }
  return x;
}

void writeNpy(const std::string& path, const std::vector<float>& x, std::int64_t n, int d) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(n) +
                       ", " + std::to_string(d) + "), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const std::uint16_t len = std::uint16_t(header.size());
  out.write(reinterpret_cast<const char*>(&len), 2);
  out << header;
  out.write(reinterpret_cast<const char*>(x.data()), std::streamsize(x.size() * sizeof(float)));
}

nlohmann::json runFaiss(const std::string& npy, int k, int iterations, int threads) {
  const std::string python = std::ifstream("/usr/bin/python3").good() ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " " + dc3dcd::test::sourceDir() + "/tests/bench/faiss_kmeans.py " + npy + " " +
                          std::to_string(k) + " " + std::to_string(iterations) + " " +
                          std::to_string(threads);
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {{"error", "cannot start " + cmd}};
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  pclose(pipe);
  try {
    return nlohmann::json::parse(out.substr(out.rfind('{')));
  } catch (const std::exception&) {
    return {{"error", "no JSON from faiss script: " + out}};
  }
}

}  // namespace

TEST_CASE("kmeans vs faiss") {
  const std::int64_t n = envInt("DC3DCD_BENCH_KMEANS_N", 1000000);
  const int d = 64, iterations = 20, threads = 2;
  const std::vector<float> x = mixture(n, d, 12345);
  const bool withFaiss = envInt("DC3DCD_BENCH_KMEANS_FAISS", 1) != 0;
  const std::string npy = test::tempDir() + "/kmeans_bench.npy";
  if (withFaiss) writeNpy(npy, x, n, d);

  for (int k : envKs()) {
    KMeansOptions o;
    o.k = k;
    o.iterations = iterations;
    o.init = KMeansInit::Random;
    o.finalAssignment = false;  // faiss's train() stops after the last update too
    o.tiling.threads = threads;
    o.tiling.tileRows = int(envInt("DC3DCD_BENCH_KMEANS_TILE", 0));
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const KMeansResult r = kmeans(x.data(), n, d, o);
    const double oursCpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    const double ours = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json line = {{"bench", "kmeans"}, {"k", k}, {"n", n}, {"d", d},
                           {"iterations", iterations}, {"threads", threads},
                           {"tile_rows", o.tiling.tileRows}, {"ours_s", ours}, {"ours_cpu_s", oursCpu},
                           {"gflops", 2.0 * n * k * d * iterations / ours / 1e9},
                           {"ours_obj", r.iterationInertia.back()}, {"splits", r.splits}};
    if (withFaiss) {
      const nlohmann::json f = runFaiss(npy, k, iterations, threads);
      if (f.contains("faiss_s")) {
        line["faiss_s"] = f["faiss_s"];
        line["faiss_obj"] = f["obj"];
        line["faiss_cpu_s"] = f["faiss_cpu_s"];
        line["ratio"] = ours / f["faiss_s"].get<double>();
      } else {
        line["faiss_error"] = f.value("error", "unknown");
      }
    }
    std::printf("%s\n", line.dump().c_str());
    std::fflush(stdout);
    CHECK(r.counts.size() == std::size_t(k));
  }
}
