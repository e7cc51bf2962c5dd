#include "nn/dsm_networks.h"

#include <torch/torch.h>

#include <cmath>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dc3dcd {

namespace {

constexpr const char* kFormat = "dc3dcd-dsm-network";
constexpr int kFormatVersion = 1;
constexpr const char* kHeaderKey = "dc3dcd_dsm_header";
constexpr double kDropout = 0.2;

// conv 3×3 (padding 1) → BN → ReLU → dropout, as every layer of Daudt et al. but the last.
struct ConvUnitImpl : torch::nn::Module {
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
  torch::nn::Dropout2d drop{nullptr};
  ConvUnitImpl(int in, int out) {
    conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).padding(1)));
    bn = register_module("bn", torch::nn::BatchNorm2d(out));
    drop = register_module("drop", torch::nn::Dropout2d(kDropout));
  }
  torch::Tensor forward(const torch::Tensor& x) { return drop(torch::relu(bn(conv(x)))); }
};
TORCH_MODULE(ConvUnit);

torch::nn::Sequential units(std::vector<int> widths) {
  torch::nn::Sequential s;
  for (std::size_t i = 1; i < widths.size(); ++i) s->push_back(ConvUnit(widths[i - 1], widths[i]));
  return s;
}

torch::nn::ConvTranspose2d upconv(int w) {
  return torch::nn::ConvTranspose2d(torch::nn::ConvTranspose2dOptions(w, w, 3).stride(2).padding(1).output_padding(1));
}

// The encoder: four levels, the skip features before each pooling.
struct EncoderImpl : torch::nn::Module {
  torch::nn::Sequential l1{nullptr}, l2{nullptr}, l3{nullptr}, l4{nullptr};
  explicit EncoderImpl(int in) {
    l1 = register_module("l1", units({in, 16, 16}));
    l2 = register_module("l2", units({16, 32, 32}));
    l3 = register_module("l3", units({32, 64, 64, 64}));
    l4 = register_module("l4", units({64, 128, 128, 128}));
  }
  std::vector<torch::Tensor> forward(torch::Tensor x) {
    std::vector<torch::Tensor> skips;
    for (auto* l : {&l1, &l2, &l3, &l4}) {
      x = (*l)->forward(x);
      skips.push_back(x);
      x = torch::max_pool2d(x, 2);
    }
    skips.push_back(x);  // the bottleneck
    return skips;
  }
};
TORCH_MODULE(Encoder);

struct DecoderImpl : torch::nn::Module {
  torch::nn::ConvTranspose2d u4{nullptr}, u3{nullptr}, u2{nullptr}, u1{nullptr};
  torch::nn::Sequential d4{nullptr}, d3{nullptr}, d2{nullptr}, d1{nullptr};
  torch::nn::Conv2d last{nullptr};
  // `branches`: how many encoders' skips each level concatenates (1: FC-EF, 2: FC-Siam-conc).
  DecoderImpl(int branches, int classes) {
    u4 = register_module("u4", upconv(128));
    d4 = register_module("d4", units({128 * (1 + branches), 128, 128, 64}));
    u3 = register_module("u3", upconv(64));
    d3 = register_module("d3", units({64 * (1 + branches), 64, 64, 32}));
    u2 = register_module("u2", upconv(32));
    d2 = register_module("d2", units({32 * (1 + branches), 32, 16}));
    u1 = register_module("u1", upconv(16));
    d1 = register_module("d1", units({16 * (1 + branches), 16}));
    last = register_module("last", torch::nn::Conv2d(torch::nn::Conv2dOptions(16, classes, 3).padding(1)));
  }
  torch::Tensor forward(const std::vector<std::vector<torch::Tensor>>& enc) {
    torch::Tensor x = enc[0][4];
    const std::pair<torch::nn::ConvTranspose2d*, torch::nn::Sequential*> levels[4] = {{&u4, &d4}, {&u3, &d3}, {&u2, &d2}, {&u1, &d1}};
    for (int l = 0; l < 4; ++l) {
      std::vector<torch::Tensor> cat{(*levels[l].first)->forward(x)};
      for (const auto& e : enc) cat.push_back(e[std::size_t(3 - l)]);
      x = (*levels[l].second)->forward(torch::cat(cat, 1));
    }
    return torch::log_softmax(last(x), 1);
  }
};
TORCH_MODULE(Decoder);

