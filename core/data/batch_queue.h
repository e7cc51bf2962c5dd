// The prefetch queue: CPU worker threads build NetworkBatches ahead of the consumer (the network),
// at most `capacity` batches ahead. Batch i is always producer(i) and batches are delivered in
// index order, so the sequence the consumer sees is the same for any number of workers and any
// thread timing (the producer derives its randomness from the index, e.g.
// CylinderDataset::trainingBatch(seed, i, B)). An exception thrown by the producer for batch i is
// rethrown by next() when batch i is due; stop() (and the destructor) wakes and joins every
// worker, waiting at most for the batches being built.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "data/network_batch.h"

namespace dc3dcd {

struct BatchQueueOptions {
  int workers = 2;           // CPU threads building batches (>= 1)
  std::size_t capacity = 4;  // batches built ahead of the consumer, delivered or not (>= 1)
  // OpenMP threads each worker's batch building may use (per-cylinder pyramids, large k-d tree
  // queries). 0: the OpenMP threads of the constructing thread shared evenly among the workers
  // (at least 1), so workers × threads does not oversubscribe the cores.
  int threadsPerWorker = 0;
};

class BatchQueue {
 public:
  using Producer = std::function<NetworkBatch(std::uint64_t batchIndex)>;

  // Starts the workers at once; batches 0 .. count−1.
  BatchQueue(Producer producer, std::uint64_t count, BatchQueueOptions options = {});
  ~BatchQueue();
  BatchQueue(const BatchQueue&) = delete;
  BatchQueue& operator=(const BatchQueue&) = delete;

  // The next batch in index order (blocks until it is built); nullopt after the last one or after
  // stop(). Rethrows the producer's exception for that batch (the queue is then stopped).
  std::optional<NetworkBatch> next();
  // Asks the workers to stop, wakes them and joins them. Idempotent; batches not yet delivered
  // are dropped.
  void stop();

  std::uint64_t delivered() const;

 private:
  void work(int threads);

  Producer producer_;
  std::uint64_t count_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::uint64_t nextToBuild_ = 0, nextToDeliver_ = 0;
  struct Slot {
    std::optional<NetworkBatch> batch;
    std::exception_ptr error;
  };
  std::map<std::uint64_t, Slot> done_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace dc3dcd
