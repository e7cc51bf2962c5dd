// KPConv kernel dispositions (reference-method.md §2.1): the unit disposition of K points
// (point 0 at the centre, K − 1 placed by the repulsion/attraction optimisation, best of 100
// tries, rescaled to mean radius 1), its cache under resources/kernels/, and the per-layer
// placement (scale to the kernel radius, random orthonormal frame, 1 % jitter). No Torch here.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/rng.h"

namespace dc3dcd {

// The seed of the cached unit dispositions: fixed, so a missing cache file regenerates the same
// points on every machine (the run's --seed only drives the per-layer rotation and jitter).
constexpr std::uint64_t kKernelDispositionSeed = 0x4B50436F6E76ull;  // "KPConv"

struct KernelOptimisation {
  int tries = 100;            // independent random starts; the best final gradient wins
  int maxIterations = 10000;
  double stopThreshold = 1e-5;  // stop when gradient norms change less than this
};

// K × 3 interleaved doubles: point 0 at the origin, mean distance of the others to it = 1.
// Deterministic for (K, seed, options), whatever the thread count.
std::vector<double> optimiseKernelDisposition(int kernelPoints, std::uint64_t seed,
                                              const KernelOptimisation& options = {});

// "<dir>/k_015_center" for K = 15 (add ".txt" / ".ply").
std::string kernelCacheBase(const std::string& directory, int kernelPoints);
// The folder the cache is read from: <resources>/kernels (common/resources.h).
std::string defaultKernelCacheDir();

// The unit disposition for K points: read from the cache (.txt) if present, otherwise generated
// with kKernelDispositionSeed (the same points the committed cache holds). Throws Error naming
// the file if the cache exists but is malformed.
std::vector<double> unitKernelDisposition(int kernelPoints,
                                          const std::string& cacheDir = defaultKernelCacheDir());

// Reads / writes the cache: .txt (one "x y z" per line, full double precision) and an ASCII .ply
// (for viewing). Writes are atomic.
std::vector<double> readKernelDisposition(const std::string& txtPath, int kernelPoints);
void writeKernelDisposition(const std::string& basePath, const std::vector<double>& points);

// A layer's kernel points (K × 3 floats): unit disposition × radius, rotated by a random
// orthonormal frame, plus Gaussian jitter of σ = jitter × radius on every coordinate.
std::vector<float> placeKernelPoints(const std::vector<double>& unit, double radius, Rng& rng,
                                     double jitter = 0.01);

}  // namespace dc3dcd
