// The nearest-centroid search every k-means step and every pseudo-label assignment runs
// (reference-method.md §4.3-4.4): exact squared L2 through the expansion ‖x‖² − 2x·c + ‖c‖², the
// x·c products from a float32 BLAS GEMM on tiles of points (the n × K distance matrix is never
// stored) and the argmin fused per row, tiles spread over threads. faiss's exact index computes
// the same expansion. Plain pointers and std::vector in, no torch types out.
#pragma once

#include <cstdint>
#include <vector>

#include "common/progress.h"

namespace dc3dcd {

// How the kernel is spread: `threads` 0 = the engine's thread count (computeThreads());
// `tileRows` 0 = chosen from K so one tile's products (tileRows × K floats) stay in cache. The
// result does not depend on `threads`; it depends on `tileRows` only through GEMM rounding.
struct TilingOptions {
  int threads = 0;
  int tileRows = 0;
};

// Nearest of the k centroids (k × d, row-major) for each of the n rows of `data` (n × d,
// row-major): labels[i] in [0, k), ties (equal computed scores) to the smallest centroid id — two
// identical centroids in different GEMM columns may score a last-bit apart, as in faiss. When not null,
// squaredDistances[i] receives ‖x_i − c_label‖², clamped at 0 (the expansion can round below 0).
// Returns the inertia, Σ_i ‖x_i − c_label‖², summed in double in row order. Input must be finite
// (callers validate once; see requireFinite).
double assignToNearestCentroid(const float* data, std::int64_t n, int d, const float* centroids,
                               int k, std::int32_t* labels, float* squaredDistances = nullptr,
                               const TilingOptions& tiling = {}, Progress& progress = noProgress());

// Convenience form returning the labels.
std::vector<std::int32_t> nearestCentroids(const float* data, std::int64_t n, int d,
                                           const std::vector<float>& centroids,
                                           const TilingOptions& tiling = {},
                                           Progress& progress = noProgress());

// Σ_i min_k ‖x_i − c_k‖² (the k-means objective) for the given centroids.
double inertia(const float* data, std::int64_t n, int d, const std::vector<float>& centroids,
               const TilingOptions& tiling = {});

// Throws Error naming `what`, the row and the column of the first NaN or infinity.
void requireFinite(const float* data, std::int64_t n, int d, const char* what);

// The number of threads TilingOptions resolves to.
int resolveThreads(const TilingOptions& tiling);

}  // namespace dc3dcd