struct NetImpl : torch::nn::Module {
  DsmArchitecture arch;
  Encoder encoder{nullptr};
  Decoder decoder{nullptr};
  NetImpl(DsmArchitecture a, int classes) : arch(a) {
    encoder = register_module("encoder", Encoder(a == DsmArchitecture::Siamese ? 1 : 2));
    decoder = register_module("decoder", Decoder(a == DsmArchitecture::Siamese ? 2 : 1, classes));
  }
  // x1, x2: n × 1 × H × W, H and W multiples of 16.
  torch::Tensor forward(const torch::Tensor& x1, const torch::Tensor& x2) {
    if (arch == DsmArchitecture::EarlyFusion) return decoder(std::vector<std::vector<torch::Tensor>>{encoder(torch::cat({x1, x2}, 1))});
    return decoder(std::vector<std::vector<torch::Tensor>>{encoder(x1), encoder(x2)});
  }
};
TORCH_MODULE(Net);

// n × 1 × H' × W' with H', W' the next multiples of 16, edge-padded.
torch::Tensor inputTensor(const std::vector<float>& v, const DsmBatch& b) {
  torch::Tensor t = torch::from_blob(const_cast<float*>(v.data()), {b.n, 1, b.rows, b.cols}, torch::kFloat32).clone();
  const int padRows = (16 - b.rows % 16) % 16, padCols = (16 - b.cols % 16) % 16;
  if (padRows || padCols)
    t = torch::nn::functional::pad(t, torch::nn::functional::PadFuncOptions({0, padCols, 0, padRows}).mode(torch::kReplicate));
  return t;
}

void checkBatch(const DsmBatch& b, bool withLabels) {
  const std::size_t n = std::size_t(b.n) * std::size_t(b.rows) * std::size_t(b.cols);
  if (b.n < 1 || b.rows < 1 || b.cols < 1 || b.epoch1.size() != n || b.epoch2.size() != n || (withLabels && b.label.size() != n))
    throw Error("DSM network: a batch of " + std::to_string(b.n) + " × " + std::to_string(b.rows) + " × " +
                std::to_string(b.cols) + " with " + std::to_string(b.epoch1.size()) + " values");
}

}  // namespace

struct DsmChangeNetwork::Impl {
  int classes;
  Net net;
  std::unique_ptr<torch::optim::Adam> adam;
  Impl(DsmArchitecture a, int c) : classes(c), net(a, c) {}
};

DsmArchitecture parseDsmArchitecture(const std::string& word) {
  if (word == "dsm-siamese") return DsmArchitecture::Siamese;
  if (word == "dsm-fc-ef") return DsmArchitecture::EarlyFusion;
  throw UsageError("unknown DSM network '" + word + "' (dsm-siamese or dsm-fc-ef)");
}

std::string dsmArchitectureName(DsmArchitecture a) { return a == DsmArchitecture::Siamese ? "dsm-siamese" : "dsm-fc-ef"; }

DsmChangeNetwork::DsmChangeNetwork(DsmArchitecture architecture, int classes, std::uint64_t seed) {
  if (classes < 2) throw Error("DSM network: at least 2 classes (got " + std::to_string(classes) + ")");
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(architecture, classes);
}
DsmChangeNetwork::~DsmChangeNetwork() = default;
DsmChangeNetwork::DsmChangeNetwork(DsmChangeNetwork&&) noexcept = default;
DsmChangeNetwork& DsmChangeNetwork::operator=(DsmChangeNetwork&&) noexcept = default;

DsmArchitecture DsmChangeNetwork::architecture() const { return impl_->net->arch; }
int DsmChangeNetwork::classes() const { return impl_->classes; }
std::int64_t DsmChangeNetwork::parameterCount() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

