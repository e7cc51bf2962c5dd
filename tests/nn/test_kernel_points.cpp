// Kernel dispositions: centre at the origin, mean radius 1, deterministic, cache = regeneration;
// per-layer placement is a rigid rotation plus a small jitter. With DC3DCD_WRITE_KERNELS=1 the
// first case (re)writes the committed cache resources/kernels/k_0KK_center.{txt,ply}.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "nn/kernel_points.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

double radiusOf(const std::vector<double>& p, int i) {
  return std::sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] + p[3 * i + 2] * p[3 * i + 2]);
}

void checkUnitDisposition(const std::vector<double>& p, int k) {
  REQUIRE(int(p.size()) == 3 * k);
  CHECK_NEAR(radiusOf(p, 0), 0.0, 1e-12);
  double mean = 0, minPair = 1e9;
  for (int i = 1; i < k; ++i) mean += radiusOf(p, i);
  CHECK_NEAR(mean / (k - 1), 1.0, 1e-9);
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j) {
      const double dx = p[3 * i] - p[3 * j], dy = p[3 * i + 1] - p[3 * j + 1], dz = p[3 * i + 2] - p[3 * j + 2];
      minPair = std::min(minPair, std::sqrt(dx * dx + dy * dy + dz * dz));
    }
  // Repulsion spreads the points: no two closer than a third of the mean radius.
  CHECK(minPair > 0.33);
}

}  // namespace

TEST_CASE("cached dispositions exist, are well formed and equal the regeneration") {
  const std::string dir = defaultKernelCacheDir();
  const bool write = std::getenv("DC3DCD_WRITE_KERNELS") != nullptr;
  for (int k : {15, 25}) {
    const std::string base = kernelCacheBase(dir, k);
    if (write) {
      std::filesystem::create_directories(dir);
      writeKernelDisposition(base, optimiseKernelDisposition(k, kKernelDispositionSeed));
    }
    REQUIRE(std::filesystem::exists(base + ".txt"));
    CHECK(std::filesystem::exists(base + ".ply"));
    const std::vector<double> cached = readKernelDisposition(base + ".txt", k);
    checkUnitDisposition(cached, k);
    if (k == 15) {  // the regeneration a machine without the cache would do (25 takes longer)
      const std::vector<double> fresh = optimiseKernelDisposition(k, kKernelDispositionSeed);
      for (std::size_t i = 0; i < fresh.size(); ++i) CHECK_NEAR(fresh[i], cached[i], 1e-12);
    }
  }
}

TEST_CASE("optimisation is deterministic and seed-dependent") {
  KernelOptimisation few;
  few.tries = 3;
  const auto a = optimiseKernelDisposition(10, 7, few), b = optimiseKernelDisposition(10, 7, few);
  const auto c = optimiseKernelDisposition(10, 8, few);
  CHECK(a == b);
  CHECK(a != c);
  checkUnitDisposition(a, 10);
}

TEST_CASE("malformed cache is an error naming the file") {
  const std::string path = dc3dcd::test::tempDir() + "/k_003_center.txt";
  { std::ofstream(path) << "0 0 0\n1 2\n"; }
  CHECK_THROWS_WITH(readKernelDisposition(path, 3), "k_003_center.txt: line 2");
  { std::ofstream(path) << "0 0 0\n1 2 3\n"; }
  CHECK_THROWS_WITH(readKernelDisposition(path, 3), "expected 3 kernel points, found 2");
}

TEST_CASE("layer placement: rigid rotation scaled to the radius, 1 % jitter") {
  const std::vector<double> unit = unitKernelDisposition(15);
  Rng rng(42), rngNoJitter(42);
  const std::vector<float> placed = placeKernelPoints(unit, 3.0, rng);
  const std::vector<float> rigid = placeKernelPoints(unit, 3.0, rngNoJitter, 0.0);
  // Without jitter all pairwise distances are preserved (× radius).
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j) {
      double du = 0, dr = 0;
      for (int a = 0; a < 3; ++a) {
        du += std::pow(unit[3 * i + a] - unit[3 * j + a], 2);
        dr += std::pow(double(rigid[3 * i + a]) - rigid[3 * j + a], 2);
      }
      CHECK_NEAR(std::sqrt(dr), 3.0 * std::sqrt(du), 1e-5);
    }
  // The rotation is not the identity, and the jitter is small (σ = 0.03 here).
  double moved = 0, jitter2 = 0;
  for (int i = 0; i < 45; ++i) {
    moved = std::max(moved, std::fabs(rigid[i] - 3.0 * unit[i]));
    jitter2 += std::pow(double(placed[i]) - rigid[i], 2);
  }
  CHECK(moved > 0.1);
  // Same seed, same rotation (the jittered run draws the same frame first).
  const double rms = std::sqrt(jitter2 / 45);
  CHECK(rms > 0.01 && rms < 0.06);
  Rng again(42);
  CHECK(placeKernelPoints(unit, 3.0, again) == placed);
}
