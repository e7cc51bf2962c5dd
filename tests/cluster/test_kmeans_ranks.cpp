// k-means across ranks (data-parallel training): the features split over two members of a group
// give the centroids, sizes and assignments of one process on all of them. The group here is two
// threads summing through shared memory (ThreadGroup), so the test needs no mpirun; MPI's
// ProcessGroup is the same interface (e2e_cli_scale runs it under mpirun).
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "cluster/change_balance.h"
#include "cluster/kmeans.h"
#include "cluster/streaming_kmeans.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// `size` threads of one process as a group: each allreduce waits for every member, then gives
// each the sum of the contributions in rank order (a fixed order, as MPI's reduction on one node).
class ThreadGroup {
 public:
  explicit ThreadGroup(int size) : size_(size), parts_(std::size_t(size)) {}

  class Member final : public Collectives {
   public:
    Member(ThreadGroup& group, int rank) : group_(group), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return group_.size_; }
    void allreduceSum(double* values, std::size_t n) override { group_.reduce(rank_, values, n); }
    void allreduceSum(float* values, std::size_t n) override { group_.reduce(rank_, values, n); }

   private:
    ThreadGroup& group_;
    int rank_;
  };

 private:
  template <typename T>
  void reduce(int rank, T* values, std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return readers_ == 0; });  // the previous round is read out
    parts_[std::size_t(rank)].assign(values, values + n);
    const std::uint64_t round = round_;
    if (++arrived_ == size_) {
      sum_.assign(n, 0.0);
      for (const auto& part : parts_) {
        if (part.size() != n) throw std::logic_error("allreduce: members gave different lengths");
        for (std::size_t i = 0; i < n; ++i) sum_[i] = double(T(sum_[i]) + T(part[i]));  // in T, as MPI sums T
      }
      arrived_ = 0;
      readers_ = size_;
      ++round_;
      changed_.notify_all();
    } else {
      changed_.wait(lock, [&] { return round_ != round; });
    }
    for (std::size_t i = 0; i < n; ++i) values[i] = T(sum_[i]);
    if (--readers_ == 0) changed_.notify_all();
  }

  int size_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::vector<double>> parts_;
  std::vector<double> sum_;
  int arrived_ = 0, readers_ = 0;
  std::uint64_t round_ = 0;
};

// n points of dimension d around `blobs` centres (features like the head's: a few modes).
std::vector<float> features(std::int64_t n, int d, int blobs, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> centres(std::size_t(blobs) * d);
  for (double& c : centres) c = 4.0 * uniform01(rng);
  std::vector<float> x;
  for (std::int64_t i = 0; i < n; ++i) {
    const std::size_t b = std::size_t(uniformIndex(rng, std::uint64_t(blobs)));
    for (int j = 0; j < d; ++j) x.push_back(float(centres[b * d + j] + 0.3 * standardNormal(rng)));
  }
  return x;
}

// Runs `body(member, first row, rows)` on the two parts [0, split) and [split, n) in two threads.
template <typename Body>
void onTwoRanks(std::int64_t split, std::int64_t n, Body body) {
  ThreadGroup group(2);
  ThreadGroup::Member a(group, 0), b(group, 1);
  std::exception_ptr failed;
  std::thread other([&] {
    try {
      body(b, split, n - split);
    } catch (...) {
      failed = std::current_exception();
    }
  });
  body(a, 0, split);
  other.join();
  if (failed) std::rethrow_exception(failed);
}

void checkCloseCentroids(const std::vector<float>& got, const std::vector<float>& want) {
  REQUIRE(got.size() == want.size());
  double worst = 0;
  for (std::size_t i = 0; i < got.size(); ++i) worst = std::max(worst, std::abs(double(got[i]) - double(want[i])));
  // The sums differ only in the order of two double partial sums: float centroids agree to
  // the last bit or one ulp (values ~4: 5e-7).
  CHECK(worst <= 1e-6);
}

}  // namespace

