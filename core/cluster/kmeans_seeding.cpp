#include "cluster/kmeans_seeding.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "common/error.h"

namespace dc3dcd {

namespace {

void requireEnoughPoints(std::int64_t n, int k, const char* what) {
  if (k < 1) throw Error(std::string(what) + ": the number of clusters must be at least 1 (got " +
                         std::to_string(k) + ")");
  if (n < k)
    throw Error(std::string(what) + ": " + std::to_string(n) + " points for K = " +
                std::to_string(k) + " clusters (need at least K points)");
}

float squaredDistance(const float* a, const float* b, int d) {
  float s = 0.f;
#pragma omp simd reduction(+ : s)
  for (int j = 0; j < d; ++j) {
    const float t = a[j] - b[j];
    s += t * t;
  }
  return s;
}

// Fixed blocks make the per-candidate potentials (sums over all points) independent of the
// thread count: each block is summed in row order, then the blocks in block order.
constexpr std::int64_t kBlock = 4096;

// scikit-learn's np.searchsorted(cumsum, r) (side "left"): the first i with cumsum[i] >= r,
// clipped to the last row.
std::int64_t searchSorted(const std::vector<double>& cumsum, double r) {
  const auto it = std::lower_bound(cumsum.begin(), cumsum.end(), r);
  return std::min<std::int64_t>(it - cumsum.begin(), std::int64_t(cumsum.size()) - 1);
}

}  // namespace

std::vector<std::int64_t> randomSeedRows(std::int64_t n, int k, Rng& rng) {
  requireEnoughPoints(n, k, "k-means random initialisation");
  std::unordered_map<std::int64_t, std::int64_t> swapped;  // position -> row, where not identity
  auto at = [&](std::int64_t i) {
    const auto it = swapped.find(i);
    return it == swapped.end() ? i : it->second;
  };
  std::vector<std::int64_t> rows(k);
  for (int i = 0; i < k; ++i) {
    const std::int64_t j = i + std::int64_t(uniformIndex(rng, std::uint64_t(n - i)));
    const std::int64_t rowJ = at(j);
    swapped[j] = at(i);
    rows[i] = rowJ;
  }
  return rows;
}

std::vector<std::int64_t> kmeansPlusPlusRows(const float* data, std::int64_t n, int d, int k,
                                             Rng& rng, int localTrials,
                                             const TilingOptions& tiling, Progress& progress) {
  requireEnoughPoints(n, k, "k-means++ initialisation");
  const int trials = localTrials > 0 ? localTrials : 2 + int(std::log(double(k)));
  const int threads = resolveThreads(tiling);
  const std::int64_t blocks = (n + kBlock - 1) / kBlock;

  std::vector<std::int64_t> rows;
  rows.reserve(k);
  rows.push_back(std::int64_t(uniformIndex(rng, std::uint64_t(n))));
  std::vector<float> closest(n);  // D(x)²: squared distance to the nearest chosen centre
  {
    const float* c0 = data + rows[0] * d;
#pragma omp parallel for num_threads(threads)
    for (std::int64_t i = 0; i < n; ++i) closest[i] = squaredDistance(data + i * d, c0, d);
  }
  std::vector<double> cumsum(n);
  std::vector<double> blockPot(std::size_t(blocks) * trials);
  std::vector<std::int64_t> candidates(trials);

  for (int c = 1; c < k; ++c) {
    progress.checkCancel();
    double running = 0.0;
    for (std::int64_t i = 0; i < n; ++i) cumsum[i] = running += closest[i];
    const double potential = running;
    for (int t = 0; t < trials; ++t) candidates[t] = searchSorted(cumsum, uniform01(rng) * potential);

    // Potential of each candidate: Σ_i min(D(x_i)², ‖x_i − candidate‖²).
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t b = 0; b < blocks; ++b) {
      double* pot = &blockPot[b * trials];
      std::fill(pot, pot + trials, 0.0);
      const std::int64_t end = std::min(n, (b + 1) * kBlock);
      for (std::int64_t i = b * kBlock; i < end; ++i)
        for (int t = 0; t < trials; ++t)
          pot[t] += std::min(closest[i], squaredDistance(data + i * d, data + candidates[t] * d, d));
    }
    int best = 0;
    double bestPot = std::numeric_limits<double>::infinity();
    for (int t = 0; t < trials; ++t) {
      double pot = 0.0;
      for (std::int64_t b = 0; b < blocks; ++b) pot += blockPot[b * trials + t];
      if (pot < bestPot) {  // ties to the first candidate, as np.argmin
        bestPot = pot;
        best = t;
      }
    }
    const float* chosen = data + candidates[best] * d;
#pragma omp parallel for num_threads(threads)
    for (std::int64_t i = 0; i < n; ++i)
      closest[i] = std::min(closest[i], squaredDistance(data + i * d, chosen, d));
    rows.push_back(candidates[best]);
    if (c % 16 == 0) progress.report(double(c) / k, "k-means++ seeding");
  }
  return rows;
}

std::vector<float> gatherRows(const float* data, int d, const std::vector<std::int64_t>& rows) {
  std::vector<float> out(rows.size() * std::size_t(d));
  for (std::size_t r = 0; r < rows.size(); ++r)
    std::copy(data + rows[r] * d, data + (rows[r] + 1) * d, out.begin() + r * d);
  return out;
}

}  // namespace dc3dcd
