// dc3dcd refine (SESSION | MAPPING.json CLUSTERS) -o refined.las: fine-tune the DC3DCD network on
// the analyst's names and give every point its own class (dl_workflow/refine_job.h).
#include <cstdio>

#include "dl_workflow/refine_job.h"
#include "network_commands.h"

namespace dc3dcd::cli {

void registerRefine(CLI::App& app) {
  auto* cmd = app.add_subcommand("refine", moduleCommandDescription("refine"));
  auto o = std::make_shared<RefineOptions>();
  auto prep = std::make_shared<PairPreparationOptions>();
  auto noWeights = std::make_shared<bool>(false);
  cmd->add_option("mapping", o->mapping, "A studio session, or a mapping JSON {\"schema\", \"mapping\"} with CLUSTERS")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("clusters", o->clusters, "The clusters file the mapping names (default: the session's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--model", o->model, "The DC3DCD model that made the clusters (default: the one their run record names)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--epoch1", o->epoch1, "Epoch 1 (default: the session's, or the clusters' run record's)")->check(CLI::ExistingFile);
  cmd->add_option("--epoch2", o->epoch2, "Epoch 2 (default: the session's, or the clusters' run record's)")->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->outPath, "The refined change map: epoch 2 with change_class, change_confidence, cluster_id (.las)");
  cmd->add_option("--txt", o->textPath, "change_class, one per line in epoch-2 file order");
  cmd->add_option("--report", o->reportPath,
                  "Report JSON: per-class points and areas, the comparison with the mapping (agreement, split clusters) "
                  "and, with --truth, the scores of both");
  cmd->add_option("--truth", o->truth, "Ground truth of epoch 2 for the scores (a labels file or an epoch-2 attribute); never trained on");
  cmd->add_option("--holdout", o->holdout, "Leave out this share of the named points, least confident (cluster_margin) first")
      ->capture_default_str()->check(CLI::Range(0.0, 0.95));
  cmd->add_flag("--no-margin-weights", *noWeights, "Every named point weighs the same (default: its cluster_margin)");
  cmd->add_option("--epochs", o->epochs, "Fine-tuning epochs")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--agreement-filter", o->filterConfidence,
                  "After half the epochs, a named point the network gives another class with at least this confidence "
                  "loses its name (0: off)")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--learning-rate", o->learningRate, "The fine-tuning's initial learning rate (0: the preset's)")
      ->capture_default_str()->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--seed", o->seed, "Random seed (cylinder draws, augmentation, dropout)")->capture_default_str();
  cmd->add_option("--save-model", o->modelOut, "Keep the refined model (a supervised model for predict; also .checkpoint, .log.csv/.jsonl)");
  cmd->add_flag("--resume", o->resume, "Continue from the --save-model checkpoint (same seed and options)");
  addPairPreparationOptions(cmd, *prep);
  cmd->callback([o, prep, noWeights] {
    exitCode() = runGuarded([&] {
      o->marginWeights = !*noWeights;
      o->preparation = resolvePairPreparation(*prep);
      ProgressBar bar("refine");
      const RefineResult r = runRefineJob(*o, bar, printEpoch);
      const nlohmann::json& c = r.report["refine"];
      std::printf("refined %zu epoch-2 points in %.1f s (training %.1f s, prediction %.1f s): %.1f %% of the %lld named "
                  "points keep the mapping's class, %lld clusters split\n",
                  r.code.size(), r.trainSeconds + r.predictSeconds, r.trainSeconds, r.predictSeconds, 100 * r.agreement,
                  (long long)c["named_points"].get<std::int64_t>(), (long long)c["split_clusters"].get<std::int64_t>());
      for (const nlohmann::json& k : c["classes"])
        std::printf("  %-20s mapping %10lld  refined %10lld points\n", k["name"].get<std::string>().c_str(),
                    (long long)k["mapping_points"].get<std::int64_t>(), (long long)k["refined_points"].get<std::int64_t>());
      auto miou = [](const nlohmann::json& e) {
        return e.contains("mIoU_ch") && e["mIoU_ch"].is_number() ? 100 * e["mIoU_ch"].get<double>() : -1.0;
      };
      if (r.report.contains("evaluation"))
        std::printf("against %s: mIoU_ch refined %.2f %% (all points), mapping %.2f %% (named points), refined on the "
                    "named points %.2f %%\n",
                    o->truth.c_str(), miou(r.report["evaluation"]), miou(c["mapping_evaluation"]),
                    miou(c["refined_evaluation_on_named_points"]));
      for (const std::string* f : {&o->outPath, &o->textPath, &o->reportPath, &o->modelOut})
        if (!f->empty()) std::printf("wrote %s\n", f->c_str());
    });
  });
}

}  // namespace dc3dcd::cli
