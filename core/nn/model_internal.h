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

// The model as entries of a Torch archive (what save()/load() put in a file of its own), so a
// training checkpoint can hold the model beside the optimiser state in one atomic file.
// `path` names the file in errors.
void writeModelArchive(const ChangeSegmentationModel& model, torch::serialize::OutputArchive& archive);
ChangeSegmentationModel readModelArchive(torch::serialize::InputArchive& archive, const std::string& path,
                                         ComputeDevice device = ComputeDevice::Cpu,
                                         const ModelConfig* expected = nullptr);

// The SGD optimiser of trainStep(), created on first use (a checkpoint restores its momentum
// buffers into it before the first step of a resumed run).
torch::optim::SGD& optimiserOf(ChangeSegmentationModel::Impl& m, double learningRate);

}  // namespace dc3dcd
