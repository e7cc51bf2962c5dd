// INTERNAL (Torch-typed; only core/nn, core/train, core/predict may include it).
// The rigid KPConv operator (reference-method.md §2.2): for query q with neighbours n,
//   f_q = Σ_k ( Σ_n h(n, k) f_n ) W_k,   h = max(0, 1 − ‖(n − q) − x_k‖ / σ),
// sum aggregation, no normalisation by the neighbour count, no bias. A neighbour index equal to
// the support row count is a padded slot (the "shadow" point): it contributes nothing.
//
// Two implementations with the same semantics:
// * kpconvFused — CPU operator with its own autograd. Per chunk of query rows it builds the
//   [rows, K·Cin] matrix A of kernel-weighted neighbour sums (skipping the zero influences, which
//   are most of them) and multiplies it by W [K·Cin, Cout] in one GEMM; no [N, H, K, Cin]
//   intermediate. Backward recomputes A chunk by chunk (memory over time: A would be as large as
//   the layer's input times K), dW = Aᵀ·dOut per chunk, and dFeatures = (dOut·Wᵀ) scattered back
//   through the influences into one buffer per thread (summed at the end; no atomics). Positions
//   and kernel points get no gradient (rigid KPConv).
// * kpconvReference — gather + matmul in LibTorch ops, autograd by Torch: the oracle of the tests
//   and the path for CUDA tensors.
#pragma once

#include <torch/torch.h>

namespace dc3dcd::nn {

// query [Nq, 3], support [Ns, 3], neighbours [Nq, H] int64 in [0, Ns], features [Ns, Cin],
// weights [K, Cin, Cout], kernelPoints [K, 3] (already scaled/rotated), sigma = KP extent.
// All floating tensors share one dtype (float or double). Returns [Nq, Cout].
torch::Tensor kpconvFused(const torch::Tensor& query, const torch::Tensor& support,
                          const torch::Tensor& neighbours, const torch::Tensor& features,
                          const torch::Tensor& weights, const torch::Tensor& kernelPoints,
                          double sigma);
torch::Tensor kpconvReference(const torch::Tensor& query, const torch::Tensor& support,
                              const torch::Tensor& neighbours, const torch::Tensor& features,
                              const torch::Tensor& weights, const torch::Tensor& kernelPoints,
                              double sigma);

enum class KPConvImpl { Auto, Fused, Reference };
// Auto: fused on CPU tensors, reference elsewhere (CUDA).
torch::Tensor kpconv(const torch::Tensor& query, const torch::Tensor& support,
                     const torch::Tensor& neighbours, const torch::Tensor& features,
                     const torch::Tensor& weights, const torch::Tensor& kernelPoints, double sigma,
                     KPConvImpl impl = KPConvImpl::Auto);

// Max-pool of features [Ns, C] over neighbours [Nq, H] (strided-block shortcut); a padded slot
// contributes a zero vector to the max (reference behaviour). Returns [Nq, C].
torch::Tensor maxPoolNeighbours(const torch::Tensor& features, const torch::Tensor& neighbours);

// Rows of `source` picked by a 1-D int64 index (1-NN upsampling, cross-epoch differences).
torch::Tensor gatherRows(const torch::Tensor& source, const torch::Tensor& index);

}  // namespace dc3dcd::nn
