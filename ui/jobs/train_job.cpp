#include "jobs/train_job.h"

#include <chrono>
#include <filesystem>

#include "common/error.h"
#include "nn/model_config.h"
#include "dl_workflow/dc3dcd_job.h"
#include "review/work_folder.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::ui {

namespace fs = std::filesystem;

std::string defaultTrainDir(const std::string& epoch2Path) {
  const fs::path e2(epoch2Path);
  return (fs::path(workFolderFor(epoch2Path)) / (e2.stem().string() + ".dc3dcd-run")).string();
}

std::string trainModelPath(const std::string& outDir) { return (fs::path(outDir) / "model.dc3dcd").string(); }
std::string trainClustersPath(const std::string& outDir) { return (fs::path(outDir) / "clusters.las").string(); }
bool hasTrainCheckpoint(const std::string& outDir) { return fs::exists(trainModelPath(outDir) + ".checkpoint"); }

namespace {
// The request as the CLI's options (the same checks: TrainSettings::resolve throws UsageError).
TrainJobOptions jobOptions(const TrainRequest& r) {
  if (r.outDir.empty()) throw UsageError("train: choose a run folder");
  TrainJobOptions job;
  job.settings.preset = r.preset;
  if (!r.backbone.empty()) job.settings.backbone = parseBackbone(r.backbone);
  if (r.inputFeatures >= 0) job.settings.inputFeatures = r.inputFeatures == 1;
  if (r.clusters > 0) job.settings.clusters = r.clusters;
  if (r.epochs > 0) job.settings.epochs = r.epochs;
  job.settings.seed = r.seed;
  job.resume = r.resume;
  job.modelPath = trainModelPath(r.outDir);
  if (r.resume && !hasTrainCheckpoint(r.outDir))
    throwFileError(job.modelPath + ".checkpoint", "no checkpoint to resume from (train without resume first)");
  return job;
}
}  // namespace

TrainedClusters trainJob(const LoadedPair& pair, const TrainRequest& request, Progress& progress,
                         const std::function<void(const std::vector<EpochRecord>&)>& onEpoch) {
  const TrainJobOptions job = jobOptions(request);
  const ModelConfig config = job.settings.resolve();
  fs::create_directories(request.outDir);
  SubProgress prepare(progress, 0.0, 0.1), train(progress, 0.1, 0.9), predict(progress, 0.9, 0.97),
      stats(progress, 0.97, 1.0);
  // A private copy: prediction adds channels to epoch 2, the GUI keeps drawing the original.
  std::vector<EpochPair> pairs{*pair.pair};
  TrainingData data = trainingDataFromPairs(std::move(pairs), {PairFiles{pair.path1, pair.path2, "studio pair"}}, config,
                                            job.settings.features, prepare);
  const TrainJobResult trained = runTrainJob(data, job, train, onEpoch);
  progress.checkCancel();
  ChangeSegmentationModel model = ChangeSegmentationModel::load(job.modelPath);
  const std::string clustersPath = trainClustersPath(request.outDir);
  PredictJobResult predicted = runPredictJob(model, data, {clustersPath, "", (fs::path(request.outDir) / "clusters_stats.json").string()}, trained.record, predict);
  TrainedClusters out;
  out.clusters = clustersFromIds(pair, std::move(predicted.tiles[0].cluster), clustersPath, stats);
  out.log = trained.training.log;
  out.resumedFromEpoch = trained.training.resumedFromEpoch;
  out.trainSeconds = trained.trainSeconds;
  return out;
}

}  // namespace dc3dcd::ui
