// k-d tree over one epoch's points (nanoflann), built once and queried many times: kNN, radius
// (ball) queries, and — with dims = 2 — vertical-cylinder queries on (x, y) only. Batch queries
// run on all threads (OpenMP). Cross-epoch queries are plain queries with the other epoch's
// points: both epochs of an EpochPair share one origin, so their float offsets are comparable.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "cloud/point_cloud.h"

namespace dc3dcd {

inline constexpr std::uint32_t kNoNeighbour = std::numeric_limits<std::uint32_t>::max();

// A fixed-width table of neighbour indices per query point (padded with kNoNeighbour), sorted by
// distance within a row; `sqDistance` has the same layout.
struct NeighbourTable {
  std::size_t rows = 0, cols = 0;
  std::vector<std::uint32_t> index;
  std::vector<float> sqDistance;
  std::uint32_t at(std::size_t r, std::size_t c) const { return index[r * cols + c]; }
  const std::uint32_t* row(std::size_t r) const { return index.data() + r * cols; }
  // Number of real neighbours in row r.
  std::size_t count(std::size_t r) const;
};

class KdTree {
 public:
  // `xyz`: interleaved float coordinates (stride 3) that must outlive the tree unchanged.
  // dims = 3: Euclidean; dims = 2: planar distance on (x, y), z ignored (vertical cylinders).
  KdTree(const float* xyz, std::size_t count, int dims = 3);
  explicit KdTree(const PointCloud& cloud, int dims = 3);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  std::size_t size() const { return count_; }
  int dims() const { return dims_; }
  const float* points() const { return xyz_; }

  // `query` is 3 floats (z unused when dims = 2). Sorted by distance; returns the number found.
  std::size_t knn(const float* query, std::size_t k, std::uint32_t* indices, float* sqDistances) const;
  // The same k nearest but ties broken by the lower index rather than by the order the tree
  // visits its leaves: the first k by (distance, index), whatever the tree. Two trees over point
  // sets that share every point within the k-th distance (in the same index order) answer alike.
  std::size_t knnByIndex(const float* query, std::size_t k, std::uint32_t* indices, float* sqDistances) const;
  // Nearest point, or kNoNeighbour for an empty tree.
  std::uint32_t nearest(const float* query, float* sqDistance = nullptr) const;
  // Every point within `radius` (inclusive), optionally sorted by distance.
  void radius(const float* query, float radius, std::vector<std::uint32_t>& indices,
              std::vector<float>* sqDistances = nullptr, bool sorted = false) const;
  std::size_t countWithin(const float* query, float radius) const;

  // Batch queries over `n` interleaved query points, multi-threaded.
  NeighbourTable knnBatch(const float* queries, std::size_t n, std::size_t k) const;
  // Up to `maxNeighbours` nearest points within `radius` per query (the nearest are kept when
  // the limit is reached), padded with kNoNeighbour.
  NeighbourTable radiusBatch(const float* queries, std::size_t n, float radius,
                             std::size_t maxNeighbours) const;
  // Nearest point of this tree for each query (cross-epoch 1-NN).
  std::vector<std::uint32_t> nearestBatch(const float* queries, std::size_t n,
                                          std::vector<float>* sqDistances = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const float* xyz_ = nullptr;
  std::size_t count_ = 0;
  int dims_ = 3;
};

}  // namespace dc3dcd
