#include "nn/change_segmentation_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "compute/compute_threads.h"
#include "nn/model_internal.h"
#include "nn/prototype_loss.h"

namespace dc3dcd {
namespace {

constexpr const char* kFormat = "dc3dcd-model";
constexpr int kFormatVersion = 1;
constexpr const char* kHeaderKey = "dc3dcd_header";

torch::Device torchDevice(ComputeDevice d) {
  if (d == ComputeDevice::Cpu) return torch::kCPU;
  if (!torch::cuda::is_available())
    throw Error("--device cuda: no CUDA device is available (this LibTorch has no CUDA support or no GPU "
                "was found); use --device cpu");
  return torch::Device(torch::kCUDA, 0);
}

std::vector<float> toVector(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
  std::vector<float> v(std::size_t(c.numel()));
  if (!v.empty()) std::memcpy(v.data(), c.data_ptr<float>(), v.size() * sizeof(float));
  return v;
}

// A 64-bit checksum of a tensor's bytes: Torch's archive reader does not verify its zip CRCs, so
// a corrupted (not truncated) file would otherwise load silently wrong weights.
std::string checksum(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().cpu().contiguous();
  const auto* bytes = static_cast<const unsigned char*>(c.data_ptr());
  const std::size_t n = std::size_t(c.numel()) * c.element_size();
  std::uint64_t h = 0x9E3779B97F4A7C15ull ^ n;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes + i, 8);
    h = (h ^ w) * 0xFF51AFD7ED558CCDull;
    h ^= h >> 32;
  }
  for (; i < n; ++i) h = (h ^ bytes[i]) * 0x100000001B3ull;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

std::unique_ptr<ChangeSegmentationModel::Impl> makeImpl(const ModelConfig& config, std::uint64_t seed,
                                                         ComputeDevice device) {
  useSingleThreadedBlas();  // see compute/compute_threads.h
  auto impl = std::make_unique<ChangeSegmentationModel::Impl>();
  impl->config = config;
  impl->seed = seed;
  impl->computeDevice = device;
  impl->device = torchDevice(device);
  impl->net = nn::makeBackbone(config, seed);
  impl->net->to(impl->device);
  impl->dropoutRng = Rng(deriveSeed(seed, 0xD50F));
  return impl;
}

}  // namespace

ComputeDevice parseComputeDevice(const std::string& word) {
  if (word == "cpu") return ComputeDevice::Cpu;
  if (word == "cuda") return ComputeDevice::Cuda;
  throw UsageError("--device: expected cpu or cuda, found '" + word + "'");
}

bool cudaAvailable() { return torch::cuda::is_available(); }

SgdSettings SgdSettings::from(const TrainingConfig& t) {
  SgdSettings s;
  s.learningRate = t.learningRate;
  s.momentum = t.momentum;
  s.weightDecay = t.weightDecay;
  s.gradClipValue = t.gradClipValue;
  s.l2Penalty = t.l2Penalty;
  return s;
}

nn::HeadOutput ChangeSegmentationModel::Impl::run(const nn::BatchTensors& batch, bool training, bool withLogProbs) {
  net->train(training);
  return net->forward(batch, training ? &dropoutRng : nullptr, withLogProbs);
}

ChangeSegmentationModel::ChangeSegmentationModel(const ModelConfig& config, std::uint64_t seed, ComputeDevice device)
    : impl_(makeImpl(config, seed, device)) {}
ChangeSegmentationModel::ChangeSegmentationModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ChangeSegmentationModel ChangeSegmentationModel::fromImpl(std::unique_ptr<Impl> impl) {
  return ChangeSegmentationModel(std::move(impl));
}
ChangeSegmentationModel::~ChangeSegmentationModel() = default;
ChangeSegmentationModel::ChangeSegmentationModel(ChangeSegmentationModel&&) noexcept = default;
ChangeSegmentationModel& ChangeSegmentationModel::operator=(ChangeSegmentationModel&&) noexcept = default;

