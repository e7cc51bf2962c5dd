// The paper's weakly supervised baseline (reference-method.md §7): k-means on the 10 hand-crafted
// features of epoch 2, one cluster id per epoch-2 point. The reference code for it is absent; our
// choice, as recommended there: features on the RAW clouds (as the feature script), then averaged
// in the dl0 voxels of epoch 2 (1 m, as the network sees them), k-means on the dl0 points, and
// every raw point takes the cluster of its voxel. `dl0 = 0` clusters the raw points instead.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "cloud/epoch_pair.h"
#include "cluster/kmeans.h"
#include "common/progress.h"
#include "features/hand_crafted.h"

namespace dc3dcd {

// Computes f0..f9 of both epochs unless a cloud already carries them (an Urb3DCD features file or
// our own `features` output), and adds them as channels. Returns true if anything was computed.
bool ensureFeatureChannels(EpochPair& pair, const FeatureOptions& options, Progress& progress = noProgress());

struct BaselineOptions {
  int k = 50;
  double dl0 = 1.0;            // voxel of the clustered points, m; 0 = raw points
  // z-score each feature before clustering. Off by default: the reference feeds raw features to
  // its network and says nothing of the baseline's scaling; raw values let stability (0..100)
  // and rank (1..10) dominate the distance — measured both ways in the benchmark notes.
  bool standardize = false;
  KMeansOptions kmeans;        // k and seed are taken from here after `k` / `seed` below
  std::uint64_t seed = kDefaultSeed;
  FeatureOptions features;
};

struct BaselineResult {
  std::vector<std::int32_t> clusterOfPoint;  // per raw epoch-2 point
  std::vector<std::int64_t> clusterSizes;    // per cluster, over raw epoch-2 points
  std::size_t clusteredPoints = 0;           // rows given to k-means (dl0 voxels or raw points)
  double featureSeconds = 0, clusterSeconds = 0;
  nlohmann::json config;
};

nlohmann::json toJson(const BaselineOptions& options);

// `pair` gets f0..f9 (if absent) and epoch 2 a `cluster_id` channel (uint16, no data 65535).
BaselineResult runKMeansBaseline(EpochPair& pair, const BaselineOptions& options,
                                 Progress& progress = noProgress());

// Adds `cluster_id` (uint16, no data 65535) to the cloud.
void addClusterChannel(PointCloud& cloud, const std::vector<std::int32_t>& clusters);

}  // namespace dc3dcd
