// C2C benchmark: 0.5 M compared points (epoch 2) against 1 M reference points (epoch 1), both
// sampled from one rough synthetic terrain (epoch 2 with a few raised blocks), ours vs
// CloudCompare's command line (`xvfb-run -a CloudCompare -SILENT ... -C2C_DIST`) on the same
// float coordinates, written as binary PLY. Prints one JSON line; also cross-checks our distances
// against the scalar field CloudCompare saves (ASC export), printing the max abs difference.
// Usage: bench_c2c [n_compared n_reference repeats]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <omp.h>
#include <unistd.h>

#include "baselines/c2c.h"
#include "geometry/spatial_order.h"
#include "common/rng.h"
#include "geometry/kd_tree.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Rough terrain over a 400 m square: a few long waves, short ripples and 2 cm of noise.
double terrain(double x, double y) {
  return 8 * std::sin(x / 37.0) * std::cos(y / 53.0) + 1.5 * std::sin(x / 5.3 + 1.0) * std::sin(y / 7.1) +
         0.3 * std::sin(x * 1.7) * std::cos(y * 2.3);
}

std::vector<float> sampleTerrain(std::size_t n, Rng& rng, bool withBlocks) {
  std::vector<float> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = 400 * uniform01(rng), y = 400 * uniform01(rng);
    double z = terrain(x, y) + 0.02 * standardNormal(rng);
    // "Buildings" on a 50 m lattice in epoch 2 only: 12 m squares raised by 6 m.
    if (withBlocks && std::fmod(x, 50.0) < 12 && std::fmod(y, 50.0) < 12) z += 6;
    xyz[3 * i] = float(x);
    xyz[3 * i + 1] = float(y);
    xyz[3 * i + 2] = float(z);
  }
  return xyz;
}

// Minimal binary PLY (x y z float32): the bench must not depend on the I/O area's progress.
void writePlyXyz(const std::string& path, const std::vector<float>& xyz) {
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << xyz.size() / 3
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  out.write(reinterpret_cast<const char*>(xyz.data()), std::streamsize(xyz.size() * sizeof(float)));
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Sum of every "<tag> Time: X s." in the log (NaN when absent).
double loggedSeconds(const std::string& log, const std::string& pattern) {
  const std::regex re(pattern);
  double sum = 0;
  bool found = false;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
    sum += std::stod((*it)[1].str());
    found = true;
  }
  return found ? sum : NAN;
}