const ModelConfig& ChangeSegmentationModel::config() const { return impl_->config; }
std::uint64_t ChangeSegmentationModel::seed() const { return impl_->seed; }
ComputeDevice ChangeSegmentationModel::device() const { return impl_->computeDevice; }

std::uint64_t ChangeSegmentationModel::stateChecksum() const {
  std::uint64_t h = 0xCBF29CE484222325ull;
  auto add = [&](const std::string& text) {
    for (unsigned char c : text) h = (h ^ c) * 0x100000001B3ull;
  };
  for (const auto& p : impl_->net->named_parameters(true)) add(checksum(p.value()));
  for (const auto& b : impl_->net->named_buffers(true)) add(checksum(b.value()));
  return h;
}

std::int64_t ChangeSegmentationModel::parameterCount() const {
  std::int64_t n = 0;
  for (const torch::Tensor& p : impl_->net->parameters()) n += p.numel();
  return n;
}

ModelOutput ChangeSegmentationModel::forward(const NetworkBatch& batch, bool training, bool withLogProbs) {
  torch::NoGradGuard noGrad;
  const nn::BatchTensors t = nn::toTensors(batch, impl_->config.network, impl_->device);
  const nn::HeadOutput out = impl_->run(t, training, withLogProbs);
  ModelOutput m;
  m.points = out.features.size(0);
  m.featureDim = int(out.features.size(1));
  m.clusters = impl_->config.network.clusters;
  m.features = toVector(out.features);
  if (withLogProbs) m.logProbs = toVector(out.logProbs);
  return m;
}

void ChangeSegmentationModel::setPrototypes(const float* centroids, int clusters, int dim) {
  const NetworkConfig& n = impl_->config.network;
  if (clusters != n.clusters || dim != n.headWidth)
    throw Error("setPrototypes: the model has " + std::to_string(n.clusters) + " prototypes of dimension " +
                std::to_string(n.headWidth) + ", got " + std::to_string(clusters) + " × " + std::to_string(dim));
  const torch::Tensor c = torch::from_blob(const_cast<float*>(centroids), {clusters, dim}, torch::kFloat);
  impl_->net->head->setPrototypes(c);
}

std::vector<float> ChangeSegmentationModel::prototypes() const {
  const torch::Tensor& p = impl_->net->head->prototypes;
  return p.defined() ? toVector(p) : std::vector<float>();
}

void ChangeSegmentationModel::addToClassifierBias(const std::vector<float>& delta) {
  if (impl_->config.network.head != HeadKind::Classifier) throw Error("classifier bias: the model has no classifier head");
  torch::nn::Linear& head = impl_->net->head->classifier;
  if (std::int64_t(delta.size()) != head->bias.size(0))
    throw Error("classifier bias: " + std::to_string(delta.size()) + " values for " + std::to_string(head->bias.size(0)) +
                " classes");
  torch::NoGradGuard noGrad;
  head->bias.add_(torch::from_blob(const_cast<float*>(delta.data()), {std::int64_t(delta.size())}, torch::kFloat)
                      .to(head->bias.device()));
}

