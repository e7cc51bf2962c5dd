#include "cluster/nearest_centroid.h"

#include <cblas.h>
#include <omp.h>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>

#include "common/error.h"
#include "common/parallel_chunks.h"
#include "compute/compute_threads.h"

namespace dc3dcd {

namespace {

// Each thread runs its own single-threaded GEMM on its own tile: measured here (OpenBLAS 0.3.21
// pthread, 2 cores, 1000 × 64 centroids) 190 GFLOP/s, against 130 GFLOP/s for one 2-thread GEMM
// per tile; SingleThreadedBlas (compute/compute_threads.h) keeps OpenBLAS out of the way.

// Tile height so that tileRows × K products take about 2 MiB (they are written by the GEMM and
// read back at once by the argmin): measured flat between 256 and 1024 rows for K = 1000.
int chooseTileRows(int k, int requested, std::int64_t n) {
  std::int64_t rows = requested > 0 ? requested : std::clamp<std::int64_t>((512 * 1024) / k, 64, 4096);
  return int(std::max<std::int64_t>(1, std::min(rows, n)));
}

float squaredNorm(const float* x, int d) {
  float s = 0.f;
#pragma omp simd reduction(+ : s)
  for (int j = 0; j < d; ++j) s += x[j] * x[j];
  return s;
}

// The fused argmin on one row of products: score_k = ‖c_k‖² − 2 x·c_k (‖x‖² does not change the
// argmin). Scalar form; both forms compute the same float value per k (2·dot is exact).
void argminScalar(const float* dots, const float* cnorm, int k, std::int32_t* label, float* score) {
  float best = std::numeric_limits<float>::infinity();
  std::int32_t arg = 0;
  for (int c = 0; c < k; ++c) {
    const float v = cnorm[c] - 2.f * dots[c];
    if (v < best) {
      best = v;
      arg = c;
    }
  }
  *label = arg;
  *score = best;
}

#if defined(__x86_64__) && defined(__GNUC__)
// AVX2 form: 4 accumulators × 8 lanes keep a running minimum and its index (four independent
// chains: one chain is bound by the compare → blend latency). Each lane sees its ids in
// increasing order, so a strict < keeps the smallest id per lane; accumulators and lanes are then
// merged with ties to the smallest id, then the tail: the same answer as argminScalar.
__attribute__((target("avx2,fma"))) inline void argminStep(const float* dots, const float* cnorm, int c,
                                                           __m256& best, __m256i& bestId) {
  const __m256 v = _mm256_fmadd_ps(_mm256_loadu_ps(dots + c), _mm256_set1_ps(-2.f), _mm256_loadu_ps(cnorm + c));
  const __m256 lt = _mm256_cmp_ps(v, best, _CMP_LT_OQ);
  best = _mm256_blendv_ps(best, v, lt);
  const __m256i id = _mm256_add_epi32(_mm256_set1_epi32(c), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  bestId = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(bestId), _mm256_castsi256_ps(id), lt));
}

// Keeps in (best, bestId) the lexicographically smaller of (value, id) per lane.
__attribute__((target("avx2,fma"))) inline void argminMerge(__m256& best, __m256i& bestId, __m256 other,
                                                            __m256i otherId) {
  const __m256 lt = _mm256_cmp_ps(other, best, _CMP_LT_OQ);
  const __m256 eq = _mm256_cmp_ps(other, best, _CMP_EQ_OQ);
  const __m256 smallerId = _mm256_castsi256_ps(_mm256_cmpgt_epi32(bestId, otherId));
  const __m256 take = _mm256_or_ps(lt, _mm256_and_ps(eq, smallerId));
  best = _mm256_blendv_ps(best, other, take);
  bestId = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(bestId), _mm256_castsi256_ps(otherId), take));
}

__attribute__((target("avx2,fma"))) void argminAvx2(const float* dots, const float* cnorm, int k,
                                                    std::int32_t* label, float* score) {
  const __m256 inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  __m256 b0 = inf, b1 = inf, b2 = inf, b3 = inf;
  __m256i i0 = _mm256_setzero_si256(), i1 = i0, i2 = i0, i3 = i0;
  int c = 0;
  for (; c + 32 <= k; c += 32) {
    argminStep(dots, cnorm, c, b0, i0);
    argminStep(dots, cnorm, c + 8, b1, i1);
    argminStep(dots, cnorm, c + 16, b2, i2);
    argminStep(dots, cnorm, c + 24, b3, i3);
  }
  for (; c + 8 <= k; c += 8) argminStep(dots, cnorm, c, b0, i0);
  argminMerge(b0, i0, b1, i1);
  argminMerge(b2, i2, b3, i3);
  argminMerge(b0, i0, b2, i2);
  const __m256 best = b0;
  const __m256i bestId = i0;
  alignas(32) float lanes[8];
  alignas(32) std::int32_t laneIds[8];
  _mm256_store_ps(lanes, best);
  _mm256_store_si256(reinterpret_cast<__m256i*>(laneIds), bestId);
  float b = lanes[0];
  std::int32_t arg = laneIds[0];
  for (int j = 1; j < 8; ++j)
    if (lanes[j] < b || (lanes[j] == b && laneIds[j] < arg)) {
      b = lanes[j];
      arg = laneIds[j];
    }
  for (; c < k; ++c) {
    const float v = cnorm[c] - 2.f * dots[c];
    if (v < b) {
      b = v;
      arg = c;
    }
  }
  *label = arg;
  *score = b;
}
#endif

