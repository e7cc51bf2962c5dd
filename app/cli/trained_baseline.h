// A baseline trained on labels and applied per pair (`baseline --method rf|dsm-siamese|dsm-fc-ef
// --labels LABELS`): what the command needs from it, whatever learns (OpenCV's forest in the
// executable, the DSM networks in the network module, which hands its trainer over through
// dc3dcd_dsm_baseline_trainer so that the executable never links LibTorch).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "dl_workflow/dsm_network_job.h"
#include "eval/class_schema.h"
#include "workflow/tile_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd::cli {

struct ClassMapPrediction {
  std::vector<int> code;          // class code (schema id) per epoch-2 point
  std::vector<float> confidence;  // per point, in [0, 1]
};

struct TrainedBaseline {
  ClassSchema schema;
  nlohmann::json summary;  // the run record's "training" (method, library, options, labels, times)
  std::string line;        // what stdout says about the training
  std::function<ClassMapPrediction(EpochPair&, Progress&)> classify;
  std::function<void(const std::string&)> save;  // empty: nothing to keep (--save-model refused)
  // Set for a binary baseline (schema {unchanged, changed}): --truth holds ids of this schema and is
  // collapsed to binary before scoring.
  std::optional<ClassSchema> truthSchema;
};

using BaselineTrainer =
    std::function<TrainedBaseline(const std::vector<EpochPair*>&, const std::vector<PairFiles>&, Progress&)>;

// DCVA on the features of the DC3DCD model at `modelPath` (dl_workflow/dcva_job.h): nothing to
// train; `truthSchema` names the ids of --truth (collapsed to unchanged / changed).
using DcvaEntry = void (*)(const std::string& modelPath, const ClassSchema& truthSchema, BaselineTrainer* out);
inline constexpr const char* kDcvaEntry = "dc3dcd_dcva_baseline";

// The network module's entry: the trainer of a DSM network (`options.architecture`) on `labels`.
using DsmTrainerEntry = void (*)(const DsmNetworkOptions& options, const LabelOptions& labels, BaselineTrainer* out);
inline constexpr const char* kDsmTrainerEntry = "dc3dcd_dsm_baseline_trainer";

}  // namespace dc3dcd::cli