ChangeSegmentationModel ChangeSegmentationModel::withClassifier(int classes, const std::string& classesJson,
                                                                const std::vector<float>& initialWeights) const {
  ModelConfig config = impl_->config;
  const int dim = config.network.headWidth;
  if (classes < 2) throw Error("classifier head: at least 2 classes expected, got " + std::to_string(classes));
  if (initialWeights.size() != std::size_t(classes) * std::size_t(dim))
    throw Error("classifier head: " + std::to_string(initialWeights.size()) + " initial weights for " +
                std::to_string(classes) + " classes × " + std::to_string(dim));
  config.network.head = HeadKind::Classifier;
  config.network.clusters = classes;
  // Kept as the model file will give it back (compact JSON), so that a saved model compares equal.
  const nlohmann::json schema = nlohmann::json::parse(classesJson, nullptr, false);
  if (!schema.is_object()) throw Error("classifier head: the classes are not a class schema (JSON object)");
  config.classes = schema.dump();
  auto impl = makeImpl(config, impl_->seed, impl_->computeDevice);
  torch::NoGradGuard noGrad;
  // Every tensor but the last layer's comes from this model (same names, same shapes).
  auto copyFrom = [](const torch::OrderedDict<std::string, torch::Tensor>& from,
                     torch::OrderedDict<std::string, torch::Tensor> to) {
    for (auto& t : to)
      if (const torch::Tensor* f = from.find(t.key()); f && f->sizes() == t.value().sizes()) t.value().copy_(*f);
  };
  copyFrom(impl_->net->named_parameters(true), impl->net->named_parameters(true));
  copyFrom(impl_->net->named_buffers(true), impl->net->named_buffers(true));
  torch::nn::Linear& head = impl->net->head->classifier;
  head->weight.copy_(torch::from_blob(const_cast<float*>(initialWeights.data()), {classes, dim}, torch::kFloat));
  head->bias.zero_();
  impl->dropoutRng = impl_->dropoutRng;
  return fromImpl(std::move(impl));
}

torch::optim::SGD& optimiserOf(ChangeSegmentationModel::Impl& m, double learningRate) {
  if (!m.optimiser)
    m.optimiser = std::make_unique<torch::optim::SGD>(m.net->parameters(), torch::optim::SGDOptions(learningRate));
  return *m.optimiser;
}

namespace {

bool isRunningStatistic(const std::string& name) {
  auto endsWith = [&](const char* tail) {
    const std::size_t n = std::strlen(tail);
    return name.size() >= n && name.compare(name.size() - n, n, tail) == 0;
  };
  return endsWith("running_mean") || endsWith("running_var");
}

// SgdSettings::ranks: one float buffer [Σ_r S_r·g_r | Σ_r BN running statistics | S_r, S_r·loss,
// S_r·nll, S_r·contrastive] summed over the ranks; g ← Σ S_r g_r / Σ S_r, statistics ← their mean.
void averageOverRanks(ChangeSegmentationModel::Impl& m, Collectives& ranks, double weight, TrainStepResult& result) {
  std::vector<torch::Tensor> grads, stats;
  for (torch::Tensor& p : m.net->parameters()) {
    if (!p.requires_grad()) continue;
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);  // the same layout on every rank
    grads.push_back(p.grad());
  }
  for (const auto& b : m.net->named_buffers(true))
    if (isRunningStatistic(b.key())) stats.push_back(b.value());
  std::vector<torch::Tensor> parts;
  for (const torch::Tensor& g : grads) parts.push_back(g.reshape(-1) * weight);
  for (const torch::Tensor& s : stats) parts.push_back(s.reshape(-1));
  parts.push_back(torch::tensor({weight, weight * result.loss, weight * result.nll, weight * result.contrastive},
                                torch::kDouble).to(m.device));
  for (torch::Tensor& t : parts) t = t.to(torch::kFloat);
  torch::Tensor flat = torch::cat(parts).to(torch::kCPU).contiguous();
  ranks.allreduceSum(flat.data_ptr<float>(), std::size_t(flat.numel()));
  const float* v = flat.data_ptr<float>();
  const std::int64_t tail = flat.numel() - 4;
  const double total = v[tail];
  if (!(total > 0)) throw Error("trainStep: every point of the whole batch has class weight 0 (the loss is undefined)");
  result.loss = v[tail + 1] / total;
  result.nll = v[tail + 2] / total;
  result.contrastive = v[tail + 3] / total;
  flat = flat.to(m.device);
  std::int64_t at = 0;
  torch::NoGradGuard noGrad;
  for (torch::Tensor& g : grads) {
    g.copy_((flat.slice(0, at, at + g.numel()) / total).view_as(g));
    at += g.numel();
  }
  for (torch::Tensor& s : stats) {
    s.copy_((flat.slice(0, at, at + s.numel()) / double(ranks.size())).view_as(s));
    at += s.numel();
  }
}

}  // namespace

