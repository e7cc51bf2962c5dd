// A per-point class map (refine's, a supervised model's) as clusters an analyst can keep reviewing:
// each cluster cut by the classes the map gives its points. The part of the cluster's most common
// class keeps the cluster's id (a cluster the map does not split is the same cluster, so the
// analyst's picture of the scene holds); every other part gets a new id, above all existing ids, in
// the order (cluster, class code). A session over these clusters, each named with its class
// (nameClassMapClusters), draws exactly the class map, and a cluster the map split shows as several
// clusters, each named, each open to a new name.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

namespace dc3dcd {

class ReviewSession;

struct ClassMapClusters {
  std::vector<std::int32_t> clusterOfPoint;  // per point; -1 where the input cluster is < 0
  std::map<std::int32_t, int> classOf;       // per new cluster id: its class code (kUnassigned: none)
  int splitClusters = 0;                      // input clusters cut into two parts or more
};

// `cluster` and `code` per point, of equal length (else Error); a code < 0 or 255 (the change
// maps' unassigned) is "no class": such points form a part of their own, unnamed. Points without a
// cluster (< 0) stay without one whatever their class.
ClassMapClusters clustersOfClassMap(const std::vector<std::int32_t>& cluster, const std::vector<int>& code);

// Names every cluster of `session` that `classOf` names (one assignBatch per class: one undoable
// command each); returns the clusters named.
int nameClassMapClusters(ReviewSession& session, const std::map<std::int32_t, int>& classOf);

}  // namespace dc3dcd
