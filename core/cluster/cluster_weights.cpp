#include "cluster/cluster_weights.h"

#include <cmath>

#include "common/error.h"
#include "common/log.h"

namespace dc3dcd {

std::vector<double> inverseSqrtFrequencyWeights(const std::vector<std::int64_t>& counts,
                                                std::int64_t* emptyBins) {
  if (counts.empty()) throw Error("balancing weights: no bins (K = 0)");
  double total = 0.0;
  std::int64_t empty = 0;
  for (std::int64_t c : counts) {
    if (c < 0) throw Error("balancing weights: negative count " + std::to_string(c));
    total += double(c);
    empty += c == 0;
  }
  if (emptyBins) *emptyBins = empty;
  if (total == 0.0) throw Error("balancing weights: every one of the " + std::to_string(counts.size()) +
                                " bins is empty (no point carries a label)");
  const double mean = total / double(counts.size());  // over all K bins, as np.mean in the reference
  std::vector<double> w(counts.size(), 0.0);
  double sum = 0.0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] == 0) continue;
    w[k] = std::sqrt(mean / double(counts[k]));
    sum += w[k];
  }
  for (double& v : w) v /= sum;
  return w;
}

std::vector<double> clusterLossWeights(const std::vector<std::int64_t>& pointCounts) {
  std::int64_t empty = 0;
  std::vector<double> w = inverseSqrtFrequencyWeights(pointCounts, &empty);
  if (empty > 0)
    logWarning(std::to_string(empty) + " of " + std::to_string(pointCounts.size()) +
               " clusters hold no point: their loss weight is set to 0 (the reference would "
               "produce NaN weights)");
  return w;
}

std::vector<double> labelSamplingProbabilities(const std::vector<std::int64_t>& candidateCounts) {
  return inverseSqrtFrequencyWeights(candidateCounts);
}

}  // namespace dc3dcd