TrainStepResult ChangeSegmentationModel::trainStep(const NetworkBatch& batch,
                                                   const std::vector<std::int32_t>& pseudoLabels,
                                                   const std::vector<float>& classWeights, const SgdSettings& sgd,
                                                   const std::vector<float>* similarity,
                                                   const std::vector<float>* pointWeights) {
  Impl& m = *impl_;
  const int k = m.config.network.clusters;
  const bool classifier = m.config.network.head == HeadKind::Classifier;
  const std::vector<std::int32_t>& labels = pseudoLabels.empty() ? batch.labels2 : pseudoLabels;
  const std::int64_t n2 = batch.epoch2.levels.empty() ? 0 : batch.epoch2.levels[0].size();
  if (std::int64_t(labels.size()) != n2)
    throw Error("trainStep: expected " + std::to_string(n2) + " pseudo-labels (one per epoch-2 point), got " +
                std::to_string(labels.size()));
  if (int(classWeights.size()) != k)
    throw Error("trainStep: expected " + std::to_string(k) + " class weights, got " + std::to_string(classWeights.size()));
  if (pointWeights && !classifier) throw Error("trainStep: point weights need a classifier head");
  if (pointWeights && std::int64_t(pointWeights->size()) != n2)
    throw Error("trainStep: expected " + std::to_string(n2) + " point weights, got " + std::to_string(pointWeights->size()));
  for (float w : classWeights)
    if (!(w >= 0) || !std::isfinite(w)) throw Error("trainStep: class weights must be finite and >= 0");
  // Per point: its target (a left-out point, label −1, any valid index) and its weight W_y · w_i.
  std::vector<std::int64_t> target(labels.size());
  std::vector<float> rowWeight(labels.size());
  double targetWeight = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const bool ignored = labels[i] == -1;  // no label: supervised, or outside a sampled clustering pass
    if (!ignored && (labels[i] < 0 || labels[i] >= k))
      throw Error("trainStep: pseudo-label " + std::to_string(labels[i]) + " of point " + std::to_string(i) +
                  " out of range [0, " + std::to_string(k - 1) + "]");
    target[i] = ignored ? 0 : labels[i];
    const float w = pointWeights ? (*pointWeights)[i] : 1.0f;
    if (!(w >= 0) || !std::isfinite(w)) throw Error("trainStep: point weights must be finite and >= 0");
    rowWeight[i] = ignored ? 0.0f : classWeights[std::size_t(target[i])] * w;
    targetWeight += rowWeight[i];
  }
  if (!(targetWeight > 0)) throw Error("trainStep: every point of the batch has class weight 0 (the loss is undefined)");

  for (auto& group : optimiserOf(m, sgd.learningRate).param_groups()) {
    auto& o = static_cast<torch::optim::SGDOptions&>(group.options());
    o.lr(sgd.learningRate).momentum(sgd.momentum).weight_decay(sgd.weightDecay).dampening(0).nesterov(false);
  }

  const nn::BatchTensors t = nn::toTensors(batch, m.config.network, m.device);
  const bool cpu = m.device.is_cpu();
  const nn::HeadOutput out = m.run(t, true, classifier || !cpu);
  const torch::Tensor y = torch::from_blob(target.data(), {std::int64_t(target.size())}, torch::kLong).to(m.device);
  const torch::Tensor w = torch::from_blob(const_cast<float*>(classWeights.data()), {k}, torch::kFloat).to(m.device);
  torch::Tensor nll;
  TrainStepResult result;
  if (classifier) {
    // A few classes: the n × C log-probabilities are small, Torch's autograd takes them whole.
    const torch::Tensor rw = torch::from_blob(rowWeight.data(), {n2}, torch::kFloat).to(m.device);
    nll = -(rw * out.logProbs.gather(1, y.unsqueeze(1)).squeeze(1)).sum() / rw.sum();
    const torch::Tensor labelled = rw > 0;
    result.labelled = labelled.sum().item<std::int64_t>();
    result.correct = (labelled & (out.logProbs.argmax(1) == y)).sum().item<std::int64_t>();
  } else {
    // Σ W_y (−log p_y) / Σ W_y (§4.7): tile by tile on CPU (nn/prototype_loss.h), Torch's
    // weighted nll_loss (mean reduction = the same formula) elsewhere.
    // Points without a label (−1, outside a sampled clustering pass) are left out of both.
    torch::Tensor features = out.features, logProbs = out.logProbs, targets = y;
    if (std::count(labels.begin(), labels.end(), -1) > 0) {
      std::vector<std::int64_t> kept;
      for (std::size_t i = 0; i < labels.size(); ++i)
        if (labels[i] != -1) kept.push_back(std::int64_t(i));
      const torch::Tensor rows = torch::tensor(kept, torch::kLong).to(m.device);
      features = features.index_select(0, rows);
      if (logProbs.defined()) logProbs = logProbs.index_select(0, rows);
      targets = targets.index_select(0, rows);
    }
    nll = cpu ? nn::prototypeWeightedNll(features, m.net->head->prototypes, targets, w) : torch::nll_loss(logProbs, targets, w);
  }
  torch::Tensor loss, contrastive;
  if (similarity) {
    if (std::int64_t(similarity->size()) != n2)
      throw Error("trainStep: expected " + std::to_string(n2) + " similarity values, got " + std::to_string(similarity->size()));
    const torch::Tensor ySim =
        torch::from_blob(const_cast<float*>(similarity->data()), {n2}, torch::kFloat).to(m.device);
    contrastive = (0.5 * ySim * out.features.pow(2).sum(1)).mean();
    loss = 0.5 * nll + 0.5 * contrastive;
  } else {
    torch::Tensor l2 = torch::zeros({}, out.features.options());
    for (const torch::Tensor& p : nn::l2PenaltyParameters(*m.net)) l2 = l2 + p.pow(2).sum();
    loss = nll + sgd.l2Penalty * l2;
  }
  m.optimiser->zero_grad();
  loss.backward();
  result.loss = loss.item<double>();
  result.nll = nll.item<double>();
  result.contrastive = similarity ? contrastive.item<double>() : 0.0;
  if (sgd.ranks && sgd.ranks->size() > 1) averageOverRanks(m, *sgd.ranks, targetWeight, result);
  torch::nn::utils::clip_grad_value_(m.net->parameters(), sgd.gradClipValue);
  m.optimiser->step();
  return result;
}

