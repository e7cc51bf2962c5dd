#include "dl_workflow/dsm_network_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "cluster/cluster_weights.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "common/stopwatch.h"

namespace dc3dcd {

namespace {

// A pair's rasters ready for the network: normalised heights and, for training, pixel classes.
struct PairRasters {
  RasterGrid grid;
  std::vector<float> h1, h2;
  std::vector<std::int64_t> label;
};

PairRasters normalisedRasters(const EpochPair& pair, const DsmNetworkOptions& o) {
  const DsmPair d = buildDsmPair(pair, o.resolution);
  std::vector<double> sorted = d.epoch1.height;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
  const double reference = sorted[sorted.size() / 2];
  PairRasters r;
  r.grid = d.grid;
  r.h1.resize(d.grid.cells());
  r.h2.resize(d.grid.cells());
  for (std::size_t k = 0; k < d.grid.cells(); ++k) {
    r.h1[k] = float((d.epoch1.height[k] - reference) / o.heightScale);
    r.h2[k] = float((d.epoch2.height[k] - reference) / o.heightScale);
  }
  return r;
}

// Tile (top, left) of `r`, flipped as `flip` says (bit 0 left-right, bit 1 up-down), appended.
void appendTile(const PairRasters& r, int top, int left, int rows, int cols, int flip, DsmBatch& b) {
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const int si = top + ((flip & 2) ? rows - 1 - i : i), sj = left + ((flip & 1) ? cols - 1 - j : j);
      const std::size_t k = std::size_t(si) * std::size_t(r.grid.cols) + std::size_t(sj);
      b.epoch1.push_back(r.h1[k]);
      b.epoch2.push_back(r.h2[k]);
      b.label.push_back(r.label[k]);
    }
}

}  // namespace

nlohmann::json DsmNetworkOptions::toJson() const {
  return {{"architecture", dsmArchitectureName(architecture)}, {"resolution_m", resolution}, {"tile_px", tile},
          {"steps", steps}, {"batch", batch}, {"learning_rate", learningRate}, {"height_scale_m", heightScale}, {"seed", seed}};
}

void DsmNetworkModel::save(const std::string& path) const { network.save(path, header); }

DsmNetworkModel DsmNetworkModel::load(const std::string& path) {
  nlohmann::json h;
  DsmChangeNetwork net = DsmChangeNetwork::load(path, &h);
  DsmNetworkOptions o;
  try {
    o.architecture = net.architecture();
    o.resolution = h.at("options").at("resolution_m").get<double>();
    o.heightScale = h.at("options").at("height_scale_m").get<double>();
    ClassSchema schema = ClassSchema::fromJson(h.at("schema"), path);
    if (schema.size() != net.classes()) throw Error("the schema has " + std::to_string(schema.size()) + " classes");
    return {std::move(net), std::move(schema), o, h};
  } catch (const std::exception& e) {
    throw Error(path + ": corrupt DSM network header (" + e.what() + ")");
  }
}

std::vector<std::int64_t> pixelClasses(const std::vector<std::int64_t>& cellOfPoint, const std::vector<std::int32_t>& classIndex,
                                       std::size_t cells, int classes) {
  if (cellOfPoint.size() != classIndex.size()) throw Error("pixel classes: labels for another number of points");
  std::vector<std::int32_t> votes(cells * std::size_t(classes), 0);
  for (std::size_t i = 0; i < cellOfPoint.size(); ++i)
    if (cellOfPoint[i] >= 0 && classIndex[i] >= 0 && classIndex[i] < classes)
      ++votes[std::size_t(cellOfPoint[i]) * std::size_t(classes) + std::size_t(classIndex[i])];
  std::vector<std::int64_t> label(cells, -1);
  for (std::size_t k = 0; k < cells; ++k) {
    const std::int32_t* v = votes.data() + k * std::size_t(classes);
    const std::int32_t* best = std::max_element(v, v + classes);  // the first of equals
    if (*best > 0) label[k] = best - v;
  }
  return label;
}

