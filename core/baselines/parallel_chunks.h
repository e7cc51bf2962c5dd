// The one loop shape of the change-distance baselines: an index range processed on all threads
// (OpenMP), in chunks, with progress reported and cancellation checked between chunks — never
// inside the parallel region, where an exception (Cancelled) could not propagate. Each thread
// gets its own Scratch (reusable query buffers), so the body allocates nothing per point.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/progress.h"

namespace dc3dcd::detail {

// body(i, scratch) must not throw. With a non-empty `order` (a permutation of 0..count-1, e.g.
// spatialOrder()), the k-th visited index is order[k]: neighbouring searches share cache lines.
template <class Scratch, class Body>
void parallelChunks(std::size_t count, std::size_t chunk, Progress& progress,
                    const std::string& message, const std::vector<std::uint32_t>& order, Body&& body) {
  chunk = std::max<std::size_t>(chunk, 1);
  for (std::size_t begin = 0; begin < count; begin += chunk) {
    progress.checkCancel();
    const std::ptrdiff_t first = std::ptrdiff_t(begin);
    const std::ptrdiff_t last = std::ptrdiff_t(std::min(count, begin + chunk));
#pragma omp parallel
    {
      Scratch scratch;
#pragma omp for schedule(dynamic, 64)
      for (std::ptrdiff_t k = first; k < last; ++k)
        body(order.empty() ? std::size_t(k) : std::size_t(order[std::size_t(k)]), scratch);
    }
    progress.report(double(last) / double(count), message);
  }
  progress.checkCancel();
}

}  // namespace dc3dcd::detail
