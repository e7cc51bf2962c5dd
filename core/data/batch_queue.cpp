#include "data/batch_queue.h"

#include <omp.h>

#include <algorithm>

#include "common/error.h"

namespace dc3dcd {

BatchQueue::BatchQueue(Producer producer, std::uint64_t count, BatchQueueOptions options)
    : producer_(std::move(producer)), count_(count), capacity_(options.capacity) {
  if (!producer_) throw Error("batch queue: no producer");
  if (options.workers < 1) throw Error("batch queue: workers must be >= 1, found " + std::to_string(options.workers));
  if (capacity_ < 1) throw Error("batch queue: capacity must be >= 1");
  const int threads = options.threadsPerWorker > 0 ? options.threadsPerWorker
                                                   : std::max(1, omp_get_max_threads() / options.workers);
  try {
    for (int w = 0; w < options.workers; ++w) workers_.emplace_back(&BatchQueue::work, this, threads);
  } catch (...) {
    stop();
    throw;
  }
}

BatchQueue::~BatchQueue() { stop(); }

void BatchQueue::work(int threads) {
  // nthreads-var is per thread: this only limits the OpenMP regions started from this worker.
  omp_set_num_threads(threads);
  for (;;) {
    std::uint64_t index;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // Built-but-undelivered and in-progress batches together stay within the capacity.
      space_.wait(lock, [&] { return stopping_ || nextToBuild_ >= count_ || nextToBuild_ < nextToDeliver_ + capacity_; });
      if (stopping_ || nextToBuild_ >= count_) return;
      index = nextToBuild_++;
    }
    Slot slot;
    try {
      slot.batch = producer_(index);
    } catch (...) {
      slot.error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      done_.emplace(index, std::move(slot));
    }
    ready_.notify_all();
  }
}

std::optional<NetworkBatch> BatchQueue::next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopping_ || nextToDeliver_ >= count_) return std::nullopt;
  ready_.wait(lock, [&] { return stopping_ || done_.count(nextToDeliver_); });
  if (stopping_) return std::nullopt;
  auto it = done_.find(nextToDeliver_);
  Slot slot = std::move(it->second);
  done_.erase(it);
  ++nextToDeliver_;
  lock.unlock();
  space_.notify_all();
  if (slot.error) {
    stop();
    std::rethrow_exception(slot.error);
  }
  return std::move(slot.batch);
}

void BatchQueue::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  space_.notify_all();
  ready_.notify_all();
  for (std::thread& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
  std::lock_guard<std::mutex> lock(mutex_);
  done_.clear();
}

std::uint64_t BatchQueue::delivered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return nextToDeliver_;
}

}  // namespace dc3dcd
