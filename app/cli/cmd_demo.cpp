// dc3dcd demo: the README's main job on the embedded default data — simulate a labelled pair,
// inspect both epochs, write them as LAS and Urb3DCD PLY, compute the hand-crafted features, run
// the k-means baseline, train DC3DCD and predict at the same K, score both against the simulated
// truth side by side, and export the change map named by the majority mapping (the stand-in for
// the analyst that the studio replaces).
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "network_commands.h"
#include "eval/eval_report.h"
#include "io/cloud_io.h"
#include "workflow/baseline_job.h"
#include "workflow/change_map_export.h"
#include "dl_workflow/dc3dcd_job.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"
#include "workflow/simulate_job.h"

namespace dc3dcd::cli {

namespace {

std::string percent(double v) {
  char b[16];
  std::snprintf(b, sizeof b, std::isfinite(v) ? "%6.2f" : "     -", 100 * v);
  return b;
}

// Per-class IoU and the summary scores of both methods, one row per class.
void printComparison(const EvalReport& km, const EvalReport& dc, int k) {
  std::printf("\n%-22s %14s %14s   (IoU %%, majority mapping, K = %d)\n", "class", "k-means", "DC3DCD", k);
  for (int c = 0; c < km.schema.size(); ++c)
    std::printf("%-22s %14s %14s\n", km.schema.names[std::size_t(c)].c_str(), percent(km.metrics.iou[std::size_t(c)]).c_str(),
                percent(dc.metrics.iou[std::size_t(c)]).c_str());
  std::printf("%-22s %14s %14s\n", "mIoU_ch", percent(km.metrics.mIoUChange).c_str(), percent(dc.metrics.mIoUChange).c_str());
  std::printf("%-22s %14s %14s\n", "mAcc", percent(km.metrics.mAcc).c_str(), percent(dc.metrics.mAcc).c_str());
  std::printf("%-22s %14s %14s\n", "OA", percent(km.metrics.overallAccuracy).c_str(),
              percent(dc.metrics.overallAccuracy).c_str());
  std::printf("%-22s %14.4f %14.4f\n", "NMI (class-balanced)", km.nmi, dc.nmi);
}

// The majority mapping of a report as the analyst's cluster → class-code decisions.
ChangeMapping mappingOf(const EvalReport& report) {
  ChangeMapping m;
  m.schema = report.schema;
  for (std::size_t k = 0; k < report.mapping.size(); ++k)
    if (report.clusters.sizes.at(k) > 0) m.classOfCluster[std::int32_t(k)] = report.schema.ids[std::size_t(report.mapping[k])];
  return m;
}

}  // namespace

void registerDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", moduleCommandDescription("demo"));
  struct Opts {
    SimulationOptions sim;
    BaselineOptions baseline;
    TrainSettings train;
    int epochs = 0;
    std::string out = "demo";
  };
  auto o = std::make_shared<Opts>();
  o->baseline.k = 1000;
  addSimulationOptions(cmd, o->sim);
  cmd->add_option("--k", o->baseline.k, "Clusters of both k-means and DC3DCD (the paper: 1000)")
      ->capture_default_str()->check(CLI::Range(2, 65534));
  cmd->add_option("--preset", o->train.preset, "DC3DCD preset (cpu: about 5 minutes on 2 cores)")->capture_default_str();
  cmd->add_option("--epochs", o->epochs, "DC3DCD epochs (default: the preset's)")->check(CLI::Range(1, 100000));
  cmd->add_option("-o,--out", o->out, "Output folder")->capture_default_str();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const CitySimOptions simOptions = o->sim.resolve();
      validateCitySimOptions(simOptions);
      ProgressBar bar("demo");
      SubProgress simStep(bar, 0.0, 0.05), baseStep(bar, 0.05, 0.1), prepStep(bar, 0.1, 0.11),
          trainStep(bar, 0.11, 0.97), predictStep(bar, 0.97, 1.0);
      SimulatedPair sim = simulateCityPair(simOptions, simStep);
      const SimulatedFiles files = writeSimulatedPair(sim, o->out, simStep);
      std::printf("%s\n", sim.description.c_str());
      for (const std::string* f : {&files.epoch1Las, &files.epoch2Las})
        std::printf("\n%s", toText(inspectCloud(*f)).c_str());
      std::fflush(stdout);

