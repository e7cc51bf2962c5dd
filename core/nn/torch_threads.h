// LibTorch's intra-op pool under the engine's thread policy (compute/compute_threads.h): the
// Torch-free side cannot call at::set_num_threads, so the network side registers it.
#pragma once

namespace dc3dcd {

// Makes LibTorch's pool follow setComputeThreads (now, when it was called already, and on every
// later call). Idempotent; the network module and the studio call it when they start.
void followComputeThreads();

}  // namespace dc3dcd
