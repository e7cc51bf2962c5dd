// dc3dcd demo: the README's main job on the embedded default data — simulate a labelled pair,
// inspect both epochs, write them as LAS and Urb3DCD PLY, compute the hand-crafted features, run
// the k-means baseline and score it against the simulated truth.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "eval/eval_report.h"
#include "io/cloud_io.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"
#include "workflow/simulate_job.h"

namespace dc3dcd::cli {

void registerDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "The main job on the embedded default data: simulate, inspect, features, k-means baseline, metrics");
  struct Opts {
    CitySimOptions sim;
    BaselineOptions baseline;
    std::string out = "demo";
  };
  auto o = std::make_shared<Opts>();
  addSimulationOptions(cmd, o->sim);
  cmd->add_option("--k", o->baseline.k, "Clusters of the k-means baseline")->capture_default_str()->check(CLI::Range(2, 65534));
  cmd->add_option("-o,--out", o->out, "Output folder")->capture_default_str();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      validateCitySimOptions(o->sim);
      ProgressBar bar("demo");
      SubProgress simStep(bar, 0.0, 0.3), baseStep(bar, 0.3, 0.95);
      SimulatedPair sim = simulateCityPair(o->sim, simStep);
      const SimulatedFiles files = writeSimulatedPair(sim, o->sim, o->out, simStep);
      std::printf("%s\n", sim.description.c_str());
      for (const std::string* f : {&files.epoch1Las, &files.epoch2Las})
        std::printf("\n%s", toText(inspectCloud(*f)).c_str());

      const std::vector<std::int32_t> truth = integerValues(sim.epoch2, attr::ChangeLabel);
      EpochPair pair(std::move(sim.epoch1), std::move(sim.epoch2), files.epoch1Las, files.epoch2Las);
      o->baseline.seed = o->sim.seed;
      const BaselineResult km = runKMeansBaseline(pair, o->baseline, baseStep);
      const std::string stem = "baseline_k" + std::to_string(o->baseline.k);
      attachRunRecord(pair.epoch2(), makeRunRecord("demo baseline", o->baseline.seed, km.config));
      writeEpochResult(pair.epoch2(), km.clusterOfPoint,
                       {outputPath(o->out, stem + ".las"), outputPath(o->out, stem + ".txt")}, bar);

      const EvalReport report = evaluateClustering(km.clusterOfPoint, truth, ClassSchema::urb3dcd(),
                                                   {o->baseline.k, true, o->sim.seed, {}});
      writeJsonFile(outputPath(o->out, stem + "_eval.json"), report.toJson());
      std::printf("\nk-means baseline on the hand-crafted features (K = %d, dl0 %.1f m, %zu points clustered; "
                  "features %.1f s, k-means %.1f s)\n%s",
                  o->baseline.k, o->baseline.dl0, km.clusteredPoints, km.featureSeconds, km.clusterSeconds,
                  report.table().c_str());
      std::printf("\nwrote %s/: epoch1.las epoch2.las pointCloud0.ply pointCloud1.ply truth_epoch2.txt %s.las %s.txt %s_eval.json\n",
                  o->out.c_str(), stem.c_str(), stem.c_str(), stem.c_str());
      bar.report(1.0, "done");
    });
  });
}

}  // namespace dc3dcd::cli
