// INTERNAL (Torch-typed; core/nn, core/train, core/predict only): what sits behind
// ChangeSegmentationModel's pimpl, for code that needs the tensors themselves (e.g. a trainer
// that wants the features without copying them out, or checkpointing the optimiser).
#pragma once

#include <torch/torch.h>

#include <memory>

#include "nn/change_segmentation_model.h"
#include "nn/network.h"

namespace dc3dcd {

struct ChangeSegmentationModel::Impl {
  ModelConfig config;
  std::uint64_t seed = 0;
  ComputeDevice computeDevice = ComputeDevice::Cpu;
  torch::Device device{torch::kCPU};
  std::shared_ptr<nn::BackboneImpl> net;
  std::unique_ptr<torch::optim::SGD> optimiser;  // created by the first trainStep
  Rng dropoutRng;

  // Forward on tensors (gradients as the caller's mode allows).
  nn::HeadOutput run(const nn::BatchTensors& batch, bool training, bool withLogProbs = true);
};

}  // namespace dc3dcd
