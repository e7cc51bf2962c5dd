// Splitting a mixed group (or cluster) into sub-clusters: k-means on its own points' features,
// the analyst's "this group holds two kinds of change". A split is a RECORD, not a relabelling of
// points: the source clusters, the feature space (names, standardisation), the sub-centroids and
// the seed they came from, and the new cluster ids. Every point of a source cluster goes to the
// nearest sub-centroid (squared L2, ties to the smaller index), so the split is reproduced exactly
// from the record and the epoch-2 cloud, by the studio, by the export and by `apply-mapping`
// (the change map is by (cluster, sub-cluster) → class: sub-clusters are ordinary cluster ids).
//
// Feature space of a point: the 10 hand-crafted features f0..f9 when epoch 2 carries them, plus
// its height change (z minus the planar-nearest epoch-1 z) and whether it has no epoch-1 point
// within the statistics' radius (0/1); without the features, its (x, y, z) offsets instead. Each
// column standardised over the split points (mean, standard deviation; a constant column gets
// scale 1). Same record → same sub-clusters; same seed and points → same record.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "review/cluster_statistics.h"

namespace dc3dcd {

struct ClusterSplit {
  std::vector<std::int32_t> sources;  // the clusters split (retired from review), increasing
  std::vector<std::string> columns;   // feature space: "f0".."f9" or "x","y","z", then "dz", "new"
  std::vector<double> mean, scale;    // standardisation per column
  std::vector<float> centroids;       // parts × columns, standardised space
  std::vector<std::int32_t> ids;      // new cluster id per part (above every id in use)
  std::uint64_t seed = 0;
  std::vector<ClusterStats> stats;    // statistics of each new cluster, in `ids` order

  int parts() const { return int(ids.size()); }
  nlohmann::json toJson() const;
  static ClusterSplit fromJson(const nlohmann::json& j, const std::string& source, const std::string& field);
};

struct SplitRequest {
  std::vector<std::int32_t> sources;  // clusters whose points are split together
  int parts = 2;                      // k of the k-means, >= 2
  std::uint64_t seed = 1;
  std::int32_t firstNewId = 0;        // ids[p] = firstNewId + p (ReviewSession::nextClusterId())
};

// Plans a split (the expensive part: run it in a worker thread). `clusterOfPoint2` are the ids the
// session sees (after earlier splits: refinedClusterIds). Throws Error when the sources hold fewer
// points than parts, or parts < 2. About a second for 100 k points.
ClusterSplit planSplit(const EpochPair& pair, const std::vector<std::int32_t>& clusterOfPoint2,
                       const SplitRequest& request, const ClusterStatisticsOptions& options = {},
                       Progress& progress = noProgress());

// `clusterOfPoint2` with the splits applied in order (a later split may split an earlier one's
// sub-cluster). Needs the same epoch pair the splits were planned on.
std::vector<std::int32_t> applySplits(const EpochPair& pair, std::vector<std::int32_t> clusterOfPoint2,
                                      const std::vector<ClusterSplit>& splits,
                                      const ClusterStatisticsOptions& options = {});

}  // namespace dc3dcd
