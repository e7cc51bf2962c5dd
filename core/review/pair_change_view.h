// What a review draws of a pair beyond the clouds, per point of both epochs (the studio's
// height-change colours and its epoch-1 highlight), computed once when a pair opens:
//   - epoch 2: z minus the z of the planar-nearest epoch-1 point, NaN when that point is farther
//     than `heightChangeRadius` in plan (no epoch 1 there: nothing to compare);
//   - epoch 1: z of the planar-nearest epoch-2 point minus z (the same radius);
//   - epoch 1: the planar-nearest epoch-2 point within `underRadius` (-1: none), so that the epoch-1
//     view lights what lay where the current cluster is (a demolished roof above its ground);
//   - epoch 2's PointChange (what the cluster statistics sum: a new clustering only regroups it).
// Qt-free; tests/review/test_pair_change_view.cpp.
#pragma once

#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "review/cluster_statistics.h"

namespace dc3dcd {

struct PairChangeViewOptions {
  // 2 m: about twice the pulse spacing of a sparse survey (1 pulse / m²); beyond it the
  // planar-nearest point lies on another surface and its height says nothing about this one.
  float heightChangeRadius = 2.0f;
  // 1.5 m: within one or two pulse spacings, the same spot seen from the other epoch.
  float underRadius = 1.5f;
};

struct PairChangeView {
  PointChange change2;
  std::vector<float> heightChange2, heightChange1;
  std::vector<std::int32_t> epoch2Under1;
};

PairChangeView pairChangeView(const EpochPair& pair, const PairChangeViewOptions& options = {},
                              Progress& progress = noProgress());

}  // namespace dc3dcd
