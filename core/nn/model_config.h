// Configuration presets (resources/presets/*.json): the network's shape (levels, widths, kernel
// points, neighbour limits), the data geometry (dl0, cylinder radius, batch) and the training
// schedule. `paper` reproduces reference-method.md §2–§4; `cpu` is a smaller network sized for a
// laptop. Parsing is strict: an unknown key or a bad value is an Error naming the file and key;
// a missing key takes the reference (paper) value. No Torch here.
#pragma once

#include <string>
#include <vector>

#include "data/network_batch.h"
#include "features/change_context.h"

namespace dc3dcd {

enum class Backbone { Siamese, EncoderFusion };
// The encoder's blocks: "bottleneck" (the reference's ResNet bottleneck blocks, KPConv at width/4
// between two unary layers) or "plain" (two KPConv → BN → LeakyReLU per level at full width, the
// first of each level l ≥ 1 strided): ~10x the KPConv FLOPs of a bottleneck network of the same
// widths, and a network that the CPU budget can afford at 32/64/128.
enum class EncoderBlocks { Bottleneck, Plain };
// The last layer: "prototypes" (DC3DCD: K frozen, L2-normalised rows set from k-means centroids
// every epoch) or "classifier" (supervised training and refine: a trainable linear layer with
// bias, one output per class of ModelConfig::classes).
enum class HeadKind { Prototypes, Classifier };
// "siamkpconv" / "efskpconv" (the CLI's --backbone words).
std::string backboneName(Backbone b);
Backbone parseBackbone(const std::string& word);  // throws UsageError

struct NetworkConfig {
  Backbone backbone = Backbone::EncoderFusion;
  bool inputFeatures = true;            // input = [1, f0..f9] (11 channels), else [1]
  // With inputFeatures: each point's change context against the other epoch follows f0..f9
  // (features/change_context.h: 16 channels). Without the features it is not taken.
  bool changeContext = false;
  bool takesChangeContext() const { return inputFeatures && changeContext; }
  // What it measures: the cylinder radius of epoch 1 above and below (m), and where > 0 the
  // radius of the own epoch's top above each point in place of the local stability (m). Model
  // files from before these keys read as 1.5 and 0, the context they were trained on.
  float contextRadius = kDefaultContextRadius;
  float contextOwnTop = 0.0f;
  ChangeContextOptions changeContextOptions() const { return {contextRadius, contextOwnTop}; }
  EncoderBlocks blocks = EncoderBlocks::Bottleneck;
  int levels = 5;
  std::vector<int> encoderWidths{128, 256, 512, 1024, 2048};  // output of each level (block b)
  int simpleWidth = 64;                 // level-0 first block (SimpleBlock) output
  std::vector<int> decoderWidths{64, 128, 256, 512};  // decoder output at levels 0..levels-2
  int headWidth = 64;                   // the clustered feature dimension
  HeadKind head = HeadKind::Prototypes;
  int clusters = 1000;                  // K, prototype rows (classifier: the number of classes)
  int kernelPoints = 25;
  std::vector<int> maxNeighbours{25, 30, 38, 38, 38};  // per level (PyramidSpec convention)
  float kpExtentFactor = 1.0f;          // σ = factor × grid size of the support points
  float kernelRadiusFactor = 1.5f;      // kernel radius = factor × σ
  float searchRadiusFactor = 2.5f;      // neighbour search radius = factor × σ
  double bnMomentum = 0.02;             // PyTorch convention
  double bnEps = 1e-5;
  float encoderSlope = 0.1f, decoderSlope = 0.2f;
  float dropout = 0.5f;

