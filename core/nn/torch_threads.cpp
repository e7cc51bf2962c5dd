#include "nn/torch_threads.h"

#include <ATen/Parallel.h>

#include <mutex>

#include "compute/compute_threads.h"

namespace dc3dcd {

void followComputeThreads() {
  static std::once_flag once;
  std::call_once(once, [] { registerThreadPool([](int n) { at::set_num_threads(n); }); });
}

}  // namespace dc3dcd