using ArgminFn = void (*)(const float*, const float*, int, std::int32_t*, float*);
ArgminFn chooseArgmin() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return argminAvx2;
#endif
  return argminScalar;
}

}  // namespace

int resolveThreads(const TilingOptions& tiling) {
  return std::max(1, tiling.threads > 0 ? tiling.threads : computeThreads());
}

void requireFinite(const float* data, std::int64_t n, int d, const char* what) {
  const std::int64_t total = n * std::int64_t(d);
  std::int64_t firstBad = total;
#pragma omp parallel for reduction(min : firstBad)
  for (std::int64_t i = 0; i < total; ++i)
    if (!std::isfinite(data[i]) && i < firstBad) firstBad = i;
  if (firstBad == total) return;
  std::ostringstream s;
  s << what << ": row " << firstBad / d << ", column " << firstBad % d << " is "
    << data[firstBad] << " (expected a finite value)";
  throw Error(s.str());
}

double assignToNearestCentroid(const float* data, std::int64_t n, int d, const float* centroids,
                               int k, std::int32_t* labels, float* squaredDistances,
                               const TilingOptions& tiling, Progress& progress) {
  if (n <= 0) return 0.0;
  if (k <= 0 || d <= 0) throw Error("nearest centroid: need k >= 1 centroids of dimension d >= 1");
  const int tileRows = chooseTileRows(k, tiling.tileRows, n);
  const std::int64_t tiles = (n + tileRows - 1) / tileRows;
  const ArgminFn argmin = chooseArgmin();

  std::vector<float> cnorm(k);
  for (int c = 0; c < k; ++c) cnorm[c] = squaredNorm(centroids + std::int64_t(c) * d, d);

  std::vector<double> tileInertia(tiles, 0.0);
  std::atomic<std::int64_t> done{0};
  SingleThreadedBlas blasGuard;
  parallelForChunks<std::vector<float>>(std::size_t(tiles), progress, [&](std::size_t t, std::vector<float>& dots) {
    dots.resize(std::size_t(tileRows) * k);
    const std::int64_t begin = std::int64_t(t) * tileRows;
    const int rows = int(std::min<std::int64_t>(tileRows, n - begin));
    const float* x = data + begin * d;
    // dots (rows × k) = x (rows × d) · centroidsᵀ: the same column-major sgemm ('T', 'N') call
    // LibTorch's mm made here before, so the products (and the k-means results) are unchanged.
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, rows, k, d, 1.f, x, d, centroids, d, 0.f, dots.data(), k);
    double sum = 0.0;
    for (int r = 0; r < rows; ++r) {
      float score;
      argmin(dots.data() + std::size_t(r) * k, cnorm.data(), k, labels + begin + r, &score);
      const float dist = std::max(0.f, squaredNorm(x + std::int64_t(r) * d, d) + score);
      if (squaredDistances) squaredDistances[begin + r] = dist;
      sum += dist;
    }
    tileInertia[t] = sum;
    const std::int64_t finished = ++done;
    if (finished % std::max<std::int64_t>(1, tiles / 64) == 0)
      progress.report(double(finished) / double(tiles), "assigning to nearest centroids");
  }, resolveThreads(tiling));
  double total = 0.0;
  for (double v : tileInertia) total += v;
  return total;
}

std::vector<std::int32_t> nearestCentroids(const float* data, std::int64_t n, int d,
                                           const std::vector<float>& centroids,
                                           const TilingOptions& tiling, Progress& progress) {
  if (d <= 0 || centroids.empty() || centroids.size() % std::size_t(d) != 0)
    throw Error("nearest centroid: the centroid array is not a whole number of rows of dimension " +
                std::to_string(d));
  std::vector<std::int32_t> labels(std::size_t(std::max<std::int64_t>(n, 0)));
  assignToNearestCentroid(data, n, d, centroids.data(), int(centroids.size() / d), labels.data(),
                          nullptr, tiling, progress);
  return labels;
}

double inertia(const float* data, std::int64_t n, int d, const std::vector<float>& centroids,
               const TilingOptions& tiling) {
  if (d <= 0 || centroids.empty() || centroids.size() % std::size_t(d) != 0)
    throw Error("inertia: the centroid array is not a whole number of rows of dimension " +
                std::to_string(d));
  std::vector<std::int32_t> labels(std::size_t(std::max<std::int64_t>(n, 0)));
  return assignToNearestCentroid(data, n, d, centroids.data(), int(centroids.size() / d),
                                 labels.data(), nullptr, tiling);
}

}  // namespace dc3dcd
