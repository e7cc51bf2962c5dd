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
#include "features/change_context.h"
#include "features/hand_crafted.h"
#include "workflow/tile_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd {

struct ForestModel {
  RandomForest forest;
  ClassSchema schema;
  FeatureOptions features;
  // The vote's settings it was trained with (ForestOptions; 0 for forests saved before them) and
  // each class's share of the labelled training points.
  float voteRadius = 0.0f;
  double priorWeight = 0.0;
  std::vector<double> classShares;
  // Its inputs (ForestOptions): false for forests saved before the change context existed.
  bool changeContext = false;
  float contextRadius = 0.0f;
  float contextOwnTop = 0.0f;  // 0: the local stability (forests saved before it)
  ChangeContextOptions contextOptions() const { return {contextRadius, contextOwnTop}; }
  int inputCount() const;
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

// A class per epoch-2 point of `pair` (its features computed with the model's options where absent):
// the trees' votes, averaged over the epoch-2 points within the model's vote radius and weighed by
// the training labels' class shares to the model's prior weight.
ForestPrediction predictForest(const ForestModel& model, EpochPair& pair, Progress& progress = noProgress());

// Per point of `cloud`: the mean of `shares` (points × classes) over its points within `radius`
// (itself included; the nearest 64 where there are more). A point-wise classifier's votes are
// noisy from point to point; a change is a surface of some extent, so its neighbours' votes
// carry evidence that one point's features miss.
std::vector<float> neighbourhoodVotes(const PointCloud& cloud, const std::vector<float>& shares, int classes,
                                      float radius, Progress& progress = noProgress());

// Each row of `shares` (points × classes) times (its class's `classShare`)^weight, renormalised
// to sum 1. Weight 0 keeps the balanced forest's vote (every class as likely: rare changes found
// most), 1 is Bayes' rule under the training priors (accuracy first); between them a rare class's
// false alarms, which cost its IoU most, are traded against its recall.
void weighVotesByPrior(std::vector<float>& shares, const std::vector<double>& classShare, double weight);

}  // namespace dc3dcd
