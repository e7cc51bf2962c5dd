// k-means, seeding, nearest-centroid search, streaming updates and balancing weights
// (reference-method.md §4.3-4.6), checked against brute force in double and hand examples.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "cluster/cluster_weights.h"
#include "cluster/kmeans.h"
#include "cluster/kmeans_seeding.h"
#include "cluster/nearest_centroid.h"
#include "cluster/streaming_kmeans.h"
#include "cluster/ward_merge.h"
#include "common/error.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

struct Blobs {
  std::vector<float> points;        // n × d
  std::vector<int> blob;            // true blob per point
  std::int64_t n = 0;
};

// `count` Gaussian blobs of `perBlob` points in d dimensions: centres uniform in [0, spread)^d,
// standard deviation sigma.
Blobs makeBlobs(int count, int perBlob, int d, double spread, double sigma, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> centres(std::size_t(count) * d);
  for (double& c : centres) c = spread * uniform01(rng);
  Blobs b;
  b.n = std::int64_t(count) * perBlob;
  for (int i = 0; i < perBlob; ++i)
    for (int c = 0; c < count; ++c) {  // interleaved, so no blob sits in one tile
      for (int j = 0; j < d; ++j) b.points.push_back(float(centres[c * d + j] + sigma * standardNormal(rng)));
      b.blob.push_back(c);
    }
  return b;
}

double sqDist(const float* a, const float* b, int d) {
  double s = 0;
  for (int j = 0; j < d; ++j) s += (double(a[j]) - b[j]) * (double(a[j]) - b[j]);
  return s;
}

std::vector<std::int32_t> bruteAssign(const std::vector<float>& x, std::int64_t n, int d,
                                      const std::vector<float>& c, int k) {
  std::vector<std::int32_t> labels(n);
  for (std::int64_t i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int q = 0; q < k; ++q) {
      const double v = sqDist(&x[i * d], &c[std::size_t(q) * d], d);
      if (v < best) {
        best = v;
        labels[i] = q;
      }
    }
  }
  return labels;
}

// Textbook Lloyd in double from the given centroids (no empty cluster may occur).
std::vector<float> bruteLloyd(const std::vector<float>& x, std::int64_t n, int d, std::vector<float> c,
                              int k, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    const std::vector<std::int32_t> labels = bruteAssign(x, n, d, c, k);
    std::vector<double> sum(std::size_t(k) * d, 0.0), cnt(k, 0.0);
    for (std::int64_t i = 0; i < n; ++i) {
      cnt[labels[i]] += 1;
      for (int j = 0; j < d; ++j) sum[std::size_t(labels[i]) * d + j] += x[i * d + j];
    }
    for (int q = 0; q < k; ++q) {
      REQUIRE(cnt[q] > 0);
      for (int j = 0; j < d; ++j) c[std::size_t(q) * d + j] = float(sum[std::size_t(q) * d + j] / cnt[q]);
    }
  }
  return c;
}

// Every cluster holds points of one blob only.
bool everyClusterPure(const std::vector<std::int32_t>& labels, const std::vector<int>& blob, int k) {
  std::vector<int> owner(k, -1);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    int& o = owner[labels[i]];
    if (o == -1) o = blob[i];
    if (o != blob[i]) return false;
  }
  return true;
}

class CancelAfter : public Progress {
 public:
  explicit CancelAfter(int reports) : left_(reports) {}
  void report(double, const std::string&) override { --left_; }
  bool cancelRequested() const override { return left_ <= 0; }

 private:
  int left_;
};

}  // namespace

