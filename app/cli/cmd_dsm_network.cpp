// The DSM networks' side of `baseline --method dsm-siamese|dsm-fc-ef` (in the network module: it
// runs LibTorch): the trainer that cmd_baseline.cpp asks for through dc3dcd_dsm_baseline_trainer.
#include <cstdio>
#include <memory>

#include "dl_workflow/dsm_network_job.h"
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
