// One switch for the engine's thread count (`--threads`): OpenMP loops (geometry, features,
// baselines) and LibTorch's intra-op pool (k-means GEMMs, the network) both follow it.
#pragma once

namespace dc3dcd {

// n > 0: use n threads; n = 0: leave the defaults (all cores).
void setComputeThreads(int n);
int computeThreads();

}  // namespace dc3dcd
