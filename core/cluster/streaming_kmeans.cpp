#include "cluster/streaming_kmeans.h"

#include "common/error.h"

namespace dc3dcd {

StreamingKMeans::StreamingKMeans(KMeansOptions options, Collectives* ranks)
    : options_(std::move(options)), ranks_(ranks && ranks->size() > 1 ? ranks : nullptr) {
  options_.finalAssignment = true;
}

void StreamingKMeans::init(const float* chunk, std::int64_t n, int d, Progress& progress) {
  initial_ = kmeans(chunk, n, d, options_, ranks_, progress);
  centroids_ = initial_.centroids;
  counts_ = initial_.counts;
  initial_.assignments.clear();  // not needed any more; the caller can assign() again
  initial_.assignments.shrink_to_fit();
  d_ = d;
  chunks_ = 1;
}

void StreamingKMeans::requireDimension(int d, const char* what) const {
  if (!initialised())
    throw Error(std::string("streaming k-means: ") + what + " before init() (no centroids yet)");
  if (d != d_)
    throw Error(std::string("streaming k-means: ") + what + " with features of dimension " +
                std::to_string(d) + ", the centroids have dimension " + std::to_string(d_));
}

void StreamingKMeans::update(const float* chunk, std::int64_t n, int d, Progress& progress) {
  requireDimension(d, "update()");
  requireFinite(chunk, n, d, "streaming k-means chunk");
  const int k = options_.k;
  const std::vector<std::int32_t> labels = assign(chunk, n, d, progress);
  std::vector<float> means;
  std::vector<double> sums, sizes;
  clusterSums(chunk, n, d, labels.data(), k, sums, sizes, resolveThreads(options_.tiling));
  if (ranks_) {  // the chunks of all ranks: one buffer of sums and sizes
    sums.insert(sums.end(), sizes.begin(), sizes.end());
    ranks_->allreduceSum(sums.data(), sums.size());
    sizes.assign(sums.end() - k, sums.end());
    sums.resize(std::size_t(k) * d);
  }
  centroidsFromSums(sums, sizes, d, means, sizes);
  for (int c = 0; c < k; ++c) {
    if (sizes[c] == 0.0) continue;
    counts_[c] += std::int64_t(sizes[c]);
    const double eta = sizes[c] / double(counts_[c]);
    float* centre = &centroids_[std::size_t(c) * d];
    const float* mean = &means[std::size_t(c) * d];
    for (int j = 0; j < d; ++j) centre[j] = float((1.0 - eta) * centre[j] + eta * mean[j]);
  }
  ++chunks_;
}

std::vector<std::int32_t> StreamingKMeans::assign(const float* data, std::int64_t n, int d,
                                                  Progress& progress) const {
  requireDimension(d, "assign()");
  return nearestCentroids(data, n, d, centroids_, options_.tiling, progress);
}

}  // namespace dc3dcd
