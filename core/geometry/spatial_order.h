// Memory locality for neighbour searches (the change-distance baselines, the hand-crafted
// features): a Z-order (Morton) permutation of points, and a k-d tree built over a Z-ordered copy
// of a cloud. Visiting queries in Z-order and storing the reference points in Z-order keeps
// consecutive k-d tree searches in the same cache lines: on 0.5 M random-order queries against
// 1 M points this is ~6x faster for the queries and ~2x for the tree build
// (tests/bench/bench_c2c.cpp). LiDAR files in scan order gain less, shuffled or merged ones as
// much.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/kd_tree.h"

namespace dc3dcd {

// The grid the Morton code is taken on, 1024 cells along a side of the points' bounding box:
// - Cubic: cubes, 1024 along the longest side. A cloud is mostly flat (an ALS tile: 1 km across,
//   30 m high); cells scaled per axis are thin slabs that send consecutive points far apart in
//   the plane (the hand-crafted features' queries: 1.5x the CPU time on flat ground).
// - PerAxis: 1024 along every side. The baselines' trees keep it: a tree's point order decides
//   which of two equidistant points is "nearest", hence C2C's dz/dxy and local plane on ties.
enum class MortonGrid { Cubic, PerAxis };

// Indices 0..n-1 of interleaved xyz points sorted by their Morton code (non-finite coordinates
// go last).
std::vector<std::uint32_t> spatialOrder(const float* xyz, std::size_t count, MortonGrid grid = MortonGrid::Cubic);

// A k-d tree over a Z-ordered copy of `xyz`; tree indices are positions in the copy,
// `original[i]` maps them back to the input.
class SortedKdTree {
 public:
  SortedKdTree(const float* xyz, std::size_t count, MortonGrid grid = MortonGrid::Cubic);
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
