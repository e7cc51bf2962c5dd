#include "cluster/compute_threads.h"

#include <omp.h>

namespace dc3dcd {

void setComputeThreads(int n) {
  if (n <= 0) return;
  omp_set_num_threads(n);
  at::set_num_threads(n);
}

int computeThreads() { return at::get_num_threads(); }

}  // namespace dc3dcd
