// The prefetch queue: the same batches in the same order for 1, 2 or 3 workers, at most
// `capacity` batches ahead, producer exceptions rethrown in order, stop/destruction without hang.
// No sleeps: the thread interleavings under test are forced with explicit signals.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "data/batch_queue.h"
#include "data/cylinder_dataset.h"
#include "synthetic_scene.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

bool sameBatch(const NetworkBatch& a, const NetworkBatch& b) {
  if (a.cylinders != b.cylinders || a.centres != b.centres || a.sourceIndex2 != b.sourceIndex2 ||
      a.labels2 != b.labels2 || a.epoch1.levels.size() != b.epoch1.levels.size())
    return false;
  for (std::size_t l = 0; l < a.epoch1.levels.size(); ++l)
    for (const bool second : {false, true}) {
      const PyramidLevel& x = (second ? a.epoch2 : a.epoch1).levels[l];
      const PyramidLevel& y = (second ? b.epoch2 : b.epoch1).levels[l];
      if (x.points != y.points || x.neighbours.index != y.neighbours.index || x.pooling.index != y.pooling.index ||
          x.upsampling.index != y.upsampling.index || x.batchOffsets != y.batchOffsets)
        return false;
    }
  for (std::size_t l = 0; l < a.crossNearest.size(); ++l)
    if (a.crossNearest[l].index != b.crossNearest[l].index) return false;
  return a.epoch1.features == b.epoch1.features && a.epoch2.features == b.epoch2.features;
}

// A tagged dummy batch: cylinders = index.
NetworkBatch tagged(std::uint64_t i) {
  NetworkBatch b;
  b.cylinders = int(i);
  return b;
}

// The batch indices whose producer has returned (or is about to), for producers that wait on
// others.
class Finished {
 public:
  void add(std::uint64_t i) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.insert(i);
    }
    changed_.notify_all();
  }
  void waitFor(std::uint64_t i) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return done_.count(i) > 0; });
  }
  void waitForCount(std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return done_.size() >= n; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::set<std::uint64_t> done_;
};

// Closed until open(); every wait() returns once it is open.
class Gate {
 public:
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    opened_.notify_all();
  }
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    opened_.wait(lock, [&] { return open_; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable opened_;
  bool open_ = false;
};

}  // namespace

TEST_CASE("the queue delivers the same training batches with 1, 2 or 3 workers") {
  PyramidSpec spec;
  spec.levels = 3;
  spec.maxNeighbours = {25, 30, 38};
  DatasetOptions o;
  o.cylinderRadius = 8;
  CylinderDataset data(o, spec);
  test::SceneOptions s;
  s.size = 60;
  s.density = 4;
  data.addTile(test::syntheticCity(s), "tile");
  const std::uint64_t count = 12;
  std::vector<NetworkBatch> reference;
  for (std::uint64_t i = 0; i < count; ++i) reference.push_back(data.trainingBatch(42, i, 3));
  for (const int workers : {1, 2, 3}) {
    BatchQueueOptions q;
    q.workers = workers;
    q.capacity = workers == 3 ? 1 : 4;
    q.threadsPerWorker = 1;
    BatchQueue queue([&](std::uint64_t i) { return data.trainingBatch(42, i, 3); }, count, q);
    std::uint64_t n = 0;
    while (auto batch = queue.next()) {
      REQUIRE(n < count);
      CHECK(sameBatch(*batch, reference[n]));
      ++n;
    }
    CHECK_EQ(n, count);
    CHECK_EQ(queue.delivered(), count);
  }
}

