#include "review/pair_change_view.h"

#include <cmath>
#include <future>

#include "geometry/kd_tree.h"  // kNoNeighbour
#include "geometry/planar_grid.h"

namespace dc3dcd {

PairChangeView pairChangeView(const EpochPair& pair, const PairChangeViewOptions& o, Progress& progress) {
  const PointCloud& e1 = pair.epoch1();
  const PointCloud& e2 = pair.epoch2();
  PairChangeView out;
  // One planar grid per epoch, built side by side (a counting sort each; no k-d tree).
  progress.report(0.0, "planar grids of both epochs");
  auto grid2Built = std::async(std::launch::async, [&e2] { return PlanarGrid(e2.positions(), e2.size()); });
  const PlanarGrid grid1(e1.positions(), e1.size());
  const PlanarGrid grid2 = grid2Built.get();
  progress.checkCancel();
  progress.report(0.3, "height change: the epoch-1 point below each epoch-2 point");
  std::vector<float> planarSq;
  out.change2 = pointChangeOf(pair, grid1, {}, &planarSq);
  out.heightChange2 = out.change2.heightChange;
  const float r2 = o.heightChangeRadius * o.heightChangeRadius, under2 = o.underRadius * o.underRadius;
  for (std::size_t i = 0; i < e2.size(); ++i)
    if (!(planarSq[i] <= r2)) out.heightChange2[i] = std::nanf("");
  progress.checkCancel();
  progress.report(0.65, "height change: the epoch-2 point above each epoch-1 point");
  const float* p1 = e1.positions();
  const float* p2 = e2.positions();
  std::vector<float> sq;
  const std::vector<std::uint32_t> nn = grid2.nearestInPlanBatch(p1, e1.size(), o.heightChangeRadius, &sq);
  out.heightChange1.resize(e1.size());
  out.epoch2Under1.resize(e1.size());
  for (std::size_t i = 0; i < e1.size(); ++i) {
    const bool ok = nn[i] != kNoNeighbour;
    out.heightChange1[i] = ok ? p2[3 * std::size_t(nn[i]) + 2] - p1[3 * i + 2] : std::nanf("");
    out.epoch2Under1[i] = ok && sq[i] <= under2 ? std::int32_t(nn[i]) : -1;
  }
  progress.report(1.0, "height change");
  return out;
}

}  // namespace dc3dcd
