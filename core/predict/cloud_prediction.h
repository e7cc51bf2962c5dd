// Whole-cloud prediction (reference-method.md §1.9): overlapping grid cylinders over all of
// epoch 2, eval mode, log-probabilities summed per dl0 point, argmax; then every raw epoch-2
// point takes the cluster of its dl0 voxel. Points that no grid cylinder covers are not silently
// labelled: they take the cluster of the nearest covered point and are flagged and counted.
// Memory stays bounded on large tiles: cylinders are visited in spatial order and each point's
// K sums are freed once its last covering cylinder is done (PredictionAccumulator).
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "data/cylinder_dataset.h"
#include "data/prediction_accumulator.h"
#include "nn/change_segmentation_model.h"

namespace dc3dcd {

// Per dl0 point of tile `tile` of `data`, from the grid cylinders of that tile alone: batches
// never mix tiles, so a tile gets the same prediction whatever else `data` holds (a directory of
// tiles in `run`, the tile alone in `predict`). `batchSize` 0 = the model's preset.
// `coreRaw2` (a cut tile's core: raw epoch-2 points of the tile): only the grid cylinders that
// hold a core point's voxel are run, so the core's predictions are those of every cylinder (but
// for the float rounding of other batches) and the buffer's are partial (to be dropped).
CloudPrediction predictTileDl0Clusters(ChangeSegmentationModel& model, const CylinderDataset& data, std::size_t tile,
                                       int batchSize = 0, Progress& progress = noProgress(),
                                       const std::vector<std::uint32_t>* coreRaw2 = nullptr);
// The same for every tile of `data`, in tile order.
std::vector<CloudPrediction> predictDl0Clusters(ChangeSegmentationModel& model, const CylinderDataset& data,
                                                int batchSize = 0, Progress& progress = noProgress());

struct RawPrediction {
  std::vector<std::int32_t> cluster;   // per raw epoch-2 point, always in [0, K)
  std::vector<float> margin;           // per raw point: its voxel's mean log-probability margin (NaN: uncovered)
  std::vector<float> confidence;       // per raw point: its voxel's CloudPrediction::confidence (NaN: uncovered)
  std::vector<std::uint8_t> covered;   // 1 when its voxel lay in a grid cylinder, 0 when filled from the nearest
  std::size_t uncoveredPoints = 0;     // raw points with covered = 0

  // The points at `indices` (a tile's core out of its buffered cloud).
  RawPrediction subset(const std::vector<std::uint32_t>& indices) const;
};

// Brings one tile's dl0 prediction to its raw epoch-2 points (the cloud the tile was built from).
// Throws Error when no dl0 point was covered at all.
RawPrediction toRawPoints(const CloudPrediction& dl0, const DatasetTile& tile, const PointCloud& rawEpoch2);

}  // namespace dc3dcd
