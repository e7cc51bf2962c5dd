#include "cluster/kmeans.h"

#include <omp.h>

#include <algorithm>
#include <sstream>

#include "cluster/kmeans_seeding.h"
#include "common/error.h"
#include "common/log.h"

namespace dc3dcd {

namespace {

// Independent random streams of one k-means run, derived from its seed.
enum Stream : std::uint64_t { kSeedingStream = 1, kSampleStream = 2, kSplitStream = 3 };

void validate(std::int64_t n, int d, const KMeansOptions& o) {
  if (d < 1) throw Error("k-means: the feature dimension must be at least 1 (got " + std::to_string(d) + ")");
  if (o.k < 1) throw Error("k-means: the number of clusters K must be at least 1 (got " + std::to_string(o.k) + ")");
  if (o.iterations < 0) throw Error("k-means: the number of iterations must be >= 0 (got " + std::to_string(o.iterations) + ")");
  if (n < o.k)
    throw Error("k-means: " + std::to_string(n) + " points for K = " + std::to_string(o.k) +
                " clusters (need at least K points)");
}

std::vector<float> initialCentroids(const float* data, std::int64_t n, int d, const KMeansOptions& o,
                                    Progress& progress) {
  Rng rng(deriveSeed(o.seed, kSeedingStream));
  if (o.init == KMeansInit::Random) return gatherRows(data, d, randomSeedRows(n, o.k, rng));
  if (o.plusPlusSampleSize <= 0 || o.plusPlusSampleSize >= n)
    return gatherRows(data, d, kmeansPlusPlusRows(data, n, d, o.k, rng, 0, o.tiling, progress));
  // Seed on a sample: k-means++ costs k·trials·n·d, Lloyd only k·n·d per iteration.
  Rng sampleRng(deriveSeed(o.seed, kSampleStream));
  const std::int64_t m = std::max<std::int64_t>(o.plusPlusSampleSize, o.k);
  std::vector<std::int64_t> sample = randomSeedRows(n, int(std::min<std::int64_t>(m, n)), sampleRng);
  std::sort(sample.begin(), sample.end());
  const std::vector<float> subset = gatherRows(data, d, sample);
  const std::vector<std::int64_t> rows =
      kmeansPlusPlusRows(subset.data(), std::int64_t(sample.size()), d, o.k, rng, 0, o.tiling, progress);
  return gatherRows(subset.data(), d, rows);
}

std::vector<std::int64_t> sizesOf(const std::vector<std::int32_t>& labels, int k) {
  std::vector<std::int64_t> sizes(k, 0);
  for (std::int32_t l : labels) ++sizes[l];
  return sizes;
}

}  // namespace

void updateCentroids(const float* data, std::int64_t n, int d, const std::int32_t* labels, int k,
                     std::vector<float>& centroids, std::vector<double>& counts, int threads) {
  std::vector<double> sums(std::size_t(k) * d, 0.0);
  std::vector<std::int64_t> sizes(k, 0);
  // faiss's scheme: thread t owns clusters [k·t/T, k·(t+1)/T) and scans all points, so every sum
  // runs in point order whatever T is.
#pragma omp parallel num_threads(std::max(1, threads))
  {
    const int t = omp_get_thread_num(), T = omp_get_num_threads();
    const int c0 = int(std::int64_t(k) * t / T), c1 = int(std::int64_t(k) * (t + 1) / T);
    for (std::int64_t i = 0; i < n; ++i) {
      const int c = labels[i];
      if (c < c0 || c >= c1) continue;
      ++sizes[c];
      double* s = &sums[std::size_t(c) * d];
      const float* x = data + i * d;
      for (int j = 0; j < d; ++j) s[j] += x[j];
    }
  }
  centroids.assign(std::size_t(k) * d, 0.f);
  counts.assign(k, 0.0);
  for (int c = 0; c < k; ++c) {
    counts[c] = double(sizes[c]);
    if (sizes[c] == 0) continue;
    for (int j = 0; j < d; ++j)
      centroids[std::size_t(c) * d + j] = float(sums[std::size_t(c) * d + j] / double(sizes[c]));
  }
}

std::int64_t splitEmptyClusters(std::vector<float>& centroids, std::vector<double>& counts, int d,
                                std::int64_t n, Rng& rng) {
  constexpr float kEps = 1.f / 1024.f;
  const int k = int(counts.size());
  // n == k leaves n − k = 0: any cluster holding two or more points is then certain to be split
  // (faiss divides by zero and gets +inf, the same outcome).
  const double spare = double(std::max<std::int64_t>(1, n - k));
  std::int64_t splits = 0;
  for (int ci = 0; ci < k; ++ci) {
    if (counts[ci] != 0.0) continue;
    int cj = 0;
    for (;; cj = (cj + 1) % k) {
      const double p = (counts[cj] - 1.0) / spare;
      if (uniform01(rng) < p) break;
    }
    float* a = &centroids[std::size_t(ci) * d];
    float* b = &centroids[std::size_t(cj) * d];
    std::copy(b, b + d, a);
    for (int j = 0; j < d; ++j) {
      const float up = 1.f + kEps, down = 1.f - kEps;
      a[j] *= (j % 2 == 0) ? up : down;
      b[j] *= (j % 2 == 0) ? down : up;
    }
    counts[ci] = counts[cj] / 2.0;
    counts[cj] -= counts[ci];
    ++splits;
  }
  return splits;
}

KMeansResult kmeans(const float* data, std::int64_t n, int d, const KMeansOptions& o, Progress& progress) {
  validate(n, d, o);
  requireFinite(data, n, d, "k-means input");
  const int threads = resolveThreads(o.tiling);
  const int steps = o.iterations + (o.finalAssignment ? 1 : 0);
  const double seedShare = o.init == KMeansInit::PlusPlus ? 0.2 : 0.0;

  KMeansResult r;
  r.k = o.k;
  r.d = d;
  {
    SubProgress seeding(progress, 0.0, seedShare);
    r.centroids = initialCentroids(data, n, d, o, seeding);
  }
  r.assignments.resize(n);
  Rng splitRng(deriveSeed(o.seed, kSplitStream));
  std::vector<double> counts;
  auto stepProgress = [&](int step) {
    const double span = (1.0 - seedShare) / std::max(1, steps);
    return SubProgress(progress, seedShare + span * step, seedShare + span * (step + 1));
  };
  for (int it = 0; it < o.iterations; ++it) {
    SubProgress sub = stepProgress(it);
    const double obj = assignToNearestCentroid(data, n, d, r.centroids.data(), o.k,
                                               r.assignments.data(), nullptr, o.tiling, sub);
    r.iterationInertia.push_back(obj);
    r.inertia = obj;
    updateCentroids(data, n, d, r.assignments.data(), o.k, r.centroids, counts, threads);
    const std::int64_t split = splitEmptyClusters(r.centroids, counts, d, n, splitRng);
    r.splits += split;
    std::ostringstream msg;
    msg << "k-means iteration " << it + 1 << "/" << o.iterations << ": objective " << obj;
    if (split) msg << ", " << split << " empty clusters split";
    logDebug(msg.str());
    progress.report(seedShare + (1.0 - seedShare) * (it + 1) / std::max(1, steps), msg.str());
  }
  if (o.finalAssignment || o.iterations == 0) {
    SubProgress sub = stepProgress(o.iterations);
    r.inertia = assignToNearestCentroid(data, n, d, r.centroids.data(), o.k, r.assignments.data(),
                                        nullptr, o.tiling, sub);
  }
  r.counts = sizesOf(r.assignments, o.k);
  progress.report(1.0, "k-means done");
  return r;
}

}  // namespace dc3dcd
