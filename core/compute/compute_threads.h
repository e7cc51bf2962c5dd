// The engine's CPU thread policy, in one place. OpenMP loops (geometry, features, baselines) and
// LibTorch's intra-op pool (k-means GEMMs, the network) follow `--threads`; inside them the BLAS
// runs single-threaded. Debian's LibTorch uses a pthread OpenBLAS with a pool of its own that does
// not notice it is called from an OpenMP region: with both pools active they compete for the same
// cores (each spins while waiting), measured on 2 cores as 787 ms instead of 110 ms per training
// step (bench_kpconv) and 130 instead of 190 GFLOP/s in k-means (one GEMM per thread, own tile).
// OpenBLAS is found at run time (dlsym): a pip LibTorch brings MKL instead, which already runs
// sequentially inside parallel regions, and then there is nothing to switch.
#pragma once

namespace dc3dcd {

// n threads for OpenMP and LibTorch (n <= 0: every core), BLAS single-threaded. Call it once at
// start-up (the CLI with --threads, the studio with 0).
void setComputeThreads(int n);
int computeThreads();

// OpenBLAS's own thread count; false when the process has no OpenBLAS.
bool setBlasThreads(int threads);
// setBlasThreads(1), idempotent.
bool useSingleThreadedBlas();

// Keeps OpenBLAS single-threaded while alive and restores its previous count afterwards
// (nestable, thread-safe).
class SingleThreadedBlas {
 public:
  SingleThreadedBlas();
  ~SingleThreadedBlas();
  SingleThreadedBlas(const SingleThreadedBlas&) = delete;
  SingleThreadedBlas& operator=(const SingleThreadedBlas&) = delete;
};

}  // namespace dc3dcd