std::string json(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct CloudCompareRun {
  double total = NAN, processed = NAN, compute = NAN;
  bool ok = false;
};

CloudCompareRun runCloudCompare(const fs::path& dir, bool save) {
  const std::string log = (dir / "cc.log").string();
  const std::string cmd = "cd '" + dir.string() +
                          "' && xvfb-run -a CloudCompare -SILENT -AUTO_SAVE OFF -O e2.ply -O e1.ply -C2C_DIST" +
                          (save ? " -C_EXPORT_FMT ASC -SAVE_CLOUDS" : "") + " > cc.log 2>&1";
  CloudCompareRun run;
  const double t0 = now();
  const int rc = std::system(cmd.c_str());
  run.total = now() - t0;
  const std::string text = readText(log);
  run.ok = rc == 0 && text.find("[ComputeDistances]") != std::string::npos;
  run.processed = loggedSeconds(text, R"(Processed finished in ([0-9.]+) s)");
  // CloudCompare's C2C = an approximate pass (which also picks the octree level) + the exact one.
  run.compute = loggedSeconds(text, R"(\[computeApproxDistances\] Time: ([0-9.]+) s)") +
                loggedSeconds(text, R"(\[ComputeDistances\] Time: ([0-9.]+) s)");
  if (!run.ok) std::cerr << "CloudCompare failed (rc " << rc << "), log: " << log << "\n" << text.substr(0, 2000);
  return run;
}

// Max |ours − CloudCompare| over the saved ASC (x y z distance per line, epoch-2 order).
double crossCheck(const fs::path& dir, const C2CResult& ours, std::size_t& compared) {
  compared = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("e2_C2C_DIST", 0) != 0 || entry.path().extension() != ".asc") continue;
    std::ifstream in(entry.path());
    double maxDiff = 0, x, y, z, d;
    std::string line;
    while (std::getline(in, line) && compared < ours.distance.size()) {
      std::istringstream s(line);
      if (!(s >> x >> y >> z >> d)) continue;
      maxDiff = std::max(maxDiff, std::fabs(d - ours.distance[compared]));
      ++compared;
    }
    return maxDiff;
  }
  return NAN;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t nCompared = argc > 1 ? std::stoul(argv[1]) : 500000;
  const std::size_t nReference = argc > 2 ? std::stoul(argv[2]) : 1000000;
  const int repeats = argc > 3 ? std::stoi(argv[3]) : 3;
  Rng rng(deriveSeed(kDefaultSeed, 128));
  const std::vector<float> e1 = sampleTerrain(nReference, rng, false);
  const std::vector<float> e2 = sampleTerrain(nCompared, rng, true);

  // Ours: best of `repeats` (the machine is shared), tree build timed apart.
  double best = 1e30, bestBuild = 1e30, bestQuery = 1e30, bestPlainBuild = 1e30, bestPlainQuery = 1e30;
  std::size_t mismatches = 0;
  C2CResult ours;
  for (int r = 0; r < repeats; ++r) {
    // The whole C2C as the engine runs it (Z-ordered reference tree + Z-ordered queries) ...
    double t0 = now();
    ours = computeC2C(e1.data(), nReference, e2.data(), nCompared);
    best = std::min(best, now() - t0);
    // ... and its two parts, timed apart.
    t0 = now();
    const SortedKdTree reference(e1.data(), nReference, MortonGrid::PerAxis);  // as computeC2C
    const double t1 = now();
    const C2CResult again = computeC2C(reference.tree(), e2.data(), nCompared);
    bestBuild = std::min(bestBuild, t1 - t0);
    bestQuery = std::min(bestQuery, now() - t1);
    // A plain k-d tree on the input order, queries in input order (nearestBatch): the baseline
    // that Z-ordering improves on.
    t0 = now();
    const KdTree plain(e1.data(), nReference);
    const double t2 = now();
    const std::vector<std::uint32_t> nn = plain.nearestBatch(e2.data(), nCompared);
    bestPlainBuild = std::min(bestPlainBuild, t2 - t0);
    bestPlainQuery = std::min(bestPlainQuery, now() - t2);
    for (std::size_t i = 0; i < nCompared; i += 997)
      if (again.distance[i] != ours.distance[i] || nn[i] != ours.nearest[i]) mismatches++;
  }

  const fs::path dir = fs::temp_directory_path() / ("dc3dcd_bench_c2c_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  writePlyXyz((dir / "e1.ply").string(), e1);
  writePlyXyz((dir / "e2.ply").string(), e2);
  CloudCompareRun cc;
  const bool haveCloudCompare = std::system("command -v CloudCompare >/dev/null && command -v xvfb-run >/dev/null") == 0;
  double maxDiff = NAN;
  std::size_t checked = 0;
  if (haveCloudCompare) {
    for (int r = 0; r < repeats; ++r) {
      const CloudCompareRun run = runCloudCompare(dir, false);
      if (!run.ok) break;
      if (!cc.ok || run.total < cc.total) cc.total = run.total;
      if (!cc.ok || run.processed < cc.processed) cc.processed = run.processed;
      if (!cc.ok || run.compute < cc.compute) cc.compute = run.compute;
      cc.ok = true;
    }
    if (cc.ok && runCloudCompare(dir, true).ok) maxDiff = crossCheck(dir, ours, checked);
  }
  fs::remove_all(dir);

  std::cout << "{\"bench\":\"c2c\",\"n_compared\":" << nCompared << ",\"n_reference\":" << nReference
            << ",\"threads\":" << omp_get_max_threads()
            << ",\"ours_s\":" << json(best) << ",\"ours_tree_build_s\":" << json(bestBuild)
            << ",\"ours_query_s\":" << json(bestQuery) << ",\"plain_kdtree_build_s\":" << json(bestPlainBuild)
            << ",\"plain_kdtree_query_s\":" << json(bestPlainQuery) << ",\"sampled_mismatches\":" << mismatches
            << ",\"cloudcompare_total_s\":" << json(cc.total)
            << ",\"cloudcompare_processed_s\":" << json(cc.processed)
            << ",\"cloudcompare_compute_s\":" << json(cc.compute)
            << ",\"ratio\":" << json(best / cc.compute) << ",\"ratio_vs_processed\":" << json(best / cc.processed)
            << ",\"max_abs_diff_vs_cloudcompare\":" << json(maxDiff) << ",\"cross_checked\":" << checked << "}"
            << std::endl;
  return 0;
}
