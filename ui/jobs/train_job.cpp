#include "jobs/train_job.h"

#include <chrono>
#include <filesystem>

#include "common/error.h"
#include "nn/model_config.h"
#include "dl_workflow/dc3dcd_job.h"
#include "review/class_map_clusters.h"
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
std::string trainChangeMapPath(const std::string& outDir) { return (fs::path(outDir) / "change_map.las").string(); }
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
  if (!r.supervised.empty()) {
    job.supervised.labels = r.supervised;
    job.supervised.schema = r.schema;
  }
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
  TrainedClusters out;
  if (request.supervised.empty()) {
    const std::string clustersPath = trainClustersPath(request.outDir);
    PredictJobResult predicted = runPredictJob(model, data, {clustersPath, "", (fs::path(request.outDir) / "clusters_stats.json").string()}, trained.record, predict);
    out.clusters = clustersFromIds(pair, std::move(predicted.tiles[0].cluster), clustersPath, stats);
  } else {
    // The class map, reviewable: one cluster per class, each named (the split key cuts them).
    const std::string mapPath = trainChangeMapPath(request.outDir);
    PredictJobResult predicted = runPredictJob(model, data, {mapPath, "", (fs::path(request.outDir) / "change_map.report.json").string()}, trained.record, predict);
    const ClassSchema schema = classSchemaOf(model, job.modelPath);
    const std::vector<std::int32_t>& index = predicted.tiles[0].cluster;
    std::vector<int> code(index.size());
    for (std::size_t i = 0; i < index.size(); ++i) code[i] = schema.ids[std::size_t(index[i])];
    ClassMapClusters map = clustersOfClassMap(std::vector<std::int32_t>(index.size(), 0), code);
    const std::string idsPath = (fs::path(request.outDir) / "change_map.clusters.txt").string();
    writePerPointValues(idsPath, map.clusterOfPoint);
    out.clusters = clustersFromIds(pair, std::move(map.clusterOfPoint), idsPath, stats);
    out.networkClass.assign(code.begin(), code.end());
    out.classOf = std::move(map.classOf);
    out.schema = schema;
  }
  out.log = trained.training.log;
  out.resumedFromEpoch = trained.training.resumedFromEpoch;
  out.trainSeconds = trained.trainSeconds;
  return out;
}

}  // namespace dc3dcd::ui