double DsmChangeNetwork::trainStep(const DsmBatch& b, const std::vector<float>& classWeights, double learningRate) {
  checkBatch(b, true);
  if (int(classWeights.size()) != impl_->classes) throw Error("DSM network: class weights for another class count");
  const torch::Tensor label = torch::from_blob(const_cast<std::int64_t*>(b.label.data()), {b.n, b.rows, b.cols}, torch::kInt64);
  if (!(label >= 0).any().item<bool>()) return std::nan("");
  if (!impl_->adam) impl_->adam = std::make_unique<torch::optim::Adam>(impl_->net->parameters(), torch::optim::AdamOptions(learningRate));
  for (auto& g : impl_->adam->param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(learningRate);
  impl_->net->train();
  const torch::Tensor out = impl_->net->forward(inputTensor(b.epoch1, b), inputTensor(b.epoch2, b))
                                .index({torch::indexing::Slice(), torch::indexing::Slice(), torch::indexing::Slice(0, b.rows),
                                        torch::indexing::Slice(0, b.cols)});
  const torch::Tensor w = torch::from_blob(const_cast<float*>(classWeights.data()), {impl_->classes}, torch::kFloat32).clone();
  const torch::Tensor loss =
      torch::nn::functional::nll_loss(out, label, torch::nn::functional::NLLLossFuncOptions().weight(w).ignore_index(-1));
  impl_->adam->zero_grad();
  loss.backward();
  impl_->adam->step();
  return loss.item<double>();
}

void DsmChangeNetwork::predict(const DsmBatch& b, std::vector<std::int32_t>& cls, std::vector<float>& probability) {
  checkBatch(b, false);
  torch::NoGradGuard noGrad;
  impl_->net->eval();
  const torch::Tensor out = impl_->net->forward(inputTensor(b.epoch1, b), inputTensor(b.epoch2, b))
                                .index({torch::indexing::Slice(), torch::indexing::Slice(), torch::indexing::Slice(0, b.rows),
                                        torch::indexing::Slice(0, b.cols)});
  const auto [logp, arg] = out.max(1);
  const torch::Tensor a = arg.to(torch::kInt32).contiguous(), p = logp.exp().contiguous();
  cls.assign(a.data_ptr<std::int32_t>(), a.data_ptr<std::int32_t>() + a.numel());
  probability.assign(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
}

void DsmChangeNetwork::save(const std::string& path, const nlohmann::json& header) const {
  nlohmann::json h = header;
  h["format"] = kFormat;
  h["version"] = kFormatVersion;
  h["architecture"] = dsmArchitectureName(architecture());
  h["classes"] = impl_->classes;
  const std::string text = h.dump();
  torch::serialize::OutputArchive archive;
  archive.write(kHeaderKey, torch::from_blob(const_cast<char*>(text.data()), {std::int64_t(text.size())}, torch::kUInt8).clone());
  for (const auto& p : impl_->net->named_parameters(true)) archive.write("param/" + p.key(), p.value().detach());
  for (const auto& q : impl_->net->named_buffers(true)) archive.write("buffer/" + q.key(), q.value(), true);
  AtomicFile file(path);
  archive.save_to(file.stream());
  file.commit();
}

namespace {

bool readHeader(const std::string& path, torch::serialize::InputArchive& archive, nlohmann::json& header) {
  try {
    archive.load_from(path, torch::kCPU);
  } catch (const std::exception&) {
    return false;
  }
  torch::Tensor t;
  if (!archive.try_read(kHeaderKey, t) || t.scalar_type() != torch::kUInt8) return false;
  t = t.contiguous();
  header = nlohmann::json::parse(std::string(reinterpret_cast<const char*>(t.data_ptr<std::uint8_t>()), std::size_t(t.numel())),
                                 nullptr, false);
  return header.is_object() && header.value("format", std::string()) == kFormat;
}

}  // namespace

bool DsmChangeNetwork::isDsmNetworkFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) return false;
  torch::serialize::InputArchive archive;
  nlohmann::json header;
  return readHeader(path, archive, header);
}

DsmChangeNetwork DsmChangeNetwork::load(const std::string& path, nlohmann::json* header) {
  torch::serialize::InputArchive archive;
  nlohmann::json h;
  if (!readHeader(path, archive, h)) throw Error(path + ": not a DSM network of dc3dcd (or truncated)");
  if (h.value("version", 0) != kFormatVersion || !h.contains("classes") || !h.contains("architecture"))
    throw Error(path + ": DSM network format version " + std::to_string(h.value("version", 0)) + " is not supported");
  DsmChangeNetwork n(parseDsmArchitecture(h["architecture"].get<std::string>()), h["classes"].get<int>(), 0);
  torch::NoGradGuard noGrad;
  const auto restore = [&](const std::string& key, torch::Tensor target, bool buffer) {
    torch::Tensor stored;
    if (!archive.try_read(key, stored, buffer) || !stored.sizes().equals(target.sizes()))
      throw Error(path + ": missing or misshapen tensor '" + key + "'");
    target.copy_(stored);
  };
  for (auto& p : n.impl_->net->named_parameters(true)) restore("param/" + p.key(), p.value(), false);
  for (auto& q : n.impl_->net->named_buffers(true)) restore("buffer/" + q.key(), q.value(), true);
  if (header) *header = h;
  return n;
}

}  // namespace dc3dcd