DsmTrainResult trainDsmNetwork(const std::vector<const EpochPair*>& pairs, const std::vector<PairFiles>& files,
                               const LabelOptions& labelOptions, const DsmNetworkOptions& o, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.tile < 16 || o.steps < 1 || o.batch < 1 || !(o.learningRate > 0) || !(o.heightScale > 0))
    throw UsageError("DSM network: tile >= 16 px, steps, batch, learning rate and height scale > 0");
  TrainingLabels labels = readTrainingLabels(labelOptions, files, pairs);
  const int classes = labels.schema.size();
  std::vector<PairRasters> rasters;
  std::vector<std::int64_t> pixelCounts(std::size_t(classes), 0);
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    PairRasters r = normalisedRasters(*pairs[t], o);
    r.label = pixelClasses(cellsOfPoints(pairs[t]->epoch2(), r.grid), labels.tiles[t].classIndex, r.grid.cells(), classes);
    for (std::int64_t l : r.label)
      if (l >= 0) ++pixelCounts[std::size_t(l)];
    rasters.push_back(std::move(r));
  }
  const std::vector<double> w = inverseSqrtFrequencyWeights(pixelCounts);
  const std::vector<float> weights(w.begin(), w.end());
  // Tiles of one size for every pair: the smallest raster bounds it.
  int rows = o.tile, cols = o.tile;
  for (const PairRasters& r : rasters) rows = std::min(rows, r.grid.rows), cols = std::min(cols, r.grid.cols);
  DsmTrainResult result{{DsmChangeNetwork(o.architecture, classes, o.seed), labels.schema, o, {}}, std::move(labels), 0, 0};
  Rng rng(deriveSeed(o.seed, 20));
  double tailLoss = 0;
  int tailSteps = 0;
  const int tailFrom = o.steps - std::max(1, o.steps / 10);
  for (int step = 0; step < o.steps; ++step) {
    progress.checkCancel();
    DsmBatch b{o.batch, rows, cols, {}, {}, {}};
    for (int k = 0; k < o.batch; ++k) {
      const PairRasters& r = rasters[uniformIndex(rng, rasters.size())];
      const int top = int(uniformIndex(rng, std::uint64_t(r.grid.rows - rows + 1)));
      const int left = int(uniformIndex(rng, std::uint64_t(r.grid.cols - cols + 1)));
      appendTile(r, top, left, rows, cols, int(uniformIndex(rng, 4)), b);
    }
    const double loss = result.model.network.trainStep(b, weights, o.learningRate);
    if (step >= tailFrom && std::isfinite(loss)) tailLoss += loss, ++tailSteps;
    if ((step + 1) % 50 == 0 || step + 1 == o.steps)
      logInfo(dsmArchitectureName(o.architecture) + ": step " + std::to_string(step + 1) + "/" + std::to_string(o.steps) +
              ", loss " + std::to_string(loss));
    progress.report(double(step + 1) / double(o.steps), "training the DSM network");
  }
  result.finalLoss = tailSteps ? tailLoss / tailSteps : std::nan("");
  result.model.header = {{"schema", result.model.schema.toJson()}, {"options", o.toJson()},
                         {"labels", result.labels.record}, {"pixel_counts", pixelCounts}};
  result.seconds = secondsSince(t0);
  return result;
}

DsmPrediction predictDsmNetwork(DsmNetworkModel& model, const EpochPair& pair) {
  const auto t0 = std::chrono::steady_clock::now();
  const PairRasters r = normalisedRasters(pair, model.options);
  DsmBatch b{1, r.grid.rows, r.grid.cols, r.h1, r.h2, {}};
  std::vector<std::int32_t> cls;
  std::vector<float> prob;
  model.network.predict(b, cls, prob);
  const std::vector<std::int64_t> cell = cellsOfPoints(pair.epoch2(), r.grid);
  DsmPrediction p;
  p.code.resize(cell.size());
  p.confidence.resize(cell.size());
  for (std::size_t i = 0; i < cell.size(); ++i) {
    // A point without a cell (non-finite position) takes class 0 with no confidence.
    const bool has = cell[i] >= 0;
    p.code[i] = model.schema.ids[std::size_t(has ? cls[std::size_t(cell[i])] : 0)];
    p.confidence[i] = has ? prob[std::size_t(cell[i])] : std::nanf("");
  }
  p.seconds = secondsSince(t0);
  return p;
}

}  // namespace dc3dcd