TEST_CASE("nearest centroid equals brute force, ties to the smallest id, tail lanes") {
  // Small integer coordinates make every GEMM product exact, whatever the BLAS kernel's order:
  // computed scores then tie exactly where the true distances tie, and the kernel must give the
  // smallest id. (With general floats, two identical centroids in different GEMM columns can
  // differ in the last bit, so "ties to the smallest id" is about equal computed scores.)
  const int d = 13;
  const std::int64_t n = 1500;
  Rng rng(7);
  std::vector<float> x(n * d);
  for (float& v : x) v = float(int(uniformIndex(rng, 7)) - 3);
  // k = 37: one 32-wide block + a scalar tail; k = 77: two blocks, one 8-wide step, a tail.
  for (int k : {37, 77}) {
    std::vector<std::int64_t> rows;
    for (int i = 0; i < k; ++i) rows.push_back(i * 19);
    std::vector<float> c = gatherRows(x.data(), d, rows);
    const std::vector<std::pair<int, int>> dups = k == 37 ? std::vector<std::pair<int, int>>{{5, 30}, {6, 36}}
                                                          : std::vector<std::pair<int, int>>{{3, 40}, {3, 70}, {9, 76}, {12, 66}};
    for (auto [from, to] : dups) std::copy(c.begin() + from * d, c.begin() + (from + 1) * d, c.begin() + to * d);
    const std::vector<std::int32_t> expected = bruteAssign(x, n, d, c, k);
    for (int tileRows : {0, 7, 64}) {
      std::vector<std::int32_t> labels(n);
      std::vector<float> dist(n);
      const double obj = assignToNearestCentroid(x.data(), n, d, c.data(), k, labels.data(), dist.data(),
                                                 {2, tileRows});
      CHECK(labels == expected);
      double ref = 0;
      bool distancesOk = true;
      for (std::int64_t i = 0; i < n; ++i) {
        const double e = sqDist(&x[i * d], &c[std::size_t(expected[i]) * d], d);
        ref += e;
        distancesOk = distancesOk && dist[i] == float(e);
      }
      CHECK(distancesOk);
      CHECK_EQ(obj, ref);
      for (auto [from, to] : dups) {
        CHECK(std::count(labels.begin(), labels.end(), to) == 0);
        CHECK(std::count(labels.begin(), labels.end(), from) > 0);
      }
    }
    CHECK_EQ(inertia(x.data(), n, d, c), assignToNearestCentroid(x.data(), n, d, c.data(), k,
             std::vector<std::int32_t>(n).data()));
  }
  // General floats: the same as brute force in double wherever the two best distances differ.
  const Blobs b = makeBlobs(5, 300, d, 4.0, 1.0, 7);
  std::vector<float> c = gatherRows(b.points.data(), d, {0, 17, 33, 48, 64, 80, 99, 120, 141, 160, 181});
  const std::vector<std::int32_t> labels = nearestCentroids(b.points.data(), b.n, d, c);
  const std::vector<std::int32_t> expected = bruteAssign(b.points, b.n, d, c, 11);
  int mismatches = 0;
  for (std::int64_t i = 0; i < b.n; ++i) {
    if (labels[i] == expected[i]) continue;
    const double gap = sqDist(&b.points[i * d], &c[labels[i] * d], d) - sqDist(&b.points[i * d], &c[expected[i] * d], d);
    mismatches += gap > 1e-4;
  }
  CHECK_EQ(mismatches, 0);
}

TEST_CASE("Lloyd iterations match a brute-force Lloyd in double from the same seeds") {
  const int d = 6, k = 12;
  const Blobs b = makeBlobs(9, 250, d, 6.0, 1.0, 11);  // overlapping blobs: centroids move a lot
  for (KMeansInit init : {KMeansInit::Random, KMeansInit::PlusPlus}) {
    KMeansOptions o;
    o.k = k;
    o.init = init;
    o.seed = 5;
    o.iterations = 0;
    const KMeansResult seeds = kmeans(b.points.data(), b.n, d, o);
    o.iterations = 15;
    const KMeansResult r = kmeans(b.points.data(), b.n, d, o);
    REQUIRE(r.splits == 0);
    CHECK_EQ(r.iterationInertia.size(), std::size_t(15));
    const std::vector<float> ref = bruteLloyd(b.points, b.n, d, seeds.centroids, k, 15);
    double maxDiff = 0;
    for (std::size_t i = 0; i < ref.size(); ++i) maxDiff = std::max(maxDiff, double(std::fabs(ref[i] - r.centroids[i])));
    CHECK(maxDiff < 1e-4);
    CHECK(r.assignments == bruteAssign(b.points, b.n, d, ref, k));
    // Double check: the objective never increases, and the final one is the brute-force one.
    for (std::size_t i = 1; i < r.iterationInertia.size(); ++i)
      CHECK(r.iterationInertia[i] <= r.iterationInertia[i - 1] * (1 + 1e-6));
    double obj = 0;
    std::vector<std::int64_t> sizes(k, 0);
    for (std::int64_t i = 0; i < b.n; ++i) {
      obj += sqDist(&b.points[i * d], &ref[std::size_t(r.assignments[i]) * d], d);
      ++sizes[r.assignments[i]];
    }
    CHECK_NEAR(r.inertia, obj, 1e-5 * obj);
    CHECK(r.counts == sizes);
  }
}

