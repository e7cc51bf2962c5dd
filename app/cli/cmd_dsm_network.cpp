// The network module's side of `baseline --method dsm-siamese|dsm-fc-ef|dcva` (they run LibTorch):
// the trainers that cmd_baseline.cpp asks for through dc3dcd_dsm_baseline_trainer and
// dc3dcd_dcva_baseline.
#include <cstdio>
#include <memory>

#include "dl_workflow/dcva_job.h"
#include "dl_workflow/dsm_network_job.h"
#include "eval/binary_change.h"
#include "common/log.h"
#include "nn/torch_threads.h"
#include "trained_baseline.h"

extern "C" __attribute__((visibility("default"))) void dc3dcd_dsm_baseline_trainer(const dc3dcd::DsmNetworkOptions& options,
                                                                                   const dc3dcd::LabelOptions& labels,
                                                                                   dc3dcd::cli::BaselineTrainer* out) {
  using namespace dc3dcd;
  followComputeThreads();  // LibTorch's pool obeys --threads
  *out = [options, labels](const std::vector<EpochPair*>& pairs, const std::vector<PairFiles>& files, Progress& progress) {
    auto trained = std::make_shared<DsmTrainResult>(
        trainDsmNetwork(std::vector<const EpochPair*>(pairs.begin(), pairs.end()), files, labels, options, progress));
    cli::TrainedBaseline b;
    b.schema = trained->model.schema;
    b.summary = {{"method", dsmArchitectureName(options.architecture)}, {"network", trained->model.header["options"]},
                 {"parameters", trained->model.network.parameterCount()}, {"labels", trained->labels.record},
                 {"train_seconds", trained->seconds}, {"final_loss", trained->finalLoss}};
    char line[512];
    std::snprintf(line, sizeof line, "%s: %lld parameters, %d steps of %d tiles of %d px at %.2f m in %.1f s (final loss %.3f) on the %s",
                  dsmArchitectureName(options.architecture).c_str(), (long long)trained->model.network.parameterCount(),
                  options.steps, options.batch, options.tile, options.resolution, trained->seconds, trained->finalLoss,
                  trained->labels.source.c_str());
    b.line = line;
    b.classify = [trained](EpochPair& pair, Progress&) {
      DsmPrediction d = predictDsmNetwork(trained->model, pair);
      return cli::ClassMapPrediction{std::move(d.code), std::move(d.confidence)};
    };
    b.save = [trained](const std::string& path) { trained->model.save(path); };
    return b;
  };
}

extern "C" __attribute__((visibility("default"))) void dc3dcd_dcva_baseline(const std::string& modelPath,
                                                                            const dc3dcd::ClassSchema& truthSchema,
                                                                            dc3dcd::cli::BaselineTrainer* out) {
  using namespace dc3dcd;
  followComputeThreads();
  *out = [modelPath, truthSchema](const std::vector<EpochPair*>&, const std::vector<PairFiles>&, Progress&) {
    auto model = std::make_shared<ChangeSegmentationModel>(ChangeSegmentationModel::load(modelPath));
    cli::TrainedBaseline b;
    b.schema = binarySchema();
    b.truthSchema = truthSchema;
    b.summary = {{"method", "dcva"}, {"model", modelPath},
                 {"change_vector", "F(E1, E2) - F(E2, E2), mean head features per dl0 point; Otsu on the magnitude"}};
    b.line = "DCVA on the features of " + modelPath + " (" + std::to_string(model->parameterCount()) + " parameters)";
    b.classify = [model](EpochPair& pair, Progress& progress) {
      const DcvaResult r = runDcva(*model, pair, progress);
      pair.epoch2().add(std::string("dcva_magnitude"), r.magnitude, "DCVA change-vector magnitude");
      logInfo("DCVA: Otsu threshold " + std::to_string(r.threshold) + " on the change-vector magnitude; " +
              std::to_string(r.uncoveredPoints) + " points not covered (unchanged), " + std::to_string(r.seconds) + " s");
      return cli::ClassMapPrediction{std::vector<int>(r.changed.begin(), r.changed.end()), {}};
    };
    return b;
  };
}
