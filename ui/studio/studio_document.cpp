#include "studio/studio_document.h"

namespace dc3dcd::ui {

void StudioDocument::mapClustersToEpoch1() {
  clusterOf1.clear();
  if (!clusters || !pair) return;
  const auto& under = pair->epoch2Under1;
  clusterOf1.resize(under.size());
  for (std::size_t i = 0; i < under.size(); ++i)
    clusterOf1[i] = under[i] >= 0 ? clusters->clusterOfPoint[std::size_t(under[i])] : -1;
}

}  // namespace dc3dcd::ui
