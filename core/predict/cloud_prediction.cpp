#include "predict/cloud_prediction.h"

#include <memory>
#include <string>

#include "common/error.h"
#include "predict/grid_pass.h"

namespace dc3dcd {

std::vector<CloudPrediction> predictDl0Clusters(ChangeSegmentationModel& model, const CylinderDataset& data,
                                                int batchSize, Progress& progress) {
  const int k = model.config().network.clusters;
  std::vector<std::unique_ptr<PredictionAccumulator>> acc(data.tileCount());
  SubProgress coverProgress(progress, 0.0, 0.05);
  for (std::size_t t = 0; t < data.tileCount(); ++t) {
    coverProgress.report(double(t) / double(data.tileCount()), "prediction: grid cover counts");
    acc[t] = std::make_unique<PredictionAccumulator>(data.tile(t).dl0Second.size(), k, data.gridCoverCounts(t));
  }
  GridPassOptions options;
  options.batchSize = batchSize > 0 ? batchSize : model.config().data.batchSize;
  options.logProbs = true;
  SubProgress passProgress(progress, 0.05, 1.0);
  // gridCylinders() is tile by tile and x-major inside a tile: the order that keeps the live
  // rows of each accumulator to a strip of the tile.
  runGridPass(model, data, identityOrder(data.gridCylinders().size()), options,
              [&](const NetworkBatch& batch, const ModelOutput& out) {
                const std::vector<std::int64_t>& offsets = batch.epoch2.levels[0].batchOffsets;
                for (int b = 0; b < batch.cylinders; ++b) {
                  const std::size_t begin = std::size_t(offsets[std::size_t(b)]);
                  const std::size_t n = std::size_t(offsets[std::size_t(b) + 1]) - begin;
                  acc[batch.tileOfCylinder[std::size_t(b)]]->add(batch.sourceIndex2.data() + begin, n,
                                                                  out.logProbs.data() + begin * std::size_t(k));
                }
              },
              passProgress);
  std::vector<CloudPrediction> out;
  for (auto& a : acc) out.push_back(a->finish());
  return out;
}

RawPrediction toRawPoints(const CloudPrediction& dl0, const DatasetTile& tile, const PointCloud& rawEpoch2) {
  if (tile.voxelOfRaw2.size() != rawEpoch2.size())
    throw Error("prediction: tile " + tile.name + " was built from " + std::to_string(tile.voxelOfRaw2.size()) +
                " epoch-2 points, the cloud given has " + std::to_string(rawEpoch2.size()));
  RawPrediction r;
  r.cluster = transferToRawPoints(dl0, tile.dl0Second.positions(), rawEpoch2.positions(), tile.voxelOfRaw2);
  r.margin.resize(r.cluster.size());
  r.covered.resize(r.cluster.size());
  for (std::size_t i = 0; i < r.cluster.size(); ++i) {
    if (r.cluster[i] < 0) throw Error("prediction: tile " + tile.name + ": no grid cylinder covered any point");
    const std::uint32_t v = tile.voxelOfRaw2[i];
    r.covered[i] = dl0.covered[v] > 0;
    r.margin[i] = dl0.margin[v];
    r.uncoveredPoints += !r.covered[i];
  }
  return r;
}

}  // namespace dc3dcd
