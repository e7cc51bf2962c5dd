// The sqrt-inverse-frequency balancing of the deep-cluster loop (reference-method.md §4.5-4.6):
// w_k = sqrt(mean_j(n_j) / n_k), normalised to sum 1. The loss weights use it on per-point
// pseudo-label counts, the cylinder sampling on coarse-voxel label counts: one formula, two
// callers. (The mean only scales every w_k and cancels in the normalisation.)
#pragma once

#include <cstdint>
#include <vector>

namespace dc3dcd {

// The formula. Bins with n_k = 0 get weight 0 instead of the reference's infinity (which turns
// every weight into 0 or NaN after normalising, §4.5 hazard); `emptyBins`, when not null, receives
// their number. Throws Error when every bin is empty.
std::vector<double> inverseSqrtFrequencyWeights(const std::vector<std::int64_t>& counts,
                                                std::int64_t* emptyBins = nullptr);

// Loss class weights W_k from per-point pseudo-label counts (§4.5); logs a warning naming the
// number of empty clusters (they get 0).
std::vector<double> clusterLossWeights(const std::vector<std::int64_t>& pointCounts);

// Label-balanced sampling probabilities p_k from candidate-centre counts (§4.6): absent labels get
// probability 0 (they cannot be drawn), silently — that is normal there.
std::vector<double> labelSamplingProbabilities(const std::vector<std::int64_t>& candidateCounts);

}  // namespace dc3dcd