TEST_CASE("k-means on features split over two ranks: the one process's centroids, sizes and assignments") {
  const int d = 16, k = 30;
  const std::int64_t n = 3000;
  std::vector<float> x = features(n, d, 12, 5);
  // Half the rows are copies of 7 of them: seeds that coincide leave clusters empty.
  for (std::int64_t i = n / 2; i < n; ++i) std::copy(x.begin() + (i % 7) * d, x.begin() + (i % 7 + 1) * d, x.begin() + i * d);
  KMeansOptions o;
  o.k = k;
  o.iterations = 12;
  o.seed = 77;
  o.tiling.threads = 1;
  const KMeansResult one = kmeans(x.data(), n, d, o);
  CHECK(one.splits > 0);  // the empty-cluster rule runs, on the allreduced sizes too
  for (const std::int64_t split : {std::int64_t(1200), std::int64_t(2990)}) {  // uneven parts; one holds few seeds
    KMeansResult parts[2];
    onTwoRanks(split, n, [&](Collectives& rank, std::int64_t first, std::int64_t rows) {
      parts[rank.rank()] = kmeans(x.data() + first * d, rows, d, o, &rank);
    });
    for (const KMeansResult& r : parts) {
      checkCloseCentroids(r.centroids, one.centroids);
      CHECK(r.counts == one.counts);
      CHECK_EQ(r.splits, one.splits);
      // Distances come from a float GEMM on tiles of rows, and the parts tile their rows otherwise.
      CHECK(std::abs(r.inertia - one.inertia) <= 1e-6 * one.inertia);
    }
    std::vector<std::int32_t> joined = parts[0].assignments;
    joined.insert(joined.end(), parts[1].assignments.begin(), parts[1].assignments.end());
    CHECK(joined == one.assignments);
  }
  // Another seed gives other centroids: the comparison above is not between constants.
  KMeansOptions other = o;
  other.seed = 78;
  CHECK(kmeans(x.data(), n, d, other).centroids != one.centroids);
}

TEST_CASE("streaming k-means across two ranks: chunks of both ranks are one chunk, a rank may give none") {
  const int d = 8, k = 10;
  const std::int64_t n = 1800;
  const std::vector<float> x = features(n, d, 6, 9);
  KMeansOptions o;
  o.k = k;
  o.iterations = 6;
  o.seed = 3;
  o.tiling.threads = 1;
  // One process: a first chunk of 600 rows, then chunks of 600 and 600.
  StreamingKMeans one(o);
  one.init(x.data(), 600, d);
  one.update(x.data() + 600 * d, 600, d);
  one.update(x.data() + 1200 * d, 600, d);
  // Two ranks: each chunk split 400 / 200, the last one wholly on rank 0 (rank 1 gives 0 rows).
  std::vector<float> centroids[2];
  std::vector<std::int64_t> counts[2];
  onTwoRanks(0, 0, [&](Collectives& rank, std::int64_t, std::int64_t) {
    const bool first = rank.rank() == 0;
    StreamingKMeans part(o, &rank);
    part.init(x.data() + (first ? 0 : 400) * d, first ? 400 : 200, d);
    part.update(x.data() + (first ? 600 : 1000) * d, first ? 400 : 200, d);
    part.update(x.data() + 1200 * d, first ? 600 : 0, d);
    centroids[rank.rank()] = part.centroids();
    counts[rank.rank()] = part.counts();
  });
  for (int r = 0; r < 2; ++r) {
    checkCloseCentroids(centroids[r], one.centroids());
    CHECK(counts[r] == one.counts());
  }
}

TEST_CASE("change-balanced rows across two ranks: the members keep between them the rows one process keeps") {
  const int d = 4;
  const std::int64_t n = 3000;
  const std::vector<float> x = features(n, d, 5, 21);
  std::vector<std::uint64_t> ids;
  std::vector<std::uint8_t> cells;
  Rng rng(8);
  for (std::int64_t i = 0; i < n; ++i) {
    ids.push_back(std::uint64_t(1000 + 7 * i));
    // Most rows in the unchanged cell, a tenth spread over three changed ones.
    cells.push_back(uniform01(rng) < 0.9 ? 0 : std::uint8_t(changeBalanceCell(0, 0, float(1 + uniformIndex(rng, 3) * 2))));
  }
  std::vector<float> one;
  const double keptAlone = changeBalancedRows(x.data(), ids, cells, d, 0.4, 17, nullptr, one);
  CHECK_EQ(keptAlone, double(one.size() / d));
  CHECK_NEAR(keptAlone / double(n), 0.4, 0.03);
  std::vector<float> parts[2];
  double kept[2] = {0, 0};
  onTwoRanks(1100, n, [&](Collectives& rank, std::int64_t first, std::int64_t rows) {
    const std::vector<std::uint64_t> partIds(ids.begin() + first, ids.begin() + first + rows);
    const std::vector<std::uint8_t> partCells(cells.begin() + first, cells.begin() + first + rows);
    kept[rank.rank()] = changeBalancedRows(x.data() + first * d, partIds, partCells, d, 0.4, 17, &rank, parts[rank.rank()]);
  });
  CHECK_EQ(kept[0], keptAlone);
  CHECK_EQ(kept[1], keptAlone);
  std::vector<float> joined = parts[0];
  joined.insert(joined.end(), parts[1].begin(), parts[1].end());
  CHECK(joined == one);
}
