#include "predict/grid_pass.h"

#include <numeric>
#include <string>

#include "common/error.h"
#include "data/batch_queue.h"

namespace dc3dcd {

std::vector<std::size_t> identityOrder(std::size_t n) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  return order;
}

std::vector<std::uint32_t> tileOfRows(const NetworkBatch& batch) {
  const std::vector<std::int64_t>& offsets = batch.epoch2.levels.at(0).batchOffsets;
  std::vector<std::uint32_t> tile(std::size_t(offsets.back()));
  for (int b = 0; b < batch.cylinders; ++b)
    std::fill(tile.begin() + offsets[std::size_t(b)], tile.begin() + offsets[std::size_t(b) + 1],
              batch.tileOfCylinder[std::size_t(b)]);
  return tile;
}

void runGridPass(ChangeSegmentationModel& model, const CylinderDataset& data, const std::vector<std::size_t>& order,
                 const GridPassOptions& options, const GridBatchSink& sink, Progress& progress) {
  if (options.batchSize < 1) throw Error("grid pass: batch size must be >= 1");
  const std::uint64_t batches = CylinderDataset::batchCount(order.size(), options.batchSize);
  BatchQueueOptions queueOptions;
  queueOptions.workers = std::max(1, options.workers);
  BatchQueue queue([&](std::uint64_t i) { return data.gridBatch(order, i, options.batchSize); }, batches,
                   queueOptions);
  std::uint64_t done = 0;
  while (std::optional<NetworkBatch> batch = queue.next()) {
    progress.checkCancel();
    const ModelOutput out = model.forward(*batch, false, options.logProbs);
    sink(*batch, out);
    ++done;
    progress.report(double(done) / double(batches),
                    "cylinder batch " + std::to_string(done) + " / " + std::to_string(batches));
  }
}

}  // namespace dc3dcd