TEST_CASE("seeding: distinct random rows, k-means++ finds every separated blob") {
  Rng rng(3);
  const std::vector<std::int64_t> perm = randomSeedRows(50, 50, rng);
  CHECK_EQ(std::set<std::int64_t>(perm.begin(), perm.end()).size(), std::size_t(50));
  const std::vector<std::int64_t> few = randomSeedRows(10000000, 1000, rng);  // sparse shuffle
  CHECK_EQ(std::set<std::int64_t>(few.begin(), few.end()).size(), std::size_t(1000));
  CHECK(*std::max_element(few.begin(), few.end()) < 10000000);
  CHECK_THROWS_WITH(randomSeedRows(3, 4, rng), "need at least K points");

  const int d = 8, blobs = 10;
  const Blobs b = makeBlobs(blobs, 100, d, 100.0, 0.5, 21);
  const std::vector<std::int64_t> rows = kmeansPlusPlusRows(b.points.data(), b.n, d, blobs, rng);
  std::set<int> hit;
  for (std::int64_t r : rows) hit.insert(b.blob[r]);
  CHECK_EQ(hit.size(), std::size_t(blobs));
}

TEST_CASE("well-separated blobs are recovered") {
  const int d = 16, blobs = 8;
  const Blobs b = makeBlobs(blobs, 400, d, 50.0, 0.3, 31);
  KMeansOptions o;
  o.k = blobs;
  o.init = KMeansInit::PlusPlus;
  const KMeansResult pp = kmeans(b.points.data(), b.n, d, o);
  CHECK(everyClusterPure(pp.assignments, b.blob, blobs));
  CHECK(std::count(pp.counts.begin(), pp.counts.end(), 400) == blobs);  // one cluster per blob
  o.k = 2 * blobs;  // random init may merge blobs with K = #blobs; with more clusters none is mixed
  o.init = KMeansInit::Random;
  const KMeansResult rnd = kmeans(b.points.data(), b.n, d, o);
  CHECK(everyClusterPure(rnd.assignments, b.blob, o.k));
  o.init = KMeansInit::PlusPlus;
  o.plusPlusSampleSize = 500;  // seeding on a sample
  CHECK(everyClusterPure(kmeans(b.points.data(), b.n, d, o).assignments, b.blob, o.k));
}

TEST_CASE("empty clusters: faiss's split rule on a hand example") {
  const int d = 3;
  // K = 2, n = 10: only cluster 1 can be picked (p = 9/8 >= 1, cluster 0 has p < 0).
  std::vector<float> c = {0, 0, 0, 1, 2, 4};
  std::vector<double> counts = {0, 10};
  Rng rng(1);
  CHECK_EQ(splitEmptyClusters(c, counts, d, 10, rng), std::int64_t(1));
  const float up = 1 + 1.f / 1024, down = 1 - 1.f / 1024;
  CHECK(c == std::vector<float>({1 * up, 2 * down, 4 * up, 1 * down, 2 * up, 4 * down}));
  CHECK(counts == std::vector<double>({5, 5}));
  // Two empty clusters out of three: both re-seeded, sizes conserved.
  std::vector<float> c3 = {0, 0, 0, 1, 2, 4, 0, 0, 0};
  std::vector<double> counts3 = {0, 10, 0};
  CHECK_EQ(splitEmptyClusters(c3, counts3, d, 10, rng), std::int64_t(2));
  CHECK_EQ(counts3[0] + counts3[1] + counts3[2], 10.0);
  CHECK(counts3[0] > 0 && counts3[1] > 0 && counts3[2] > 0);
  for (float v : c3) CHECK(v != 0.f);
}

