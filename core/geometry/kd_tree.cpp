#include "geometry/kd_tree.h"

#include <algorithm>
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

void KdTree::radius(const float* query, float radius, std::vector<std::uint32_t>& indices,
                    std::vector<float>* sqDistances, bool sorted) const {
  indices.clear();
  if (sqDistances) sqDistances->clear();
  if (count_ == 0) return;
  std::vector<std::pair<std::uint32_t, float>> found;
  const float r2 = radius * radius;
  impl_->visit([&](const auto& t) {
    return t.radiusSearch(query, r2, found, nanoflann::SearchParams(32, 0, sorted));
  });
  indices.reserve(found.size());
  for (const auto& [i, d] : found) {
    indices.push_back(i);
    if (sqDistances) sqDistances->push_back(d);
  }
}

namespace {
// Counts without storing: nanoflann result-set interface.
struct CountResult {
  float r2;
  std::size_t n = 0;
  void init() {}
  void clear() { n = 0; }
  std::size_t size() const { return n; }
  bool full() const { return true; }
  bool addPoint(float d, std::uint32_t) {
    if (d <= r2) ++n;
    return true;
  }
  float worstDist() const { return r2; }
};
}  // namespace

std::size_t KdTree::countWithin(const float* query, float radius) const {
  if (count_ == 0) return 0;
  CountResult result{radius * radius};
  impl_->visit([&](const auto& t) { return t.findNeighbors(result, query, nanoflann::SearchParams()); });
  return result.n;
}

NeighbourTable KdTree::knnBatch(const float* queries, std::size_t n, std::size_t k) const {
  NeighbourTable table;
  table.rows = n;
  table.cols = k;
  table.index.assign(n * k, kNoNeighbour);
  table.sqDistance.assign(n * k, std::numeric_limits<float>::infinity());
#pragma omp parallel for schedule(dynamic, 256)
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
#pragma omp parallel
  {
    std::vector<std::uint32_t> idx(maxNeighbours);
    std::vector<float> dist(maxNeighbours);
#pragma omp for schedule(dynamic, 256)
    for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(n); ++q) {
      // The maxNeighbours nearest, then cut at the radius: nearest kept when the limit is hit.
      const std::size_t found = knn(queries + 3 * q, maxNeighbours, idx.data(), dist.data());
      for (std::size_t c = 0; c < found && dist[c] <= r2; ++c) {
        table.index[q * maxNeighbours + c] = idx[c];
        table.sqDistance[q * maxNeighbours + c] = dist[c];
      }
    }
  }
  return table;
}

std::vector<std::uint32_t> KdTree::nearestBatch(const float* queries, std::size_t n,
                                                std::vector<float>* sqDistances) const {
  std::vector<std::uint32_t> out(n, kNoNeighbour);
  if (sqDistances) sqDistances->assign(n, std::numeric_limits<float>::infinity());
#pragma omp parallel for schedule(dynamic, 512)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(n); ++q)
    out[q] = nearest(queries + 3 * q, sqDistances ? sqDistances->data() + q : nullptr);
  return out;
}

}  // namespace dc3dcd
