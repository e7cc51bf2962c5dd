// INTERNAL (Torch-typed). NetworkBatch (plain arrays, core/data/network_batch.h) as tensors on
// the model's device, after checking every index table against the level it points to: a bad
// batch is an Error naming the epoch, level and table, never an out-of-bounds read.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "data/network_batch.h"
#include "nn/model_config.h"

namespace dc3dcd::nn {

struct LevelTensors {
  torch::Tensor points;      // [n, 3] float
  torch::Tensor neighbours;  // [n, H] int64 into this level (n = shadow)
  torch::Tensor pooling;     // [n, H'] int64 into the previous level; undefined at level 0
  torch::Tensor upsampling;  // [n_previous] int64 into this level; undefined at level 0
};

struct EpochTensors {
  std::vector<LevelTensors> levels;
  torch::Tensor features;    // [n_0, channels] float
};

struct BatchTensors {
  EpochTensors epoch1, epoch2;
  std::vector<torch::Tensor> crossNearest;  // per level, [n2_l] int64 into epoch-1 level l
};

// CPU tensors view the batch's arrays (no copy): the batch must outlive them. Other devices copy.
BatchTensors toTensors(const NetworkBatch& batch, const NetworkConfig& config, const torch::Device& device);

}  // namespace dc3dcd::nn
