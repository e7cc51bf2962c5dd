#include "nn/batch_tensors.h"

#include <string>

#include "common/error.h"

namespace dc3dcd::nn {
namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw Error("network batch: " + where + ": " + what);
}

torch::Tensor view(const std::vector<std::int64_t>& v, std::int64_t rows, std::int64_t cols,
                   const torch::Device& device) {
  torch::Tensor t = torch::from_blob(const_cast<std::int64_t*>(v.data()), {rows, cols}, torch::kLong);
  return device.is_cpu() ? t : t.to(device);
}

torch::Tensor view(const std::vector<float>& v, std::int64_t rows, std::int64_t cols,
                   const torch::Device& device) {
  torch::Tensor t = torch::from_blob(const_cast<float*>(v.data()), {rows, cols}, torch::kFloat);
  return device.is_cpu() ? t : t.to(device);
}

// Checks shape and that every index lies in [0, limit]; `allowShadow` false → [0, limit).
torch::Tensor indexTable(const IndexTable& t, std::int64_t expectedRows, std::int64_t limit,
                         bool allowShadow, const std::string& where, const torch::Device& device) {
  if (t.rows != expectedRows) fail(where, "expected " + std::to_string(expectedRows) + " rows, found " + std::to_string(t.rows));
  if (t.cols < 1 || std::int64_t(t.index.size()) != t.rows * t.cols)
    fail(where, "rows × cols = " + std::to_string(t.rows) + " × " + std::to_string(t.cols) +
                    " does not match " + std::to_string(t.index.size()) + " entries");
  const std::int64_t hi = allowShadow ? limit : limit - 1;
  for (std::size_t i = 0; i < t.index.size(); ++i)
    if (t.index[i] < 0 || t.index[i] > hi)
      fail(where, "entry " + std::to_string(i) + " = " + std::to_string(t.index[i]) + " out of range [0, " +
                      std::to_string(hi) + "]");
  return view(t.index, t.rows, t.cols, device);
}

EpochTensors epochTensors(const EpochPyramid& e, const NetworkConfig& config, const std::string& name,
                          const torch::Device& device) {
  if (int(e.levels.size()) != config.levels)
    fail(name, "expected " + std::to_string(config.levels) + " levels, found " + std::to_string(e.levels.size()));
  EpochTensors out;
  for (int l = 0; l < config.levels; ++l) {
    const PyramidLevel& lv = e.levels[l];
    const std::string where = name + " level " + std::to_string(l);
    if (lv.points.size() % 3 != 0) fail(where, "points size is not a multiple of 3");
    const std::int64_t n = lv.size();
    if (n == 0) fail(where, "no points");
    LevelTensors t;
    t.points = view(lv.points, n, 3, device);
    t.neighbours = indexTable(lv.neighbours, n, n, true, where + " neighbours", device);
    if (l > 0) {
      const std::int64_t finer = e.levels[l - 1].size();
      t.pooling = indexTable(lv.pooling, n, finer, true, where + " pooling", device);
      if (lv.upsampling.cols != 1) fail(where + " upsampling", "expected 1 column (1-NN)");
      t.upsampling = indexTable(lv.upsampling, finer, n, false, where + " upsampling", device).view({-1});
    }
    out.levels.push_back(t);
  }
  const std::int64_t n0 = e.levels[0].size();
  if (e.featureChannels != config.inputChannels())
    fail(name, "expected " + std::to_string(config.inputChannels()) + " input feature channels (" +
                   (!config.inputFeatures ? "constant 1" : config.takesChangeContext() ? "1 + 10 hand-crafted + 5 change context" : "1 + 10 hand-crafted") + "), found " +
                   std::to_string(e.featureChannels));
  if (std::int64_t(e.features.size()) != n0 * e.featureChannels)
    fail(name, "features: expected " + std::to_string(n0 * e.featureChannels) + " values, found " +
                   std::to_string(e.features.size()));
  out.features = view(e.features, n0, e.featureChannels, device);
  return out;
}

}  // namespace

BatchTensors toTensors(const NetworkBatch& batch, const NetworkConfig& config, const torch::Device& device) {
  BatchTensors t;
  t.epoch1 = epochTensors(batch.epoch1, config, "epoch 1", device);
  t.epoch2 = epochTensors(batch.epoch2, config, "epoch 2", device);
  if (int(batch.crossNearest.size()) != config.levels)
    fail("crossNearest", "expected " + std::to_string(config.levels) + " levels, found " +
                             std::to_string(batch.crossNearest.size()));
  for (int l = 0; l < config.levels; ++l) {
    if (batch.crossNearest[l].cols != 1)
      fail("crossNearest level " + std::to_string(l), "expected 1 column (1-NN)");
    t.crossNearest.push_back(indexTable(batch.crossNearest[l], batch.epoch2.levels[l].size(),
                                        batch.epoch1.levels[l].size(), false,
                                        "crossNearest level " + std::to_string(l), device)
                                 .view({-1}));
  }
  return t;
}

}  // namespace dc3dcd::nn