      // 1. The k-means baseline on the hand-crafted features.
      const std::vector<std::int32_t> truth = integerValues(sim.epoch2, attr::ChangeLabel);
      EpochPair pair(std::move(sim.epoch1), std::move(sim.epoch2), files.epoch1Las, files.epoch2Las);
      o->baseline.seed = simOptions.seed;
      const BaselineResult km = runKMeansBaseline(pair, o->baseline, baseStep);
      const std::string stem = "baseline_k" + std::to_string(o->baseline.k);
      attachRunRecord(pair.epoch2(), makeRunRecord("demo baseline", o->baseline.seed, km.config));
      writeEpochResult(pair.epoch2(), km.clusterOfPoint,
                       {outputPath(o->out, stem + ".las"), outputPath(o->out, stem + ".txt")}, bar);
      const ClassSchema schema = ClassSchema::urb3dcd();
      const EvalOptions eo{o->baseline.k, true, simOptions.seed, {}};
      const EvalReport kmReport = evaluateClustering(km.clusterOfPoint, truth, schema, eo);
      writeJsonFile(outputPath(o->out, stem + "_eval.json"), kmReport.toJson());
      std::printf("\nk-means baseline (K = %d, %zu dl0 points clustered): features %.1f s, k-means %.1f s\n",
                  o->baseline.k, km.clusteredPoints, km.featureSeconds, km.clusterSeconds);

      // 2. DC3DCD at the same K, on the same pair (its features are reused).
      TrainJobOptions job;
      job.settings = o->train;
      job.settings.clusters = o->baseline.k;
      if (o->epochs) job.settings.epochs = o->epochs;
      job.settings.seed = simOptions.seed;
      job.modelPath = outputPath(o->out, "model.dc3dcd");
      const ModelConfig config = job.settings.resolve();
      std::printf("DC3DCD training: preset %s, %s, K = %d, %d epochs of %d cylinders, seed %llu\n", config.name.c_str(),
                  backboneName(config.network.backbone).c_str(), config.network.clusters, config.training.epochs,
                  config.data.samplesPerEpoch, (unsigned long long)job.settings.seed);
      std::fflush(stdout);
      std::vector<EpochPair> pairs;
      pairs.push_back(std::move(pair));
      TrainingData data = trainingDataFromPairs(std::move(pairs), {PairFiles{files.epoch1Las, files.epoch2Las, "demo"}},
                                                config, job.settings.features, prepStep);
      const TrainJobResult trained = runTrainJob(data, job, trainStep, printEpoch);
      const PredictOutputs out{outputPath(o->out, "clusters.las"), outputPath(o->out, "clusters.txt"),
                               outputPath(o->out, "clusters_stats.json")};
      ChangeSegmentationModel model = ChangeSegmentationModel::load(job.modelPath);
      const PredictJobResult predicted = runPredictJob(model, data, out, trained.record, predictStep);
      const EvalReport dcReport = evaluateClustering(predicted.tiles[0].cluster, truth, schema, eo);
      writeJsonFile(outputPath(o->out, "dc3dcd_eval.json"), dcReport.toJson());
      std::printf("DC3DCD: trained in %.1f s, predicted in %.1f s\n", trained.trainSeconds, predicted.predictSeconds);
      printComparison(kmReport, dcReport, o->baseline.k);

      // 3. The change map, named by the majority mapping (what an analyst does in the studio).
      ChangeMapExportOptions ex;
      ex.lasPath = outputPath(o->out, "change_map.las");
      ex.mappingPath = outputPath(o->out, "mapping.json");
      ex.reportPath = outputPath(o->out, "change_report.json");
      ex.truth = truth;
      ex.command = "demo";
      ex.config = trained.record;
      exportChangeMap(data.pairs[0].epoch2(), predicted.tiles[0].cluster, mappingOf(dcReport), ex);
      std::printf("\nwrote %s/: epoch1.las epoch2.las pointCloud0.ply pointCloud1.ply truth_epoch2.txt %s.las %s.txt "
                  "model.dc3dcd (+ .log.csv) clusters.las clusters.txt clusters_stats.json dc3dcd_eval.json "
                  "change_map.las mapping.json change_report.json\n",
                  o->out.c_str(), stem.c_str(), stem.c_str());
      std::printf("name the clusters yourself: dc3dcd-studio %s %s --clusters %s\n", files.epoch1Las.c_str(),
                  files.epoch2Las.c_str(), out.cloudPath.c_str());
      bar.report(1.0, "done");
    });
  });
}

}  // namespace dc3dcd::cli
