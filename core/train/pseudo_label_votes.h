// Pseudo-labels by integer votes (reference-method.md §4.4): every occurrence of an epoch-2 dl0
// point in a grid cylinder votes for the cluster its feature is nearest to; the pseudo-label is
// the cluster with most votes, ties to the smallest id. A dense K-wide counter per point (the
// reference's int8 table) would be 1000 × the points; a point only gets a handful of votes (its
// cover count), so the votes are kept as a sparse list of (point, cluster) pairs and counted by
// sorting at the end. Points that got no vote are reported (the reference silently gives them
// cluster 0); the trainer gives them the label of the nearest voted point.
#pragma once

#include <cstdint>
#include <vector>

namespace dc3dcd {

class PseudoLabelVotes {
 public:
  explicit PseudoLabelVotes(std::size_t points) : points_(points) {}

  // One vote of dl0 point `point` for `cluster` (>= 0).
  void add(std::uint32_t point, std::int32_t cluster);

  // Per point: the cluster with most votes (ties to the smallest id), −1 without a vote.
  std::vector<std::int32_t> labels() const;

  std::size_t points() const { return points_; }
  std::size_t votes() const { return votes_.size(); }

 private:
  std::size_t points_;
  std::vector<std::uint64_t> votes_;  // point << 32 | cluster: sorting groups points, clusters ascending
};

}  // namespace dc3dcd
