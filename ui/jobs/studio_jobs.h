// The studio's long operations, each a plain function run in a worker thread (QtConcurrent) with a
// core Progress: loading an epoch pair (plus what the views need beyond the clouds: per-point
// height change and the epoch-2 point under each epoch-1 point), reading clusters from a file, and
// running the k-means baseline. They throw dc3dcd::Error (one line for a dialog) or Cancelled.
// Results are handed to the GUI thread whole; the GUI never reads a cloud a worker is writing.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "review/cluster_statistics.h"
#include "review/review_session.h"

namespace dc3dcd::ui {

struct LoadedPair {
  std::shared_ptr<const EpochPair> pair;
  std::string path1, path2;
  // Epoch 2: z minus the z of the planar-nearest epoch-1 point (NaN: none within 2 m in plan).
  std::vector<float> heightChange2;
  // Epoch 1: z of the planar-nearest epoch-2 point minus z (NaN: none within 2 m).
  std::vector<float> heightChange1;
  // Epoch 1 point -> the planar-nearest epoch-2 point within 1.5 m (-1: none): the epoch-1 view
  // highlights what lay where the current cluster is (a demolished roof above its ground).
  std::vector<std::int32_t> epoch2Under1;
  // Epoch 2, what the cluster statistics sum (pointChangeOf, computed once here: a new clustering
  // only regroups these).
  PointChange change2;
  // How epoch 2 was aligned on epoch 1 before all this ("": not), and what it did, one line.
  std::string registration, registrationSummary;
  double seconds = 0;
};

struct LoadedClusters {
  std::vector<std::int32_t> clusterOfPoint;  // per epoch-2 point; -1: none
  ClusterStatsTable stats;
  std::string source;                        // a file path, or "k-means K=50 seed=1"
  // A resumed session's splits applied to clusterOfPoint (applySessionSplits): the clusters
  // file's own ids, and the splits in the order applied (empty: no splits).
  std::shared_ptr<const std::vector<std::int32_t>> unsplitIds;
  std::vector<ClusterSplit> appliedSplits;
  double seconds = 0;
};

// `registration`: "" (as read), or "vertical" / "icp" / "gicp": epoch 2 aligned on epoch 1 first
// (dc3dcd register; it moves points, never reorders them, so per-epoch-2 clusters still apply).
LoadedPair loadPairJob(const std::string& path1, const std::string& path2, Progress& progress,
                       const std::string& registration = "");

// Cluster ids from a cloud with `cluster_id` (or the first integer attribute readPerPointValues
// finds) or a text column; one per epoch-2 point, else Error naming the file and both counts.
LoadedClusters loadClustersJob(const LoadedPair& pair, const std::string& path, Progress& progress);

// The k-means baseline on a private copy of the pair (the GUI keeps drawing the original).
LoadedClusters kmeansJob(const LoadedPair& pair, int k, std::uint64_t seed, Progress& progress);

// The clusters of a resumed session: `ids` read again from `path` (its clusters file), checked
// (review/session_files.h: resumedClusterIds), with the session's own table.
LoadedClusters resumedClusters(const ReviewSession& session, std::vector<std::int32_t> ids, std::size_t epoch2Points,
                               const std::string& path);

// A resumed session with splits: `clusters` drawn as the session sees them (its splits applied
// over every point, in the worker that loads them), the file's ids kept in unsplitIds.
void applySessionSplits(const ReviewSession& session, const EpochPair& pair, LoadedClusters& clusters);

// Statistics of given cluster ids (the session resumes with ids from its own clusters file).
LoadedClusters clustersFromIds(const LoadedPair& pair, std::vector<std::int32_t> ids, std::string source,
                               Progress& progress);

}  // namespace dc3dcd::ui
