#include "geometry/kd_tree.h"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <numeric>

#include "common/error.h"

namespace dc3dcd {

namespace {
// nanoflann's dataset interface over interleaved float xyz (stride 3 whatever the tree's dims).
struct InterleavedPoints {
  const float* xyz;
  std::size_t count;
  std::size_t kdtree_get_point_count() const { return count; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return xyz[3 * i + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
template <int D>
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, InterleavedPoints>,
                                                 InterleavedPoints, D, std::uint32_t>;
}  // namespace

struct KdTree::Impl {
  InterleavedPoints data;
  std::unique_ptr<Tree<3>> t3;
  std::unique_ptr<Tree<2>> t2;

  template <class F>
  auto visit(F&& f) const {
    return t3 ? f(*t3) : f(*t2);
  }
};

std::size_t NeighbourTable::count(std::size_t r) const {
  std::size_t c = 0;
  while (c < cols && index[r * cols + c] != kNoNeighbour) ++c;
  return c;
}

KdTree::KdTree(const float* xyz, std::size_t count, int dims)
    : impl_(std::make_unique<Impl>()), xyz_(xyz), count_(count), dims_(dims) {
  if (dims != 2 && dims != 3) throw Error("KdTree: dims must be 2 or 3");
  if (count >= kNoNeighbour) throw Error("KdTree: too many points for 32-bit indices");
  impl_->data = {xyz, count};
  const nanoflann::KDTreeSingleIndexAdaptorParams params(16);
  if (dims == 3) {
    impl_->t3 = std::make_unique<Tree<3>>(3, impl_->data, params);
    if (count) impl_->t3->buildIndex();
  } else {
    impl_->t2 = std::make_unique<Tree<2>>(2, impl_->data, params);
    if (count) impl_->t2->buildIndex();
  }
}

KdTree::KdTree(const PointCloud& cloud, int dims) : KdTree(cloud.positions(), cloud.size(), dims) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::size_t KdTree::knn(const float* query, std::size_t k, std::uint32_t* indices,
                        float* sqDistances) const {
  if (count_ == 0 || k == 0) return 0;
  return impl_->visit([&](const auto& t) { return t.knnSearch(query, k, indices, sqDistances); });
}

std::uint32_t KdTree::nearest(const float* query, float* sqDistance) const {
  std::uint32_t i = kNoNeighbour;
  float d = std::numeric_limits<float>::infinity();
  knn(query, 1, &i, &d);
  if (sqDistance) *sqDistance = d;
  return i;
}

namespace {
// nanoflann's leaves only test `dist < worstDist()`, and its RadiusResultSet keeps `dist < r²`:
// both exclusive. Our radius queries are inclusive (a point exactly at r belongs to the ball or
// cylinder, as in the reference's `<= r`), so the result sets below report the next float above
// r² as their worst distance and keep `dist <= r²` themselves.
float inclusiveBound(float r2) { return std::nextafter(r2, std::numeric_limits<float>::infinity()); }

// Every point within r (unsorted), collected into caller-owned vectors.
struct CollectResult {
  float r2, bound;
  std::vector<std::uint32_t>& indices;
  std::vector<float>* sqDistances;
  std::size_t size() const { return indices.size(); }
  bool full() const { return true; }
  bool addPoint(float d, std::uint32_t i) {
    if (d <= r2) {
      indices.push_back(i);
      if (sqDistances) sqDistances->push_back(d);
    }
    return true;
  }
  float worstDist() const { return bound; }
};

// Counts without storing.
struct CountResult {
  float r2, bound;
  std::size_t n = 0;
  std::size_t size() const { return n; }
  bool full() const { return true; }
  bool addPoint(float d, std::uint32_t) {
    n += d <= r2;
    return true;
  }
  float worstDist() const { return bound; }
};

// The k nearest within r, sorted: a kNN result set whose initial worst distance is r² instead
// of +inf, so sparse regions and small radii prune the search from the start (kNN-then-cut
// visits the k nearest however far they are).
struct BoundedKnnResult {
  std::uint32_t* idx;
  float* dist;
  std::size_t capacity, n = 0;
  float r2, bound;
  std::size_t size() const { return n; }
  bool full() const { return n == capacity; }
  bool addPoint(float d, std::uint32_t i) {
    if (d > r2) return true;
    std::size_t k = n;
    for (; k > 0 && dist[k - 1] > d; --k)
      if (k < capacity) {
        dist[k] = dist[k - 1];
        idx[k] = idx[k - 1];
      }
    if (k < capacity) {
      dist[k] = d;
      idx[k] = i;
    }
    if (n < capacity) ++n;
    return true;
  }
  float worstDist() const { return n < capacity ? bound : dist[capacity - 1]; }
};

// The k first by (distance, index). The worst distance reported is the next float above the
// k-th's, so that nanoflann offers the points at exactly that distance too (its tests are strict).
struct IndexOrderedKnnResult {
  std::uint32_t* idx;
  float* dist;
  std::size_t capacity, n = 0;
  std::size_t size() const { return n; }
  bool full() const { return n == capacity; }
  static bool before(float d, std::uint32_t i, float e, std::uint32_t j) { return d < e || (d == e && i < j); }
  bool addPoint(float d, std::uint32_t i) {
    if (n == capacity && !before(d, i, dist[n - 1], idx[n - 1])) return true;
    std::size_t k = n < capacity ? n++ : n - 1;  // full: the last one drops out
    for (; k > 0 && before(d, i, dist[k - 1], idx[k - 1]); --k) {
      dist[k] = dist[k - 1];
      idx[k] = idx[k - 1];
    }
    dist[k] = d;
    idx[k] = i;
    return true;
  }
  float worstDist() const { return n < capacity ? std::numeric_limits<float>::max() : inclusiveBound(dist[capacity - 1]); }
};
}  // namespace

std::size_t KdTree::knnByIndex(const float* query, std::size_t k, std::uint32_t* indices, float* sqDistances) const {
  if (count_ == 0 || k == 0) return 0;
  IndexOrderedKnnResult result{indices, sqDistances, k};
  impl_->visit([&](const auto& t) { return t.findNeighbors(result, query, nanoflann::SearchParams()); });
  return result.n;
}

void KdTree::radius(const float* query, float radius, std::vector<std::uint32_t>& indices,
                    std::vector<float>* sqDistances, bool sorted) const {
  indices.clear();
  if (sqDistances) sqDistances->clear();
  if (count_ == 0 || !(radius >= 0)) return;
  const float r2 = radius * radius;
  if (!sorted) {
    CollectResult result{r2, inclusiveBound(r2), indices, sqDistances};
    impl_->visit([&](const auto& t) { return t.findNeighbors(result, query, nanoflann::SearchParams()); });
    return;
  }
  std::vector<float> dist;
  CollectResult result{r2, inclusiveBound(r2), indices, &dist};
  impl_->visit([&](const auto& t) { return t.findNeighbors(result, query, nanoflann::SearchParams()); });
  std::vector<std::uint32_t> order(indices.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return dist[a] < dist[b] || (dist[a] == dist[b] && indices[a] < indices[b]);
  });
  std::vector<std::uint32_t> sortedIndices(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sortedIndices[k] = indices[order[k]];
  indices.swap(sortedIndices);
  if (sqDistances) {
    sqDistances->resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) (*sqDistances)[k] = dist[order[k]];
  }
}

std::size_t KdTree::countWithin(const float* query, float radius) const {
  if (count_ == 0 || !(radius >= 0)) return 0;
  const float r2 = radius * radius;
  CountResult result{r2, inclusiveBound(r2)};
  impl_->visit([&](const auto& t) { return t.findNeighbors(result, query, nanoflann::SearchParams()); });
  return result.n;
}

NeighbourTable KdTree::knnBatch(const float* queries, std::size_t n, std::size_t k) const {
  NeighbourTable table;
  table.rows = n;
  table.cols = k;
  table.index.assign(n * k, kNoNeighbour);
  table.sqDistance.assign(n * k, std::numeric_limits<float>::infinity());
#pragma omp parallel for schedule(dynamic, 256) if (n > 512)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(n); ++q)
    knn(queries + 3 * q, k, table.index.data() + q * k, table.sqDistance.data() + q * k);
  return table;
}

NeighbourTable KdTree::radiusBatch(const float* queries, std::size_t n, float radius,
                                   std::size_t maxNeighbours) const {
  NeighbourTable table;
  table.rows = n;
  table.cols = maxNeighbours;
  table.index.assign(n * maxNeighbours, kNoNeighbour);
  table.sqDistance.assign(n * maxNeighbours, std::numeric_limits<float>::infinity());
  if (maxNeighbours == 0) return table;
  const float r2 = radius * radius;
  const float bound = inclusiveBound(r2);
#pragma omp parallel for schedule(dynamic, 256) if (n > 512)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(n); ++q) {
    if (count_ == 0 || !(radius >= 0)) continue;
    BoundedKnnResult result{table.index.data() + q * maxNeighbours,
                            table.sqDistance.data() + q * maxNeighbours, maxNeighbours, 0, r2, bound};
    impl_->visit([&](const auto& t) {
      return t.findNeighbors(result, queries + 3 * q, nanoflann::SearchParams());
    });
  }
  return table;
}

std::vector<std::uint32_t> KdTree::nearestBatch(const float* queries, std::size_t n,
                                                std::vector<float>* sqDistances) const {
  std::vector<std::uint32_t> out(n, kNoNeighbour);
  if (sqDistances) sqDistances->assign(n, std::numeric_limits<float>::infinity());
#pragma omp parallel for schedule(dynamic, 512) if (n > 1024)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(n); ++q)
    out[q] = nearest(queries + 3 * q, sqDistances ? sqDistances->data() + q : nullptr);
  return out;
}

}  // namespace dc3dcd
