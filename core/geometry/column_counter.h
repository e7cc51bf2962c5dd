// Exact neighbour COUNTS in a ball and in the infinite vertical cylinder of the same radius
// (the stability feature f9, reference-method.md §5.1), for many queries against one cloud.
//
// A k-d tree visits every counted point (≈ 1 000 per query at ALS densities and r = 5 m) through
// its branchy traversal. Here the cloud is bucketed into planar cells (r/2) stored row by row,
// each cell's points sorted by z: along each row of cells the circle's chord splits the cells
// into wholly inside (their count goes to the cylinder by a prefix difference; their z range
// decides the ball in O(1) when it lies within or beyond the sphere's slab) and crossed ones,
// whose points — merged into contiguous runs — are tested by vectorised loops. About 10× faster
// than two k-d tree counts (tests/bench/bench_features). The result is identical to testing every point with float
// arithmetic `dx² + dy² (+ dz²) ≤ r²` (the k-d tree's metric): cell-level shortcuts use safety
// margins and leave borderline points to the per-point test.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dc3dcd {

class ColumnCounter {
 public:
  // `xyz`: interleaved float coordinates (copied: the counter owns its bucketed layout).
  // `radius`: the query radius the cell size is tuned for (any radius can be queried).
  ColumnCounter(const float* xyz, std::size_t count, float radius);

  struct Counts {
    std::size_t ball = 0;      // 3-D distance ≤ r
    std::size_t cylinder = 0;  // planar distance ≤ r, z unbounded
  };
  Counts count(const float* query, float radius) const;

  std::size_t size() const { return z_.size(); }

 private:
  float cell_ = 1, x0_ = 0, y0_ = 0;
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // nx * ny + 1 offsets into the arrays below
  std::vector<float> x_, y_, z_;      // points grouped by cell, sorted by z within a cell
};

}  // namespace dc3dcd
