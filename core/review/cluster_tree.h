// The coarse-to-fine review's dendrogram: the K pseudo-clusters merged hierarchically by Ward
// (cluster/ward_merge.h) so that an analyst names ~50 groups instead of 1000 clusters, and opens,
// splits or merges a group only where it is mixed. Cut at any level: cut(n) gives n groups.
//
// What is merged (the "space"):
// - Centroids: the K feature centroids the clustering itself used (DC3DCD's prototypes, the
//   k-means centroids of the baseline), when the caller has them (weighted by cluster sizes).
// - Statistics (fallback): per cluster, the columns of cluster_statistics that say what kind of
//   change a cluster is — mean height change, share without epoch 1 and, when epoch 2 carries
//   them, the 10 mean hand-crafted features — each standardised over the clusters (z-score), so
//   that no unit dominates; then height change and newness, the two columns that tell a change
//   from none, weighted by kChangeColumnWeight = √3 (in squared distance each counts as three
//   feature columns: with equal weights the features' geometry split the unchanged from the
//   changed less well: bench_simulated_analyst, 50 groups named, 68-76 % → 76-85 % of the oracle on pairs 1-3).
//   Position and size are left out on purpose: two new buildings at the two ends of the tile
//   belong in one group.
// Deterministic: Ward's ties go to the smallest pair; same table → same tree.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "review/cluster_statistics.h"

namespace dc3dcd {

// K × d centroids of the table's clusters, row k for the cluster with id ids[k].
struct ClusterCentroids {
  std::vector<std::int32_t> ids;
  int dims = 0;
  std::vector<float> values;  // ids.size() × dims, row-major
};

class ClusterTree {
 public:
  enum class Space { Centroids, Statistics };

  // A node: leaves are clusters (nodes [0, leaves())), internal nodes are Ward merges in merge
  // order (node leaves() + m is merge m, made of `left` and `right`).
  struct Node {
    std::int32_t cluster = -1;  // leaf: the cluster id; internal: -1
    int left = -1, right = -1;  // internal: child nodes
    double height = 0;          // internal: Ward cost of the merge (increase of the SSE); leaf: 0
    std::int64_t points = 0;    // points below
  };

  ClusterTree() = default;
  // Throws Error when the table is empty, or when `centroids` do not cover exactly the table's ids.
  static ClusterTree build(const ClusterStatsTable& table, const ClusterCentroids* centroids = nullptr);
  static constexpr float kChangeColumnWeight = 1.7320508f;
  // The standardised, weighted statistics rows the Statistics space uses (table order), `dims` columns.
  static std::vector<float> statisticsSpace(const ClusterStatsTable& table, int& dims);

  Space space() const { return space_; }
  int leaves() const { return leaves_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  int root() const { return int(nodes_.size()) - 1; }
  // Cluster ids under `node`, increasing.
  std::vector<std::int32_t> clustersUnder(int node) const;

  // The `groups` nodes left after undoing the last groups − 1 merges (clamped to [1, leaves()]),
  // each a group: members increasing, groups ordered by their smallest member.
  std::vector<std::vector<std::int32_t>> cut(int groups) const;

  // The number of groups chosen from the data: the coarsest cut whose groups are homogeneous,
  // i.e. keep at most `maxWithin` of the clusters' (points-weighted) sum of squares in the tree's
  // space within them, and so explain the rest (Ward's costs; scale-free: centroids or
  // statistics). At least 1, at most leaves().
  int homogeneousGroups(double maxWithin = kHomogeneousWithin) const;
  static constexpr double kHomogeneousWithin = 0.2;

  // {"space": "centroids"|"statistics", "leaves": [cluster ids], "merges": [[left, right, height]...]}
  nlohmann::json toJson() const;
  // Throws Error "<source>: tree.<field>: <problem>", also for a leaf not in `table`.
  static ClusterTree fromJson(const nlohmann::json& j, const std::string& source, const ClusterStatsTable& table);

 private:
  Space space_ = Space::Statistics;
  int leaves_ = 0;
  std::vector<Node> nodes_;
};

}  // namespace dc3dcd
