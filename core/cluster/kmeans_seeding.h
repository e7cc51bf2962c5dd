// Initial centroids for k-means: the reference's K distinct random data points (faiss's random
// permutation, reference-method.md §4.3 point 2) and greedy k-means++ as scikit-learn implements
// it (several candidates per step, the one lowering the potential most is kept). Both return row
// indices into the data, so callers can gather, log or test them; the same Rng state gives the
// same rows.
#pragma once

#include <cstdint>
#include <vector>

#include "cluster/nearest_centroid.h"
#include "common/progress.h"
#include "common/rng.h"

namespace dc3dcd {

// k distinct row indices out of [0, n), uniformly (a partial Fisher–Yates shuffle that stores
// only the swapped entries, so n may be 10^7 and more). Throws Error when n < k.
std::vector<std::int64_t> randomSeedRows(std::int64_t n, int k, Rng& rng);

// Greedy k-means++ (Arthur & Vassilvitskii 2007, scikit-learn's `_kmeans_plusplus`): the first
// centre uniformly; then `localTrials` candidates (0 = 2 + ⌊ln k⌋, scikit-learn's default) are
// drawn with probability ∝ D(x)², the squared distance to the nearest chosen centre, and the
// candidate giving the smallest Σ D² is kept. Costs k · localTrials · n · d: run it on a sample
// for large n (KMeansOptions::plusPlusSampleSize does).
std::vector<std::int64_t> kmeansPlusPlusRows(const float* data, std::int64_t n, int d, int k,
                                             Rng& rng, int localTrials = 0,
                                             const TilingOptions& tiling = {},
                                             Progress& progress = noProgress());

// The rows `rows` of `data` (n × d) as a rows.size() × d array.
std::vector<float> gatherRows(const float* data, int d, const std::vector<std::int64_t>& rows);

}  // namespace dc3dcd
