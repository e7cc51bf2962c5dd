// Memory locality for the change-distance baselines: a Z-order (Morton) permutation of points,
// and a k-d tree built over a Z-ordered copy of a cloud. Visiting queries in Z-order and storing
// the reference points in Z-order keeps consecutive k-d tree searches in the same cache lines:
// on 0.5 M random-order queries against 1 M points this is ~6x faster for the queries and ~2x for
// the tree build (tests/bench/bench_c2c.cpp). LiDAR files in scan order gain less, shuffled or
// merged ones as much. (A geometry-wide concept; kept here until another area needs it.)
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/kd_tree.h"

namespace dc3dcd {

// Indices 0..n-1 of interleaved xyz points sorted by their Morton code on a 1024³ grid over the
// points' bounding box (non-finite coordinates go last).
std::vector<std::uint32_t> spatialOrder(const float* xyz, std::size_t count);

// A k-d tree over a Z-ordered copy of `xyz`; tree indices are positions in the copy,
// `original[i]` maps them back to the input.
class SortedKdTree {
 public:
  SortedKdTree(const float* xyz, std::size_t count);
  SortedKdTree(const SortedKdTree&) = delete;
  SortedKdTree& operator=(const SortedKdTree&) = delete;

  const KdTree& tree() const { return tree_; }
  const std::vector<std::uint32_t>& original() const { return original_; }

 private:
  std::vector<std::uint32_t> original_;
  std::vector<float> xyz_;
  KdTree tree_;
};

}  // namespace dc3dcd