// ---------------------------------------------------------------------------------------------
// One file: a Torch archive holding a JSON header (format, version, seed, preset) as a uint8
// tensor, then every parameter ("param/<name>") and buffer ("buffer/<name>": BN statistics,
// kernel points, prototypes).

void writeModelArchive(const ChangeSegmentationModel& model, torch::serialize::OutputArchive& archive) {
  const ChangeSegmentationModel::Impl& m = const_cast<ChangeSegmentationModel&>(model).impl();
  nlohmann::json header{{"format", kFormat}, {"version", kFormatVersion}, {"seed", m.seed},
                        {"config", nlohmann::json::parse(m.config.toJson())}};
  nlohmann::json sums = nlohmann::json::object();
  for (const auto& p : m.net->named_parameters(true)) sums["param/" + p.key()] = checksum(p.value());
  for (const auto& b : m.net->named_buffers(true)) sums["buffer/" + b.key()] = checksum(b.value());
  header["checksums"] = sums;
  const std::string text = header.dump();
  archive.write(kHeaderKey, torch::from_blob(const_cast<char*>(text.data()), {std::int64_t(text.size())}, torch::kUInt8).clone());
  for (const auto& p : m.net->named_parameters(true)) archive.write("param/" + p.key(), p.value().detach().cpu());
  for (const auto& b : m.net->named_buffers(true)) archive.write("buffer/" + b.key(), b.value().cpu(), true);
}

