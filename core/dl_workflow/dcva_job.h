// Deep change vector analysis (DCVA, Saha, Bovolo & Bruzzone 2019) on the features of a trained
// DC3DCD network, the seed paper's unsupervised binary baseline family (its SSL-DCVA and
// SSST-DCVA, de Gélis et al. 2023, are not reproduced: their self-supervised and H3D-trained
// feature extractors are not ours). DCVA compares per-pixel deep features of the two dates and
// splits the change-vector magnitude with Otsu. Our networks see a pair, not one epoch, and give
// features on the epoch-2 points only, so the "feature of epoch 1" of an epoch-2 point is the
// network's feature of that point when epoch 1 is replaced by epoch 2 itself (the pair (E2, E2):
// nothing changed), and the change vector is
//     v_i = F(E1, E2)_i − F(E2, E2)_i,
// both the mean head feature of dl0 point i over the grid cylinders that cover it; a raw point
// takes its voxel's ‖v‖. Changed = ‖v‖ above the Otsu threshold (baselines/otsu.h) of the covered
// points' magnitudes — unless every magnitude is float rounding (≤ 1e-4 of the mean feature
// norm: the epochs are the same), when nothing changed.
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "nn/change_segmentation_model.h"

namespace dc3dcd {

struct DcvaResult {
  std::vector<float> magnitude;        // ‖v‖ per raw epoch-2 point, NaN where not covered in both passes
  std::vector<std::uint8_t> changed;   // 1 above the threshold (0 where NaN)
  double threshold = 0;
  std::size_t uncoveredPoints = 0;
  double seconds = 0;
};

DcvaResult runDcva(ChangeSegmentationModel& model, const EpochPair& pair, Progress& progress = noProgress());

}  // namespace dc3dcd
