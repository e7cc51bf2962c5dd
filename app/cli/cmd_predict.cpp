// dc3dcd predict MODEL E1 E2: a DC3DCD cluster for every epoch-2 point (overlapping grid
// cylinders, summed log-probabilities), its confidence, and the per-cluster statistics.
#include <cstdio>

#include "network_commands.h"
#include "nn/change_segmentation_model.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void printPrediction(const PredictJobResult& r, const PredictOutputs& out) {
  const RawPrediction& p = r.tiles[0];
  std::printf("predicted %zu epoch-2 points into %zu non-empty clusters in %.1f s (statistics %.1f s); "
              "%zu points outside every prediction cylinder (flagged covered = 0)\n",
              p.cluster.size(), r.stats["clusters"].size(), r.predictSeconds, r.statsSeconds, p.uncoveredPoints);
  for (const std::string* f : {&out.cloudPath, &out.textPath, &out.statsPath})
    if (!f->empty()) std::printf("wrote %s\n", f->c_str());
}

void registerPredict(CLI::App& app) {
  auto* cmd = app.add_subcommand("predict", moduleCommandDescription("predict"));
  struct Opts {
    std::string model, e1, e2;
    PredictOutputs out;
    float gridSpacing = 0;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("model", o->model, "A model written by dc3dcd train")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch1", o->e1, "First epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->e2, "Second epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out.cloudPath, "Copy of epoch 2 with cluster_id, cluster_margin, covered: .las .ply .txt");
  cmd->add_option("--txt", o->out.textPath, "cluster_id, one per line in epoch-2 file order");
  cmd->add_option("--stats", o->out.statsPath, "Per-cluster statistics (JSON)");
  cmd->add_option("--grid-spacing", o->gridSpacing,
                  "Spacing of the prediction cylinders, m (default: the model's; smaller = more votes per point)")
      ->check(CLI::PositiveNumber);
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      if (o->out.cloudPath.empty() && o->out.textPath.empty() && o->out.statsPath.empty())
        throw UsageError("predict: give -o FILE, --txt FILE and/or --stats FILE");
      ProgressBar bar("predict");
      ChangeSegmentationModel model = ChangeSegmentationModel::load(o->model);
      SubProgress prepare(bar, 0.0, 0.3), predict(bar, 0.3, 1.0);
      ModelConfig grid = model.config();  // the weights do not depend on the grid of the passes
      if (o->gridSpacing > 0) grid.data.gridSpacing = o->gridSpacing;
      TrainingData data = prepareTrainingData({PairFiles{o->e1, o->e2, "epoch pair"}}, grid, {}, prepare);
      const nlohmann::json record =
          makeRunRecord("predict", model.seed(), {{"model", o->model}, {"epoch1", o->e1}, {"epoch2", o->e2},
                                                  {"grid_spacing_m", grid.data.gridSpacing}, {"config", nlohmann::json::parse(model.config().toJson())}});
      printPrediction(runPredictJob(model, data, o->out, record, predict), o->out);
    });
  });
}

}  // namespace dc3dcd::cli
