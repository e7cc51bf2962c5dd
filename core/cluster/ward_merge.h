// Fewer decisions for the analyst: DC3DCD works best with many clusters (K = 1000) but an analyst
// names ~50 in a sitting. Ward's agglomerative clustering of the K cluster centres (weighted by
// cluster sizes) merges them into a reviewable number of groups; every cluster keeps its id and
// takes its group's id, so naming a group names all its members. Also the tree the studio's
// coarse-to-fine review walks (issue "studio part 2").
#pragma once

#include <cstdint>
#include <vector>

namespace dc3dcd {

struct WardMerge {
  // group[k] in [0, groups): the group of cluster k; groups numbered by their smallest member id.
  // Empty clusters (size 0) join no merge and get the group of their nearest centre.
  std::vector<std::int32_t> group;
  int groups = 0;
  // The merges in order (a, b → a, a < b cluster ids standing for their current groups) and the
  // Ward cost of each: the increase of the within-group sum of squares.
  std::vector<std::pair<std::int32_t, std::int32_t>> merges;
  std::vector<double> cost;
};

// `centres` k × d row-major; `sizes` k weights. Exact O(k²) memory, O(k² · merges) time through
// the Lance–Williams update (about a second at k = 1000). Throws Error when groups < 1 or no
// cluster is non-empty.
WardMerge wardMerge(const float* centres, const std::vector<std::int64_t>& sizes, int k, int d, int groups);

}  // namespace dc3dcd
