// The trainer's checkpoint: one Torch archive, written atomically after every epoch, holding
// everything the next epoch depends on — the model (weights, BN statistics, kernel points,
// prototypes), the SGD momentum buffers, the dropout generator's state, the epoch counter, the
// last pseudo-labels (for the NMI of the next epoch) and the log so far. Every other random
// stream of the run is derived from (seed, epoch), so nothing else needs saving for a resumed
// run to repeat the uninterrupted one exactly.
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "compute/compute_threads.h"
#include "nn/model_internal.h"
#include "train/deep_cluster_trainer.h"

namespace dc3dcd {

namespace {

constexpr const char* kCheckpointFormat = "dc3dcd-checkpoint";
constexpr int kCheckpointVersion = 1;

torch::Tensor textTensor(const std::string& text) {
  return torch::from_blob(const_cast<char*>(text.data()), {std::int64_t(text.size())}, torch::kUInt8).clone();
}

std::string tensorText(torch::Tensor t) {
  t = t.contiguous();
  return std::string(reinterpret_cast<const char*>(t.data_ptr<std::uint8_t>()), std::size_t(t.numel()));
}

// The part of a preset the saved state depends on: everything but the number of epochs (a run
// may be resumed to train longer).
nlohmann::json stateRelevantConfig(const ModelConfig& c) {
  nlohmann::json j = nlohmann::json::parse(c.toJson());
  j["training"].erase("epochs");
  j["training"].erase("supervisedEpochs");
  j["training"].erase("closingClustering");  // after the last epoch: no state of the epochs
  j.erase("description");
  j.erase("name");
  return j;
}

}  // namespace

void DeepClusterTrainer::saveCheckpoint(int epochsDone) const {
  auto& m = const_cast<ChangeSegmentationModel&>(model_).impl();
  nlohmann::json header{{"format", kCheckpointFormat}, {"version", kCheckpointVersion},
                        {"epochs_done", epochsDone}, {"seed", options_.seed}, {"threads", computeThreads()},
                        {"config", stateRelevantConfig(options_.config)},
                        {"contrastive", !options_.similarityPerTile.empty()},
                        {"objective", supervised() ? "supervised" : "deep-clustering"}};
  if (supervised()) header["labels"] = labelChecksum();
  std::ostringstream rng;
  rng << m.dropoutRng;
  header["dropout_rng"] = rng.str();
  nlohmann::json tiles = nlohmann::json::array();
  for (std::size_t t = 0; t < data_.tileCount(); ++t)
    tiles.push_back({{"name", data_.tileName(t)}, {"dl0_points", data_.dl0Points2(t)}});
  header["tiles"] = tiles;
  nlohmann::json log = nlohmann::json::array();
  for (const EpochRecord& r : log_) log.push_back(r.toJson());
  header["log"] = log;

  torch::serialize::OutputArchive archive, modelArchive, optimiserArchive;
  archive.write("checkpoint_header", textTensor(header.dump()));
  writeModelArchive(model_, modelArchive);
  archive.write("model", modelArchive);
  optimiserOf(m, learningRateOfEpoch(options_.config.training, epochsDone)).save(optimiserArchive);
  archive.write("optimiser", optimiserArchive);
  for (std::size_t t = 0; t < labels_.size(); ++t)
    archive.write("labels/" + std::to_string(t),
                  torch::from_blob(const_cast<std::int32_t*>(labels_[t].data()), {std::int64_t(labels_[t].size())},
                                   torch::kInt32).clone());
  AtomicFile file(options_.checkpointPath);
  archive.save_to(file.stream());
  file.commit();
}

int DeepClusterTrainer::loadCheckpoint() {
  const std::string& path = options_.checkpointPath;
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, torch::kCPU);
  } catch (const std::exception& e) {
    std::string why = e.what();
    throwFileError(path, "cannot resume: not a dc3dcd checkpoint, or truncated/corrupt (" + why.substr(0, why.find('\n')) + ")");
  }
  torch::Tensor headerTensor;
  if (!archive.try_read("checkpoint_header", headerTensor)) throwFileError(path, "cannot resume: not a dc3dcd checkpoint");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(tensorText(headerTensor));
  } catch (const std::exception&) {
    throwFileError(path, "cannot resume: corrupt checkpoint header");
  }
  if (header.value("format", std::string()) != kCheckpointFormat || header.value("version", 0) != kCheckpointVersion)
    throwFileError(path, "cannot resume: not a dc3dcd checkpoint of version " + std::to_string(kCheckpointVersion));
  if (header.value("seed", std::uint64_t(0)) != options_.seed)
    throwFileError(path, "cannot resume: the checkpoint was trained with seed " +
                             std::to_string(header.value("seed", std::uint64_t(0))) + ", not " +
                             std::to_string(options_.seed) + " (give the same --seed)");
  // Read back through the parser, so that a key added since (with its default) compares equal.
  bool sameConfig = false;
  try {
    sameConfig = stateRelevantConfig(ModelConfig::fromJson(header.value("config", nlohmann::json()).dump(), path)) ==
                 stateRelevantConfig(options_.config);
  } catch (const Error&) {
  }
  if (!sameConfig)
    throwFileError(path, "cannot resume: the checkpoint was trained with another configuration (preset, backbone, "
                         "input features or K differ; only --epochs may change)");
  const std::string objective = header.value("objective", std::string("deep-clustering"));
  if (objective != (supervised() ? "supervised" : "deep-clustering"))
    throwFileError(path, "cannot resume: the checkpoint is of " + objective + " training, not " +
                             (supervised() ? "supervised" : "deep-clustering") + " training");
  if (supervised() && header.value("labels", std::string()) != labelChecksum())
    throwFileError(path, "cannot resume: the checkpoint was trained on other labels (give the same --supervised "
                         "labels and options)");
  if (header.value("contrastive", false) != !options_.similarityPerTile.empty())
    throwFileError(path, std::string("cannot resume: the checkpoint was trained ") +
                             (header.value("contrastive", false) ? "with" : "without") +
                             " the DC3DCD-V2 contrastive term (give the same --contrastive)");
  const nlohmann::json& tiles = header["tiles"];
  if (!tiles.is_array() || tiles.size() != data_.tileCount())
    throwFileError(path, "cannot resume: the checkpoint was trained on other data (tile count differs)");
  for (std::size_t t = 0; t < data_.tileCount(); ++t)
    if (tiles[t].value("dl0_points", std::size_t(0)) != data_.dl0Points2(t))
      throwFileError(path, "cannot resume: tile " + data_.tileName(t) + " differs from the one the checkpoint was trained on");
  if (header.value("threads", 0) != computeThreads())
    logWarning("resuming with " + std::to_string(computeThreads()) + " threads; the checkpoint was written with " +
               std::to_string(header.value("threads", 0)) + " (the result may differ in the last bits)");

  torch::serialize::InputArchive modelArchive, optimiserArchive;
  if (!archive.try_read("model", modelArchive) || !archive.try_read("optimiser", optimiserArchive))
    throwFileError(path, "cannot resume: the checkpoint lacks the model or the optimiser state");
  // The checkpoint's state, under this run's configuration: the saved one may ask for fewer
  // epochs (a run resumed to train longer), which the model written at the end must not keep.
  ModelConfig config = model_.config();
  model_ = readModelArchive(modelArchive, path, model_.device(), &options_.config);
  auto& m = model_.impl();
  m.config = std::move(config);
  const int epochsDone = header.value("epochs_done", 0);
  optimiserOf(m, learningRateOfEpoch(options_.config.training, epochsDone)).load(optimiserArchive);
  std::istringstream rng(header.value("dropout_rng", std::string()));
  rng >> m.dropoutRng;
  if (!rng) throwFileError(path, "cannot resume: corrupt dropout generator state");
  labels_.assign(data_.tileCount(), {});
  for (std::size_t t = 0; t < data_.tileCount(); ++t) {
    torch::Tensor l;
    if (!archive.try_read("labels/" + std::to_string(t), l) || l.numel() != std::int64_t(data_.dl0Points2(t)))
      throwFileError(path, "cannot resume: pseudo-labels of tile " + std::to_string(t) + " missing or wrong size");
    l = l.contiguous();
    labels_[t].assign(l.data_ptr<std::int32_t>(), l.data_ptr<std::int32_t>() + l.numel());
  }
  log_.clear();
  for (const nlohmann::json& r : header.value("log", nlohmann::json::array())) log_.push_back(EpochRecord::fromJson(r));
  return epochsDone;
}

}  // namespace dc3dcd
