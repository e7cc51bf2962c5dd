// The thread policy without Torch: setComputeThreads drives OpenMP and every registered pool (the
// network side registers LibTorch's), BLAS single-threaded inside.
#include <omp.h>

#include <vector>

#include "compute/compute_threads.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
std::vector<int> g_applied;
void recordPool(int n) { g_applied.push_back(n); }
}  // namespace

TEST_CASE("a registered pool follows setComputeThreads: at once when set before, then on every call") {
  setComputeThreads(3);
  CHECK(computeThreads() == 3);
  CHECK(omp_get_max_threads() == 3);
  registerThreadPool(recordPool);
  REQUIRE(g_applied.size() == 1u);
  CHECK(g_applied[0] == 3);
  setComputeThreads(1);
  REQUIRE(g_applied.size() == 2u);
  CHECK(g_applied[1] == 1);
  CHECK(computeThreads() == 1);
  setComputeThreads(0);  // every core
  CHECK(computeThreads() == omp_get_num_procs());
  CHECK(g_applied.back() == omp_get_num_procs());
}