TEST_CASE("empty clusters: splitting is triggered and leaves none empty") {
  const int d = 4;
  Rng rng(9);
  // 60 distinct locations, each repeated 80 times: K = 40 random seeds almost surely pick the
  // same location twice, so the first assignment leaves clusters empty.
  std::vector<float> loc(60 * d);
  for (float& v : loc) v = float(10 * uniform01(rng));
  std::vector<float> x;
  for (int r = 0; r < 80; ++r) x.insert(x.end(), loc.begin(), loc.end());
  const std::int64_t n = 60 * 80;
  KMeansOptions o;
  o.k = 40;
  o.seed = 2;
  const KMeansResult r = kmeans(x.data(), n, d, o);
  CHECK(r.splits > 0);
  CHECK(std::count(r.counts.begin(), r.counts.end(), 0) == 0);
  // K > distinct points: splits cannot help, but nothing breaks and centroids stay finite.
  o.k = 70;
  const KMeansResult over = kmeans(x.data(), n, d, o);
  CHECK(over.splits > 0);
  CHECK(std::all_of(over.centroids.begin(), over.centroids.end(), [](float v) { return std::isfinite(v); }));
  std::int64_t total = 0;
  for (std::int64_t s : over.counts) total += s;
  CHECK_EQ(total, n);
  CHECK(std::count_if(over.counts.begin(), over.counts.end(), [](std::int64_t s) { return s > 0; }) <= 60);
}

TEST_CASE("determinism: same seed same result, other seed other result, any thread count") {
  const int d = 10;
  const Blobs b = makeBlobs(20, 100, d, 5.0, 1.0, 41);
  for (KMeansInit init : {KMeansInit::Random, KMeansInit::PlusPlus}) {
    KMeansOptions o;
    o.k = 25;
    o.init = init;
    o.seed = 77;
    o.tiling.threads = 2;
    const KMeansResult a = kmeans(b.points.data(), b.n, d, o);
    const KMeansResult a2 = kmeans(b.points.data(), b.n, d, o);
    o.tiling.threads = 1;
    const KMeansResult a1 = kmeans(b.points.data(), b.n, d, o);
    CHECK(a.centroids == a2.centroids);
    CHECK(a.assignments == a2.assignments);
    CHECK(a.centroids == a1.centroids);
    CHECK_EQ(a.inertia, a1.inertia);
    o.seed = 78;
    CHECK(kmeans(b.points.data(), b.n, d, o).centroids != a.centroids);
  }
}

TEST_CASE("k-means rejects bad input and can be cancelled") {
  std::vector<float> x = {0, 1, 2, 3, 4, 5};
  KMeansOptions o;
  o.k = 4;
  CHECK_THROWS_WITH(kmeans(x.data(), 3, 2, o), "3 points for K = 4");
  o.k = 2;
  x[3] = std::nanf("");
  CHECK_THROWS_WITH(kmeans(x.data(), 3, 2, o), "row 1, column 1");
  const Blobs b = makeBlobs(4, 200, 3, 5.0, 1.0, 1);
  CancelAfter cancel(3);
  CHECK_THROWS_WITH(kmeans(b.points.data(), b.n, 3, o, cancel), "cancelled");
}

TEST_CASE("streaming k-means follows the running-mean formula on a hand example") {
  // First chunk {0, 1, 10, 11} with K = 2: whatever two distinct seeds are drawn, Lloyd ends at
  // {0.5, 10.5} with N = {2, 2}.
  const std::vector<float> first = {0, 1, 10, 11};
  KMeansOptions o;
  o.k = 2;
  StreamingKMeans s(o);
  CHECK_THROWS_WITH(s.update(first.data(), 4, 1), "before init");
  s.init(first.data(), 4, 1);
  const int lo = s.centroids()[0] < s.centroids()[1] ? 0 : 1, hi = 1 - lo;
  CHECK_NEAR(s.centroids()[lo], 0.5, 1e-6);
  CHECK_NEAR(s.centroids()[hi], 10.5, 1e-6);
  CHECK_EQ(s.counts()[lo], std::int64_t(2));
  // Chunk {2, 12, 12}: low gets n = 1 → N = 3, η = 1/3: c = 2/3·0.5 + 1/3·2 = 1;
  // high gets n = 2 → N = 4, η = 1/2: c = (10.5 + 12)/2 = 11.25.
  const std::vector<float> second = {2, 12, 12};
  s.update(second.data(), 3, 1);
  CHECK_NEAR(s.centroids()[lo], 1.0, 1e-6);
  CHECK_NEAR(s.centroids()[hi], 11.25, 1e-6);
  CHECK_EQ(s.counts()[lo], std::int64_t(3));
  CHECK_EQ(s.counts()[hi], std::int64_t(4));
  // Chunk {100}: only high moves, N = 5, η = 1/5: c = 0.8·11.25 + 0.2·100 = 29; low untouched.
  const std::vector<float> third = {100};
  s.update(third.data(), 1, 1);
  CHECK_NEAR(s.centroids()[hi], 29.0, 1e-5);
  CHECK_NEAR(s.centroids()[lo], 1.0, 1e-6);
  CHECK_EQ(s.counts()[hi], std::int64_t(5));
  CHECK_EQ(s.chunksSeen(), std::int64_t(3));
  const std::vector<float> probe = {0.9f, 20.f};
  const std::vector<std::int32_t> a = s.assign(probe.data(), 2, 1);
  CHECK_EQ(a[0], lo);
  CHECK_EQ(a[1], hi);
  CHECK_THROWS_WITH(s.update(probe.data(), 1, 2), "dimension 2");
}

