// INTERNAL (Torch-typed). The training loss of the prototype head without its [n, K] tensors:
//   L = Σ_i W_{y_i} (−log softmax(f_i · Pᵀ)_{y_i}) / Σ_i W_{y_i}    (reference-method.md §4.7)
// computed over tiles of rows (logits of one tile, ~1 MB, then discarded), gradient for the
// features only (the prototypes are frozen). With K = 1000 the reference-style log_softmax +
// nll_loss allocates several n × K tensors per step (32 MB each for 8 k points): their page
// faults and memory traffic made the cpu preset's step ~3× slower than the network itself.
#pragma once

#include <torch/torch.h>

namespace dc3dcd::nn {

// features [n, D] (float, requires grad), prototypes [K, D], labels [n] int64 in [0, K),
// classWeights [K] float. Returns the scalar loss. CPU tensors only.
torch::Tensor prototypeWeightedNll(const torch::Tensor& features, const torch::Tensor& prototypes,
                                   const torch::Tensor& labels, const torch::Tensor& classWeights);

}  // namespace dc3dcd::nn
