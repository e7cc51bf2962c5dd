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

void clusterSums(const float* data, std::int64_t n, int d, const std::int32_t* labels, int k,
                 std::vector<double>& sums, std::vector<double>& sizes, int threads) {
  sums.assign(std::size_t(k) * d, 0.0);
  sizes.assign(k, 0.0);
  // faiss's scheme: thread t owns clusters [k·t/T, k·(t+1)/T) and scans all points, so every sum
  // runs in point order whatever T is.
#pragma omp parallel num_threads(std::max(1, threads))
  {
    const int t = omp_get_thread_num(), T = omp_get_num_threads();
    const int c0 = int(std::int64_t(k) * t / T), c1 = int(std::int64_t(k) * (t + 1) / T);
    for (std::int64_t i = 0; i < n; ++i) {
      const int c = labels[i];
      if (c < c0 || c >= c1) continue;
      sizes[c] += 1.0;
      double* s = &sums[std::size_t(c) * d];
      const float* x = data + i * d;
      for (int j = 0; j < d; ++j) s[j] += x[j];
    }
  }
}

void centroidsFromSums(const std::vector<double>& sums, const std::vector<double>& sizes, int d,
                       std::vector<float>& centroids, std::vector<double>& counts) {
  const int k = int(sizes.size());
  centroids.assign(std::size_t(k) * d, 0.f);
  counts = sizes;
  for (int c = 0; c < k; ++c) {
    if (sizes[c] == 0) continue;
    for (int j = 0; j < d; ++j) centroids[std::size_t(c) * d + j] = float(sums[std::size_t(c) * d + j] / sizes[c]);
  }
}

void updateCentroids(const float* data, std::int64_t n, int d, const std::int32_t* labels, int k,
                     std::vector<float>& centroids, std::vector<double>& counts, int threads) {
  std::vector<double> sums, sizes;
  clusterSums(data, n, d, labels, k, sums, sizes, threads);
  centroidsFromSums(sums, sizes, d, centroids, counts);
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
  return kmeans(data, n, d, o, nullptr, progress);
}

KMeansResult kmeans(const float* data, std::int64_t n, int d, const KMeansOptions& o, Collectives* ranks,
                    Progress& progress) {
  if (ranks && ranks->size() <= 1) ranks = nullptr;  // alone: the one-process code path, bit for bit
  // Across ranks: the rows of all ranks are one data set, rank 0's first.
  std::int64_t total = n, offset = 0;
  if (ranks) {
    std::vector<double> rows(std::size_t(ranks->size()), 0.0);
    rows[std::size_t(ranks->rank())] = double(n);
    ranks->allreduceSum(rows.data(), rows.size());
    total = 0;
    for (int r = 0; r < ranks->size(); ++r) {
      if (r == ranks->rank()) offset = total;
      total += std::int64_t(rows[std::size_t(r)]);
    }
    if (o.init != KMeansInit::Random) throw Error("k-means across ranks: only the random seeding is distributed");
  }
  validate(total, d, o);
  requireFinite(data, n, d, "k-means input");
  const int threads = resolveThreads(o.tiling);
  const int steps = o.iterations + (o.finalAssignment ? 1 : 0);
  const double seedShare = o.init == KMeansInit::PlusPlus ? 0.2 : 0.0;

  KMeansResult r;
  r.k = o.k;
  r.d = d;
  if (!ranks) {
    SubProgress seeding(progress, 0.0, seedShare);
    r.centroids = initialCentroids(data, n, d, o, seeding);
  } else {
    // The same K rows of the whole on every rank; each rank puts in those it holds.
    Rng rng(deriveSeed(o.seed, kSeedingStream));
    const std::vector<std::int64_t> rows = randomSeedRows(total, o.k, rng);
    r.centroids.assign(std::size_t(o.k) * d, 0.f);
    for (std::size_t c = 0; c < rows.size(); ++c)
      if (rows[c] >= offset && rows[c] < offset + n)
        std::copy(data + (rows[c] - offset) * d, data + (rows[c] - offset + 1) * d, r.centroids.begin() + c * d);
    ranks->allreduceSum(r.centroids.data(), r.centroids.size());
  }
  r.assignments.resize(n);
  Rng splitRng(deriveSeed(o.seed, kSplitStream));
  std::vector<double> counts, sums, sizes;
  auto stepProgress = [&](int step) {
    const double span = (1.0 - seedShare) / std::max(1, steps);
    return SubProgress(progress, seedShare + span * step, seedShare + span * (step + 1));
  };
  // This rank's rows to the current centroids; their objective.
  auto assign = [&](SubProgress& sub) {
    return assignToNearestCentroid(data, n, d, r.centroids.data(), o.k, r.assignments.data(), nullptr, o.tiling, sub);
  };
  for (int it = 0; it < o.iterations; ++it) {
    SubProgress sub = stepProgress(it);
    double obj = assign(sub);
    if (!ranks) {
      updateCentroids(data, n, d, r.assignments.data(), o.k, r.centroids, counts, threads);
    } else {
      // One buffer: per-cluster sums, sizes, then the objective.
      clusterSums(data, n, d, r.assignments.data(), o.k, sums, sizes, threads);
      sums.insert(sums.end(), sizes.begin(), sizes.end());
      sums.push_back(obj);
      ranks->allreduceSum(sums.data(), sums.size());
      obj = sums.back();
      sizes.assign(sums.end() - 1 - o.k, sums.end() - 1);
      sums.resize(std::size_t(o.k) * d);
      centroidsFromSums(sums, sizes, d, r.centroids, counts);
    }
    r.iterationInertia.push_back(obj);
    r.inertia = obj;
    const std::int64_t split = splitEmptyClusters(r.centroids, counts, d, total, splitRng);
    r.splits += split;
    std::ostringstream msg;
    msg << "k-means iteration " << it + 1 << "/" << o.iterations << ": objective " << obj;
    if (split) msg << ", " << split << " empty clusters split";
    logDebug(msg.str());
    progress.report(seedShare + (1.0 - seedShare) * (it + 1) / std::max(1, steps), msg.str());
  }
  if (o.finalAssignment || o.iterations == 0) {
    SubProgress sub = stepProgress(o.iterations);
    r.inertia = assign(sub);
  }
  r.counts = sizesOf(r.assignments, o.k);
  if (ranks) {
    std::vector<double> all(r.counts.begin(), r.counts.end());
    all.push_back(r.inertia);
    ranks->allreduceSum(all.data(), all.size());
    r.inertia = all.back();
    for (int c = 0; c < o.k; ++c) r.counts[std::size_t(c)] = std::int64_t(all[std::size_t(c)]);
  }
  progress.report(1.0, "k-means done");
  return r;
}

}  // namespace dc3dcd