TEST_CASE("batches arrive in index order whatever the build times, at most capacity ahead") {
  // In each group of three, batch 3g is built last: its producer waits until 3g+1 and 3g+2 are
  // done (three workers and a capacity of three let all three be in progress together).
  std::atomic<std::int64_t> started{0}, deliveredCount{0}, worstAhead{0};
  const std::size_t capacity = 3;
  const std::uint64_t count = 39;
  BatchQueueOptions q;
  q.workers = 3;
  q.capacity = capacity;
  Finished finished;
  std::vector<std::uint64_t> finishOrder;
  std::mutex orderMutex;
  BatchQueue queue(
      [&](std::uint64_t i) {
        const std::int64_t ahead = ++started - deliveredCount.load();
        std::int64_t w = worstAhead.load();
        while (ahead > w && !worstAhead.compare_exchange_weak(w, ahead)) {}
        if (i % 3 == 0) {
          finished.waitFor(i + 1);
          finished.waitFor(i + 2);
        }
        {
          std::lock_guard<std::mutex> lock(orderMutex);
          finishOrder.push_back(i);
        }
        finished.add(i);
        return tagged(i);
      },
      count, q);
  for (std::uint64_t i = 0; i < count; ++i) {
    auto b = queue.next();
    REQUIRE(b.has_value());
    CHECK_EQ(b->cylinders, int(i));
    ++deliveredCount;
  }
  CHECK(!queue.next().has_value());
  // The builds did finish out of order: every 3g after 3g+1 and 3g+2.
  REQUIRE(finishOrder.size() == count);
  std::vector<std::size_t> position(count);
  for (std::size_t k = 0; k < count; ++k) position[finishOrder[k]] = k;
  for (std::uint64_t g = 0; g < count; g += 3) {
    CHECK(position[g] > position[g + 1]);
    CHECK(position[g] > position[g + 2]);
  }
  // Started-but-undelivered never exceeds the capacity (+1: the counter of the batch being
  // handed over is bumped after next() returns).
  CHECK(worstAhead.load() <= std::int64_t(capacity) + 1);
}

TEST_CASE("a producer exception is rethrown when its batch is due") {
  BatchQueueOptions q;
  q.workers = 2;
  BatchQueue queue(
      [](std::uint64_t i) {
        if (i == 3) throw Error("tile t: broken cylinder");
        return tagged(i);
      },
      10, q);
  for (int i = 0; i < 3; ++i) {
    auto b = queue.next();
    REQUIRE(b.has_value());
    CHECK_EQ(b->cylinders, i);
  }
  CHECK_THROWS_WITH(queue.next(), "broken cylinder");
  CHECK(!queue.next().has_value());  // stopped after the error
}

TEST_CASE("stop and destruction do not hang") {
  {
    BatchQueue queue(tagged, 1000000, {});
    CHECK(queue.next().has_value());
    queue.stop();
    CHECK(!queue.next().has_value());
    queue.stop();  // idempotent
  }
  { BatchQueue untouched(tagged, 1000000, {}); }  // destroyed while the workers start
  {
    // Destroyed with the workers waiting on a full queue: the default capacity (4) built.
    Finished built;
    BatchQueue full([&](std::uint64_t i) { built.add(i); return tagged(i); }, 1000000, {});
    built.waitForCount(BatchQueueOptions{}.capacity);
  }
  { BatchQueue none(tagged, 0, {}); CHECK(!none.next().has_value()); }
  // A consumer blocked in next() is released by stop() from another thread, while the producers
  // are still busy: they finish only once next() has returned.
  {
    Finished entered;
    Gate release;
    BatchQueue queue([&](std::uint64_t i) {
      entered.add(i);
      release.wait();
      return tagged(i);
    }, 10, {});
    std::thread stopper([&] {
      entered.waitFor(0);
      queue.stop();  // wakes next() at once, then joins the workers once released
    });
    const auto b = queue.next();
    release.open();
    stopper.join();
    CHECK(!b.has_value());
  }
}

TEST_CASE("bad queue options are errors") {
  BatchQueueOptions q;
  q.workers = 0;
  CHECK_THROWS_WITH(BatchQueue(tagged, 3, q), "workers must be >= 1");
  q.workers = 1;
  q.capacity = 0;
  CHECK_THROWS_WITH(BatchQueue(tagged, 3, q), "capacity");
}
