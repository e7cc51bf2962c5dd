// One pass of the network in eval mode over regular-grid cylinders (reference-method.md §1.4
// mode 2, §4.2, §1.9): the k-means pass and the pseudo-label pass of training and whole-cloud
// prediction all walk the grid this way. Batches are built ahead on worker threads (BatchQueue)
// and handed, in order, to a sink with the network's output; the same order gives the same
// result whatever the number of threads or their timing.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/progress.h"
#include "data/cylinder_dataset.h"
#include "nn/change_segmentation_model.h"

namespace dc3dcd {

struct GridPassOptions {
  int batchSize = 10;
  bool logProbs = true;  // false: features only (skips the n2 × K prototype output)
  int workers = 1;       // batch-building threads beside the network
};

using GridBatchSink = std::function<void(const NetworkBatch& batch, const ModelOutput& output)>;

// Runs batches of the grid cylinders listed in `order` (indices into data.gridCylinders()).
// Reports progress per batch and throws Cancelled between batches when asked.
void runGridPass(ChangeSegmentationModel& model, const CylinderDataset& data, const std::vector<std::size_t>& order,
                 const GridPassOptions& options, const GridBatchSink& sink, Progress& progress = noProgress());

// 0, 1, ..., n − 1.
std::vector<std::size_t> identityOrder(std::size_t n);

// The tile of every epoch-2 dl0 row of a batch (rows of cylinder b share tileOfCylinder[b]).
std::vector<std::uint32_t> tileOfRows(const NetworkBatch& batch);

}  // namespace dc3dcd
