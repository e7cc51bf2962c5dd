// The engine's CPU thread policy, in one place. OpenMP loops (geometry, features, baselines,
// k-means tiles) and every registered pool (LibTorch's intra-op pool, which the network side
// registers when it loads: nn/torch_threads.h) follow `--threads`; inside them the BLAS runs
// single-threaded. Debian's LibTorch and our k-means use a pthread OpenBLAS with a pool of its own
// that does not notice it is called from an OpenMP region: with both pools active they compete
// for the same cores (each spins while waiting), measured on 2 cores as 787 ms instead of 110 ms
// per training step (bench_kpconv) and 130 instead of 190 GFLOP/s in k-means (one GEMM per
// thread, own tile). OpenBLAS is found at run time (dlsym): a pip LibTorch brings MKL instead,
// which already runs sequentially inside parallel regions, and then there is nothing to switch.
// No Torch here: the `dc3dcd` executable links this without LibTorch.
#pragma once

#include <string>

namespace dc3dcd {

// OpenMP threads that wait sleep instead of spinning. libgomp reads OMP_WAIT_POLICY once, when it
// loads (before main), and by default a thread that reaches a barrier spins for a while: with the
// network's team and the batch-building worker's team on the same cores, the spinners take the
// cores from the threads with work. bench_kpconv (cpu preset, 4 cylinders, 2 threads, a loaded
// machine): 3.8 s wall / 1.5 s CPU per training step with spinning, 0.68 s / 0.27 s passive.
// When OMP_WAIT_POLICY is unset, this sets it to PASSIVE and re-executes the program (argv as
// given) so that libgomp sees it; it returns when the variable was already set or exec fails.
// A user's own OMP_WAIT_POLICY is kept.
void useSleepingOpenMpWaits(char** argv);
// OMP_WAIT_POLICY as this process runs with it ("default" when unset), for run records.
std::string openMpWaitPolicy();

// n threads for OpenMP and every registered pool (n <= 0: every core), BLAS single-threaded.
// Call it once at start-up (the CLI with --threads, the studio with 0). It also keeps freed
// memory in the process for reuse (keepFreedMemory).
void setComputeThreads(int n);

// Large blocks come from the heap and stay there when freed, instead of glibc's default of a
// fresh mmap (zero pages faulted in on first touch) and a munmap for every block over its dynamic
// threshold: a training step allocates and frees the same tens of MB of tensors every time, and
// faulting them in again was ~10 % of the step's samples under perf (bench_kpconv, plain preset).
// The resident size stays at its peak instead of falling between steps.
void keepFreedMemory();
// The count last set (before any call: OpenMP's default).
int computeThreads();

// A thread pool that follows setComputeThreads: `apply` is called at once with the current count
// (when setComputeThreads was called already) and on every later call.
using ThreadPoolSetter = void (*)(int threads);
void registerThreadPool(ThreadPoolSetter apply);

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
