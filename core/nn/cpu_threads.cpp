#include "nn/cpu_threads.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>

namespace dc3dcd::nn {

bool setBlasThreads(int threads) {
  using SetThreads = void (*)(int);
  static const auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (!set) return false;
  set(std::max(1, threads));
  return true;
}

bool useSingleThreadedBlas() { return setBlasThreads(1); }

void setCpuThreads(int threads) {
  at::set_num_threads(std::max(1, threads));
  useSingleThreadedBlas();
}

}  // namespace dc3dcd::nn
