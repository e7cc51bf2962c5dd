// The reference's "mini-batch" k-means (PiCIE-style, reference-method.md §4.3): full k-means
// (faiss settings, 20 iterations) on the first chunk of features, then one count-weighted
// running-mean update per further chunk. Stateful, because the deep-cluster trainer produces the
// features chunk by chunk (50 batches of cylinders at a time) and never holds them all.
#pragma once

#include <cstdint>
#include <vector>

#include "cluster/kmeans.h"

namespace dc3dcd {

class StreamingKMeans {
 public:
  // `ranks` (optional, must outlive this): the chunks of all its members are one chunk, each
  // member calling init() and update() with its own rows (0 rows too) in the same order; every
  // member then holds the same centroids and counts (kmeans() across ranks).
  explicit StreamingKMeans(KMeansOptions options = {}, Collectives* ranks = nullptr);

  // §4.3 step 2: k-means on the first chunk (n × d, row-major); N_k = sizes of its final
  // assignment (finalAssignment is forced on). Starts afresh if called again (the reference
  // recomputes the centroids from scratch every epoch).
  void init(const float* chunk, std::int64_t n, int d, Progress& progress = noProgress());

  // §4.3 step 3: assign the chunk to the current centroids; for every cluster k that receives
  // n_k > 0 points: N_k ← N_k + n_k, η = n_k / N_k, c_k ← (1 − η) c_k + η · mean of those points.
  // Clusters receiving nothing are left alone (no splitting here, as in the reference).
  void update(const float* chunk, std::int64_t n, int d, Progress& progress = noProgress());

  // Nearest current centroid of each row (exact L2, ties to the smallest id).
  std::vector<std::int32_t> assign(const float* data, std::int64_t n, int d,
                                   Progress& progress = noProgress()) const;

  bool initialised() const { return d_ > 0; }
  int k() const { return options_.k; }
  int dimension() const { return d_; }
  const std::vector<float>& centroids() const { return centroids_; }  // k × d
  const std::vector<std::int64_t>& counts() const { return counts_; }  // N_k
  std::int64_t chunksSeen() const { return chunks_; }
  // The k-means run on the first chunk (objective per iteration, splits).
  const KMeansResult& initialRun() const { return initial_; }

 private:
  void requireDimension(int d, const char* what) const;

  KMeansOptions options_;
  Collectives* ranks_ = nullptr;
  int d_ = 0;
  std::vector<float> centroids_;
  std::vector<std::int64_t> counts_;
  std::int64_t chunks_ = 0;
  KMeansResult initial_;
};

}  // namespace dc3dcd