TEST_CASE("sqrt-inverse-frequency weights, empty bins guarded") {
  // counts {1, 4, 0, 16}: mean 21/4; w ∝ sqrt(mean/n) ∝ 1, 1/2, 0, 1/4 → /1.75.
  std::int64_t empty = -1;
  const std::vector<double> w = inverseSqrtFrequencyWeights({1, 4, 0, 16}, &empty);
  CHECK_EQ(empty, std::int64_t(1));
  CHECK_NEAR(w[0], 1 / 1.75, 1e-12);
  CHECK_NEAR(w[1], 0.5 / 1.75, 1e-12);
  CHECK_EQ(w[2], 0.0);
  CHECK_NEAR(w[3], 0.25 / 1.75, 1e-12);
  CHECK(clusterLossWeights({1, 4, 0, 16}) == w);
  CHECK(labelSamplingProbabilities({1, 4, 0, 16}) == w);
  const std::vector<double> equal = clusterLossWeights({5, 5, 5, 5});
  for (double v : equal) CHECK_NEAR(v, 0.25, 1e-15);
  CHECK_THROWS_WITH(clusterLossWeights({0, 0}), "every one of the 2 bins is empty");
}

TEST_CASE("Ward merge: well-separated blobs become their groups, weights and empties respected") {
  // Three blobs of 4 centres in 2-D, far apart; sizes 1..12; one empty cluster near blob 2.
  std::vector<float> c;
  std::vector<std::int64_t> sizes;
  const float blob[3][2] = {{0, 0}, {100, 0}, {0, 100}};
  for (int b = 0; b < 3; ++b)
    for (int i = 0; i < 4; ++i) {
      c.push_back(blob[b][0] + float(i % 2));
      c.push_back(blob[b][1] + float(i / 2));
      sizes.push_back(1 + b * 4 + i);
    }
  c.push_back(1);
  c.push_back(99);
  sizes.push_back(0);
  const WardMerge m = wardMerge(c.data(), sizes, 13, 2, 3);
  CHECK_EQ(m.groups, 3);
  CHECK_EQ(m.merges.size(), std::size_t(9));
  for (int i = 0; i < 12; ++i) CHECK_EQ(m.group[std::size_t(i)], i / 4);  // numbered by smallest member
  CHECK_EQ(m.group[12], 2);                                               // the empty one joins its neighbours
  for (std::size_t s = 1; s < m.cost.size(); ++s) CHECK(m.cost[s] >= m.cost[s - 1] - 1e-9);  // Ward is monotone
  // Two points of a blob: merging the heavy pair costs n_a n_b/(n_a+n_b) ‖Δ‖² exactly.
  const std::vector<float> two{0, 0, 3, 4};
  const WardMerge p = wardMerge(two.data(), {2, 6}, 2, 2, 1);
  CHECK_NEAR(p.cost[0], 2.0 * 6.0 / 8.0 * 25.0, 1e-9);
  CHECK_THROWS_WITH(wardMerge(two.data(), {0, 0}, 2, 2, 1), "every cluster is empty");
  CHECK_THROWS_WITH(wardMerge(two.data(), {1, 1}, 2, 2, 0), ">= 1");
}
