// The engine's one parallel loop with cancellation: pieces of work ("chunks") spread over the
// OpenMP threads, one at a time (dynamic schedule), each thread with its own State (reusable
// buffers: default-constructed once per thread, so the body allocates nothing per chunk). Cancel
// is checked before every chunk; an exception — Cancelled included — never crosses the parallel
// region (OpenMP would terminate): the first one is kept, the remaining chunks are skipped, and it
// is re-thrown after the loop, as is Cancelled when cancellation was requested.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <vector>

#include "common/progress.h"

namespace dc3dcd {

struct NoChunkState {};

// body(chunk, state) for every chunk in [0, chunks); `threads` 0 = OpenMP's count, 1 = serial.
template <class State = NoChunkState, class Body>
void parallelForChunks(std::size_t chunks, Progress& progress, Body&& body, int threads = 0) {
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::mutex failureMutex;
  auto team = [&] {  // run by every thread of the team: an orphaned `omp for` shares the chunks
    State state;
#pragma omp for schedule(dynamic, 1)
    for (std::ptrdiff_t c = 0; c < std::ptrdiff_t(chunks); ++c) {
      if (stop.load(std::memory_order_relaxed)) continue;
      try {
        if (progress.cancelRequested()) {
          stop = true;
          continue;
        }
        body(std::size_t(c), state);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failureMutex);
        if (!failure) failure = std::current_exception();
        stop = true;
      }
    }
  };
  if (threads > 0) {
#pragma omp parallel num_threads(threads) if (threads > 1 && chunks > 1)
    team();
  } else {
#pragma omp parallel if (chunks > 1)
    team();
  }
  if (failure) std::rethrow_exception(failure);
  progress.checkCancel();
}

// The per-index form: body(i, state) for every i in [0, count), in pieces of `grain` indices,
// progress reported with `message` as pieces finish. With a non-empty `order` (a permutation of
// 0..count-1, e.g. a spatial order) the k-th visited index is order[k]: neighbouring searches
// share cache lines.
template <class State = NoChunkState, class Body>
void parallelForIndices(std::size_t count, std::size_t grain, Progress& progress, const std::string& message,
                        const std::vector<std::uint32_t>& order, Body&& body) {
  grain = std::max<std::size_t>(grain, 1);
  const std::size_t chunks = (count + grain - 1) / grain;
  std::atomic<std::size_t> done{0};
  parallelForChunks<State>(chunks, progress, [&](std::size_t c, State& state) {
    const std::size_t end = std::min(count, (c + 1) * grain);
    for (std::size_t k = c * grain; k < end; ++k) body(order.empty() ? k : std::size_t(order[k]), state);
    const std::size_t d = done.fetch_add(1) + 1;
    if (d % std::max<std::size_t>(1, chunks / 64) == 0 || d == chunks)
      progress.report(double(d) / double(chunks), message);
  });
}

}  // namespace dc3dcd
