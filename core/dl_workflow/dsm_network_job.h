// The DSM-based baselines as jobs (`baseline --method dsm-siamese|dsm-fc-ef --labels LABELS`,
// `predict DSM_MODEL E1 E2`, bench_supervised): the pair's DSMs (raster/dsm.h), a per-pixel class
// from the labelled epoch-2 points (the majority class of the points in the pixel; pixels without
// a labelled point are left out of the loss), FC-Siam-conc or FC-EF (nn/dsm_networks.h) trained
// on random tiles of the training pairs' DSMs (flipped at random) with the class-weighted NLL
// (w_k = sqrt(mean / n_k) over the labelled pixels, as the supervised KPConv), then the raster
// prediction projected back on the epoch-2 points: each point takes the class of its pixel.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "eval/class_schema.h"
#include "nn/dsm_networks.h"
#include "raster/dsm.h"
#include "workflow/tile_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd {

struct DsmNetworkOptions {
  DsmArchitecture architecture = DsmArchitecture::Siamese;
  double resolution = 0.5;   // m, the paper's
  int tile = 64;             // training tiles, pixels (32 m at 0.5 m)
  int steps = 600;
  int batch = 4;
  double learningRate = 1e-3;
  double heightScale = 10;   // m: heights are (z − median of epoch 1) / heightScale
  std::uint64_t seed = 1;
  nlohmann::json toJson() const;
};

struct DsmNetworkModel {
  DsmChangeNetwork network;
  ClassSchema schema;
  DsmNetworkOptions options;
  nlohmann::json header;  // what save() writes beside the weights
  void save(const std::string& path) const;
  static DsmNetworkModel load(const std::string& path);
};

// The majority class index of the labelled points of each cell (-1: none; ties to the smaller
// index), `cellOfPoint` as cellsOfPoints gives it.
std::vector<std::int64_t> pixelClasses(const std::vector<std::int64_t>& cellOfPoint, const std::vector<std::int32_t>& classIndex,
                                       std::size_t cells, int classes);

struct DsmTrainResult {
  DsmNetworkModel model;
  TrainingLabels labels;
  double seconds = 0, finalLoss = 0;  // mean loss of the last 10% of the steps
};

DsmTrainResult trainDsmNetwork(const std::vector<const EpochPair*>& pairs, const std::vector<PairFiles>& files,
                               const LabelOptions& labels, const DsmNetworkOptions& options, Progress& progress = noProgress());

struct DsmPrediction {
  std::vector<int> code;          // class code (schema id) per epoch-2 point
  std::vector<float> confidence;  // the probability of that class in the point's pixel
  double seconds = 0;
};

DsmPrediction predictDsmNetwork(DsmNetworkModel& model, const EpochPair& pair);

}  // namespace dc3dcd
