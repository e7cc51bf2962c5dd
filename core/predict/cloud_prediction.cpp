#include "predict/cloud_prediction.h"

#include <memory>
#include <string>

#include "common/error.h"
#include "predict/grid_pass.h"

namespace dc3dcd {

CloudPrediction predictTileDl0Clusters(ChangeSegmentationModel& model, const CylinderDataset& data, std::size_t tile,
                                       int batchSize, Progress& progress, const std::vector<std::uint32_t>* coreRaw2) {
  const int k = model.config().network.clusters;
  progress.report(0.0, data.tile(tile).name + ": grid cover counts");
  // gridCylinders() is tile by tile and x-major inside a tile: the order that keeps the live
  // rows of the accumulator to a strip of the tile.
  std::vector<std::size_t> order;
  std::vector<char> core;  // per dl0 point: in the core (a raw core point's voxel)
  if (coreRaw2 && !coreRaw2->empty()) {
    const std::vector<std::uint32_t>& voxelOf = data.tile(tile).voxelOfRaw2;
    core.assign(data.tile(tile).dl0Second.size(), 0);
    for (const std::uint32_t i : *coreRaw2) core.at(voxelOf.at(i)) = 1;
  }
  PredictionAccumulator acc(data.tile(tile).dl0Second.size(), k, data.gridCoverCounts(tile, core, order));
  GridPassOptions options;
  options.batchSize = batchSize > 0 ? batchSize : model.config().data.batchSize;
  options.logProbs = true;
  SubProgress passProgress(progress, 0.05, 1.0);
  runGridPass(model, data, order, options,
              [&](const NetworkBatch& batch, const ModelOutput& out) {
                const std::vector<std::int64_t>& offsets = batch.epoch2.levels[0].batchOffsets;
                for (int b = 0; b < batch.cylinders; ++b) {
                  const std::size_t begin = std::size_t(offsets[std::size_t(b)]);
                  const std::size_t n = std::size_t(offsets[std::size_t(b) + 1]) - begin;
                  acc.add(batch.sourceIndex2.data() + begin, n, out.logProbs.data() + begin * std::size_t(k));
                }
              },
              passProgress);
  return acc.finish();
}

std::vector<CloudPrediction> predictDl0Clusters(ChangeSegmentationModel& model, const CylinderDataset& data,
                                                int batchSize, Progress& progress) {
  std::vector<CloudPrediction> out;
  const double n = double(data.tileCount());
  for (std::size_t t = 0; t < data.tileCount(); ++t) {
    SubProgress step(progress, double(t) / n, double(t + 1) / n);
    out.push_back(predictTileDl0Clusters(model, data, t, batchSize, step));
  }
  return out;
}

RawPrediction toRawPoints(const CloudPrediction& dl0, const DatasetTile& tile, const PointCloud& rawEpoch2) {
  if (tile.voxelOfRaw2.size() != rawEpoch2.size())
    throw Error("prediction: tile " + tile.name + " was built from " + std::to_string(tile.voxelOfRaw2.size()) +
                " epoch-2 points, the cloud given has " + std::to_string(rawEpoch2.size()));
  RawPrediction r;
  r.cluster = transferToRawPoints(dl0, tile.dl0Second.positions(), rawEpoch2.positions(), tile.voxelOfRaw2);
  r.margin.resize(r.cluster.size());
  r.confidence.resize(r.cluster.size());
  r.covered.resize(r.cluster.size());
  for (std::size_t i = 0; i < r.cluster.size(); ++i) {
    if (r.cluster[i] < 0) throw Error("prediction: tile " + tile.name + ": no grid cylinder covered any point");
    const std::uint32_t v = tile.voxelOfRaw2[i];
    r.covered[i] = dl0.covered[v] > 0;
    r.margin[i] = dl0.margin[v];
    r.confidence[i] = dl0.confidence[v];
    r.uncoveredPoints += !r.covered[i];
  }
  return r;
}

RawPrediction RawPrediction::subset(const std::vector<std::uint32_t>& indices) const {
  RawPrediction r;
  for (const std::uint32_t i : indices) {
    r.cluster.push_back(cluster.at(i));
    r.margin.push_back(margin.at(i));
    r.confidence.push_back(confidence.at(i));
    r.covered.push_back(covered.at(i));
    r.uncoveredPoints += !covered[i];
  }
  return r;
}

}  // namespace dc3dcd
