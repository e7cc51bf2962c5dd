// dc3dcd run (E1 E2 | DIR) -o DIR: train, predict and, with --truth, score — the whole DC3DCD
// method in one command on the same data in memory.
#include <cstdio>

#include "eval/eval_report.h"
#include "network_commands.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void printPrediction(const PredictJobResult& r, const PredictOutputs& out);

void registerRun(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", moduleCommandDescription("run"));
  struct Opts {
    TrainCommandOptions train;
    std::string dir, txt;
  };
  auto o = std::make_shared<Opts>();
  addTrainOptions(cmd, o->train);
  cmd->add_option("-o,--out", o->dir, "Output folder: model.dc3dcd (+ checkpoint, log), clusters.las, clusters_stats.json, report.json")
      ->required();
  cmd->add_option("--txt", o->txt, "Also cluster_id one per line (epoch-2 file order)");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      applyTrainOverrides(o->train);
      TrainJobOptions& job = o->train.job;
      const ModelConfig config = job.settings.resolve();
      job.modelPath = outputPath(o->dir, "model.dc3dcd");
      ProgressBar bar("run");
      SubProgress prepare(bar, 0.0, 0.1), train(bar, 0.1, 0.9), predict(bar, 0.9, 1.0);
      TrainingData data = prepareTrainingData(epochPairsFromArguments(o->train.inputs), config, job.settings.features, prepare);
      const std::vector<std::vector<std::int32_t>> truth = readTruthPerTile(data, job.truth);
      const TrainJobResult trained = runTrainJob(data, job, train, printEpoch);
      std::printf("trained in %.1f s: %s\n", trained.trainSeconds, job.modelPath.c_str());
      ChangeSegmentationModel model = ChangeSegmentationModel::load(job.modelPath);
      const PredictOutputs out{outputPath(o->dir, "clusters.las"), o->txt, outputPath(o->dir, "clusters_stats.json")};
      const PredictJobResult predicted = runPredictJob(model, data, out, trained.record, predict);
      printPrediction(predicted, out);
      if (truth.empty()) return;
      EvalOptions eo;
      eo.clusters = config.network.clusters;
      eo.seed = job.settings.seed;
      const EvalReport report = evaluateClustering(predicted.tiles[0].cluster, truth[0], ClassSchema::load(job.truthSchema), eo);
      writeJsonFile(outputPath(o->dir, "report.json"), report.toJson());
      std::printf("\nDC3DCD (%s, K = %d, majority mapping on epoch 2 of %s)\n%s", backboneName(config.network.backbone).c_str(),
                  config.network.clusters, data.files[0].name.c_str(), report.table().c_str());
    });
  });
}

}  // namespace dc3dcd::cli