void ChangeSegmentationModel::save(const std::string& path) const {
  torch::serialize::OutputArchive archive;
  writeModelArchive(*this, archive);
  AtomicFile file(path);
  archive.save_to(file.stream());
  file.commit();
}

ChangeSegmentationModel ChangeSegmentationModel::load(const std::string& path, ComputeDevice device,
                                                      const ModelConfig* expected) {
  if (!std::filesystem::exists(path)) throwFileError(path, "no such model file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, torch::kCPU);
  } catch (const std::exception& e) {
    std::string why = e.what();
    why = why.substr(0, why.find('\n'));
    throwFileError(path, "not a dc3dcd model, or the file is truncated/corrupt (" + why + ")");
  }
  return readModelArchive(archive, path, device, expected);
}

ChangeSegmentationModel readModelArchive(torch::serialize::InputArchive& archive, const std::string& path,
                                         ComputeDevice device, const ModelConfig* expected) {
  torch::Tensor headerTensor;
  if (!archive.try_read(kHeaderKey, headerTensor) || headerTensor.scalar_type() != torch::kUInt8)
    throwFileError(path, "not a dc3dcd model (no dc3dcd header)");
  headerTensor = headerTensor.contiguous();
  const std::string text(reinterpret_cast<const char*>(headerTensor.data_ptr<std::uint8_t>()), std::size_t(headerTensor.numel()));
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    throwFileError(path, "corrupt model header (invalid JSON)");
  }
  if (!header.is_object() || header.value("format", std::string()) != kFormat)
    throwFileError(path, "not a dc3dcd model (header format is not '" + std::string(kFormat) + "')");
  if (header.value("version", 0) != kFormatVersion)
    throwFileError(path, "model format version " + std::to_string(header.value("version", 0)) +
                             " is not supported (expected " + std::to_string(kFormatVersion) + ")");
  if (!header.contains("config") || !header.contains("seed") || !header["seed"].is_number_unsigned() ||
      !header.contains("checksums") || !header["checksums"].is_object())
    throwFileError(path, "corrupt model header (missing config, seed or checksums)");
  const ModelConfig config = ModelConfig::fromJson(header["config"].dump(), path + " (embedded preset)");
  if (expected) {
    const std::string diff = expected->firstArchitectureDifference(config);
    if (!diff.empty())
      throwFileError(path, "the model was built with preset '" + config.name + "', which differs from the requested '" +
                               expected->name + "' in " + diff);
  }
  ChangeSegmentationModel model = ChangeSegmentationModel::fromImpl(
      makeImpl(config, header["seed"].get<std::uint64_t>(), ComputeDevice::Cpu));
  torch::NoGradGuard noGrad;
  auto restore = [&](const std::string& key, torch::Tensor& target, bool isBuffer) {
    torch::Tensor stored;
    if (!archive.try_read(key, stored, isBuffer)) throwFileError(path, "missing tensor '" + key + "'");
    if (stored.sizes() != target.sizes() || stored.scalar_type() != target.scalar_type())
      throwFileError(path, "tensor '" + key + "' has the wrong shape or type");
    if (header["checksums"].value(key, std::string()) != checksum(stored))
      throwFileError(path, "corrupt model: checksum mismatch in tensor '" + key + "'");
    target.copy_(stored);
  };
  for (auto& p : model.impl().net->named_parameters(true)) restore("param/" + p.key(), p.value(), false);
  for (auto& b : model.impl().net->named_buffers(true)) restore("buffer/" + b.key(), b.value(), true);
  model.impl().computeDevice = device;
  model.impl().device = torchDevice(device);
  model.impl().net->to(model.impl().device);
  return model;
}

}  // namespace dc3dcd
