// The random-forest baseline as jobs the CLI and the benchmark share: train a forest on the 10
// hand-crafted features of the labelled epoch-2 points of one or several pairs
// (`baseline --method rf --labels LABELS`), and classify every epoch-2 point of a pair with it
// (the same command, and `predict RF_MODEL E1 E2`). A saved forest carries its class schema and
// the feature options it was trained with, so that predict computes the same features.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baselines/random_forest.h"
#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "eval/class_schema.h"
#include "features/hand_crafted.h"
#include "workflow/tile_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd {

struct ForestModel {
  RandomForest forest;
  ClassSchema schema;
  FeatureOptions features;
  nlohmann::json header;  // what save() writes beside the trees (schema, features, labels, options)
  void save(const std::string& path) const;
  static ForestModel load(const std::string& path);
};

struct ForestTrainResult {
  ForestModel model;
  TrainingLabels labels;
  double featureSeconds = 0, trainSeconds = 0;
};

// Computes f0..f9 where absent, reads LABELS (training_labels.h) and grows the forest on the
// labelled points of all `pairs`.
ForestTrainResult trainForestBaseline(const std::vector<EpochPair*>& pairs, const std::vector<PairFiles>& files,
                                      const LabelOptions& labels, const ForestOptions& options,
                                      const FeatureOptions& features, Progress& progress = noProgress());

struct ForestPrediction {
  std::vector<int> code;          // class code (schema id) per epoch-2 point
  std::vector<float> confidence;  // the winning class's share of the votes
  double featureSeconds = 0, predictSeconds = 0;
};

// A class per epoch-2 point of `pair` (its features computed with the model's options where absent).
ForestPrediction predictForest(const ForestModel& model, EpochPair& pair, Progress& progress = noProgress());

}  // namespace dc3dcd
