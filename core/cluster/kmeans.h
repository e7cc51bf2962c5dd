// Full (Lloyd) k-means as the reference runs it through faiss `Clustering` (reference-method.md
// §4.3 point 2): exact L2, float32, a fixed number of iterations (no convergence test), one
// redo, no subsampling, and faiss's only empty-cluster rule (split a large cluster). Features in
// (row-major floats, no torch types), centroids, sizes and assignments out. StreamingKMeans
// (streaming_kmeans.h) builds the reference's chunked variant on it.
#pragma once

#include <cstdint>
#include <vector>

#include "cluster/nearest_centroid.h"
#include "common/process_group.h"
#include "common/progress.h"
#include "common/rng.h"

namespace dc3dcd {

enum class KMeansInit {
  Random,    // K distinct random data points: the reference (faiss)
  PlusPlus,  // greedy k-means++ (scikit-learn)
};

struct KMeansOptions {
  int k = 1000;
  int iterations = 20;  // the reference's hard-coded 20
  KMeansInit init = KMeansInit::Random;
  std::uint64_t seed = kDefaultSeed;
  // k-means++ only: seed on a uniform sample of this many points (0 = all points; the cost is
  // k · (2 + ln k) · n · d). Lloyd iterations always use every point.
  std::int64_t plusPlusSampleSize = 0;
  // Assign every point to the final centroids after the last update (one more pass). Without it,
  // `assignments` and `counts` are those of the last iteration, i.e. relative to the centroids
  // before the last update — what faiss's train() leaves behind.
  bool finalAssignment = true;
  TilingOptions tiling;
};

struct KMeansResult {
  int k = 0, d = 0;
  std::vector<float> centroids;            // k × d, row-major
  std::vector<std::int32_t> assignments;   // n, cluster id per point
  std::vector<std::int64_t> counts;        // k, sizes of `assignments`
  double inertia = 0.0;                    // Σ ‖x − c_assignment‖² of `assignments`
  std::vector<double> iterationInertia;    // objective at each iteration's assignment step
  std::int64_t splits = 0;                 // empty clusters re-seeded over all iterations
};

// Runs k-means on n points of dimension d (row-major). Throws Error when n < k, on non-finite
// input, or on bad options. Reports per iteration; cancellable (throws Cancelled).
KMeansResult kmeans(const float* data, std::int64_t n, int d, const KMeansOptions& options,
                    Progress& progress = noProgress());

// The same k-means over the rows of all members of `ranks` together (data-parallel training:
// each rank holds the features of its own cylinders), `data` being this member's n rows. Every
// member calls it with the same options. The seeding draws K rows of the whole (rank 0's rows
// first, then rank 1's...) and sums them into place; each Lloyd iteration sums per-cluster sums,
// sizes and the objective over the ranks: every member gets the centroids one process gets on
// the concatenated rows (to the rounding of the sums' order) and the assignments of its own rows.
// Random seeding only. `ranks` null or of one member: exactly kmeans() above.
KMeansResult kmeans(const float* data, std::int64_t n, int d, const KMeansOptions& options, Collectives* ranks,
                    Progress& progress = noProgress());

// Per cluster, the sum (in double, in point order; k × d) and the number of its points.
void clusterSums(const float* data, std::int64_t n, int d, const std::int32_t* labels, int k,
                 std::vector<double>& sums, std::vector<double>& sizes, int threads = 1);
// centroid = sum / size in float (a zero centroid for an empty cluster), counts = sizes.
void centroidsFromSums(const std::vector<double>& sums, const std::vector<double>& sizes, int d,
                       std::vector<float>& centroids, std::vector<double>& counts);

// Centroid update by accumulation: centroid = mean of its points (in double), sizes in `counts`;
// clusters without points get a zero centroid (splitEmptyClusters replaces it). Parallel over
// clusters, each summed in point order: the result does not depend on the thread count.
void updateCentroids(const float* data, std::int64_t n, int d, const std::int32_t* labels, int k,
                     std::vector<float>& centroids, std::vector<double>& counts, int threads = 1);

// faiss's empty-cluster rule (faiss Clustering.cpp `split_clusters`): every empty cluster j
// takes a copy of a cluster i picked by scanning the clusters cyclically and accepting i with
// probability (size_i − 1)/(n − k); both copies are perturbed ×(1 ± 1/1024), alternating the sign
// per dimension (j gets + on even dimensions, i gets −), and i's size is split in half between
// them. `counts` are real-valued as in faiss (halved sizes). Returns the number of splits.
std::int64_t splitEmptyClusters(std::vector<float>& centroids, std::vector<double>& counts, int d,
                                std::int64_t n, Rng& rng);

}  // namespace dc3dcd