  int inputChannels() const { return 1 + handCraftedChannels(); }
  int handCraftedChannels() const { return inputFeatures ? 10 + (takesChangeContext() ? 5 : 0) : 0; }
};

struct DataConfig {
  float firstGridSize = 1.0f;           // dl0 (m)
  float cylinderRadius = 50.0f;         // m
  int batchSize = 10;                   // cylinder pairs per batch
  int samplesPerEpoch = 3000;           // cylinders drawn per training epoch
  // The regular grid of the k-means, pseudo-label and prediction passes (§1.4 mode 2): the
  // reference puts a centre in every occupied 3-D voxel of size r/2 ("voxel3d", ~12.6 cylinders
  // over every place × the vertical layers); "column2d" keeps one centre per planar cell.
  // gridSpacing 0 = r/2. A wider spacing (the cpu preset: 25 m for r = 20 m, ~2 covers) makes
  // each pass ~6x cheaper; every point is still covered (cell half-diagonal < r).
  std::string gridCentres = "voxel3d";
  float gridSpacing = 0;                // m; 0 = cylinderRadius / 2
  // Density augmentation of the training cylinders (data/cylinder_pair.h AugmentOptions): each
  // epoch keeps every dl0 point with a probability drawn in [augmentMinKeep, 1]; 1 = none (the
  // reference).
  float augmentMinKeep = 1.0f;
  // The same for supervised training (`train --supervised`); 0 = augmentMinKeep. Its own value:
  // a network fitted to a few labelled surveys carries their density over to others unless
  // thinned (docs/benchmarks.md), while DC3DCD learns each campaign's own pseudo-labels.
  float supervisedAugmentMinKeep = 0.0f;
};

struct TrainingConfig {
  int epochs = 55;
  // Epochs of supervised training (`train --supervised`) when --epochs is not given; 0 = `epochs`.
  // Its own count: the classifier learns from one label per point, not from the moving
  // pseudo-labels, and goes on improving well past DC3DCD's schedule (docs/benchmarks.md).
  int supervisedEpochs = 0;
  double learningRate = 1e-3, momentum = 0.98, weightDecay = 1e-3;
  double gradClipValue = 100, l2Penalty = 1e-6;
  double lrDecay = 0.9885;              // exponential, per epoch
  int kmeansInitBatches = 50, kmeansChunkBatches = 50, kmeansIterations = 20;
  // After the last epoch, cluster once more and set the prototypes to those centroids: the last
  // epoch's prototypes are centroids of features the network had before that epoch's training
  // moved them (the reference keeps those: false). DC3DCD training only (supervised: no prototypes).
  bool closingClustering = false;
  // Grid cylinders of each epoch's clustering pass (features, k-means, pseudo-label votes): a
  // random sample of this many, drawn afresh every epoch, so that the pass does not grow with the
  // area; the dl0 points outside the sample have no pseudo-label that epoch (left out of the loss
  // and of the cylinder draw). 0 = every grid cylinder (the reference).
  int clusterCylinders = 400;
  // The share of each chunk's feature rows the k-means fits, drawn so that the rows' change
  // context (epoch 1 above, below, the cloud-to-cloud distance) is spread more evenly: more
  // centroids for the few changed places (cluster/change_balance.h). Every row is still assigned.
  // Needs network.changeContext (otherwise every row is fitted). 0 = every row (the reference).
  double kmeansChangeBalance = 0;
};

struct ModelConfig {
  std::string name = "paper";
  std::string description;
  NetworkConfig network;
  DataConfig data;
  TrainingConfig training;
  // A classifier head's classes: the class schema as JSON (eval/class_schema.h; output c is the
  // schema's class index c). Empty for DC3DCD (prototype) models. Written into the model file.
  std::string classes;

  // The per-level search parameters the data pipeline needs to build NetworkBatch.
  PyramidSpec pyramidSpec() const;
  // Grid size of level l: dl0 · 2^l.
  float gridSize(int level) const;

  // Canonical JSON (every key written).
  std::string toJson() const;
  // `source` names the file (or "<string>") in error messages.
  static ModelConfig fromJson(const std::string& text, const std::string& source);
  static ModelConfig fromFile(const std::string& path);
  // "cpu" / "paper" → resources/presets/<name>.json; anything with '/' or ".json" is a path.
  static ModelConfig preset(const std::string& nameOrPath);

  // What a trained model's weights depend on (network shape, K, dl0): empty if `other` could
  // load this model's weights, else the first differing key, e.g. "network.encoderWidths".
  std::string firstArchitectureDifference(const ModelConfig& other) const;
};

// <resources>/presets (common/resources.h: $DC3DCD_RESOURCES_DIR, else <exe>/../share/dc3dcd).
std::string defaultPresetDir();

}  // namespace dc3dcd
