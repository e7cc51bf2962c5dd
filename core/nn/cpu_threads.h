// The CPU thread policy of the network (no Torch types): LibTorch's intra-op threads (OpenMP) do
// all the parallel work, and the BLAS runs single-threaded inside them. With Debian's LibTorch
// the BLAS is OpenBLAS built with its own pthread pool; when both pools are active they compete
// for the same cores (each spins while waiting for work) and a 2-core machine spent 70–85 % of a
// training step spinning (bench_kpconv: 787 ms vs 110 ms per cylinder pair, cpu preset). The
// fused KPConv therefore runs its GEMMs tile by tile on the OpenMP threads. MKL (pip LibTorch)
// already runs sequentially inside OpenMP regions; only OpenBLAS is switched, found at run time
// (no link dependency on it).
#pragma once

namespace dc3dcd::nn {

// Sets LibTorch's intra-op thread count (threads ≥ 1) and makes the BLAS single-threaded.
void setCpuThreads(int threads);
// Makes the BLAS single-threaded (idempotent; the model constructor calls it). Returns false when
// the process has no OpenBLAS (nothing to do).
bool useSingleThreadedBlas();
// For benchmarks: OpenBLAS's own thread count (returns false without OpenBLAS).
bool setBlasThreads(int threads);

}  // namespace dc3dcd::nn
