#include "compute/compute_threads.h"

#include <dlfcn.h>
#include <malloc.h>
#include <omp.h>
#include <unistd.h>

#include <cstdlib>

#include <algorithm>
#include <mutex>
#include <vector>

namespace dc3dcd {

namespace {

struct BlasState {
  void (*set)(int) = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  int (*get)() = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  std::mutex mutex;
  int users = 0;
  int saved = 0;
};

BlasState& blas() {
  static BlasState s;
  return s;
}

struct PoolState {
  std::mutex mutex;
  int threads = 0;  // 0: setComputeThreads not called yet
  std::vector<ThreadPoolSetter> pools;
};

PoolState& pools() {
  static PoolState s;
  return s;
}

}  // namespace

void useSleepingOpenMpWaits(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY")) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  execv("/proc/self/exe", argv);
  // exec failed (no /proc?): this process keeps the default policy; its children get PASSIVE.
}

std::string openMpWaitPolicy() {
  const char* v = std::getenv("OMP_WAIT_POLICY");
  return v ? v : "default";
}

void keepFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MB from the heap (fixed threshold)
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // return the heap's free top to the system past 1 GB only
}

void setComputeThreads(int n) {
  keepFreedMemory();
  // 0 = every core, with the same single-threaded BLAS: left at the libraries' defaults, the
  // pthread OpenBLAS spins beside OpenMP and a DC3DCD training step takes ~1.7x longer.
  if (n <= 0) n = std::max(1, omp_get_num_procs());
  omp_set_num_threads(n);
  useSingleThreadedBlas();
  PoolState& s = pools();
  std::lock_guard<std::mutex> lock(s.mutex);
  s.threads = n;
  for (ThreadPoolSetter apply : s.pools) apply(n);
}

int computeThreads() {
  PoolState& s = pools();
  std::lock_guard<std::mutex> lock(s.mutex);
  return s.threads > 0 ? s.threads : std::max(1, omp_get_max_threads());
}

void registerThreadPool(ThreadPoolSetter apply) {
  PoolState& s = pools();
  std::lock_guard<std::mutex> lock(s.mutex);
  s.pools.push_back(apply);
  if (s.threads > 0) apply(s.threads);
}

bool setBlasThreads(int threads) {
  BlasState& s = blas();
  if (!s.set) return false;
  s.set(std::max(1, threads));
  return true;
}

bool useSingleThreadedBlas() { return setBlasThreads(1); }

SingleThreadedBlas::SingleThreadedBlas() {
  BlasState& s = blas();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (s.users++ > 0 || !s.set || !s.get) return;
  s.saved = s.get();
  s.set(1);
}

SingleThreadedBlas::~SingleThreadedBlas() {
  BlasState& s = blas();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (--s.users > 0 || !s.set || s.saved <= 0) return;
  s.set(s.saved);
}

}  // namespace dc3dcd
