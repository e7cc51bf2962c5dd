// dc3dcd eval --pred FILE --truth FILE: majority mapping cluster → class and the paper's metrics.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "eval/eval_report.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void registerEval(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Map clusters to classes by majority vote against ground truth and print the metrics");
  struct Opts {
    std::string pred, truth, classes = "urb3dcd", predAttr, truthAttr, reportJson;
    EvalOptions eval;
    bool json = false, allPointsNmi = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--pred", o->pred, "Cluster ids: a text column, or a cloud with cluster_id")->required()->check(CLI::ExistingFile);
  cmd->add_option("--truth", o->truth, "Truth labels: a text column, or a cloud with label_ch")->required()->check(CLI::ExistingFile);
  cmd->add_option("--classes", o->classes, "Class schema: urb3dcd, ahn, or a JSON file")->capture_default_str();
  cmd->add_option("--pred-attribute", o->predAttr, "Attribute of a --pred cloud (default cluster_id, ...)");
  cmd->add_option("--truth-attribute", o->truthAttr, "Attribute of a --truth cloud (default label_ch, ...)");
  cmd->add_option("--k", o->eval.clusters, "Number of clusters K (default: 1 + the largest id)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--nmi-all-points", o->allPointsNmi, "NMI on every point instead of a class-balanced subsample");
  cmd->add_option("--seed", o->eval.seed, "Seed of the class-balanced NMI subsample")->capture_default_str();
  cmd->add_flag("--json", o->json, "Print the report as JSON");
  cmd->add_option("--report", o->reportJson, "Also write the JSON report to this file");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const std::vector<std::int32_t> pred = readPerPointValues(o->pred, o->predAttr.empty() ? "cluster_id" : o->predAttr);
      const std::vector<std::int32_t> truth = readPerPointValues(o->truth, o->truthAttr);
      if (pred.size() != truth.size())
        throw Error(o->pred + ": " + std::to_string(pred.size()) + " predictions, but " + o->truth + " has " +
                    std::to_string(truth.size()) + " labels");
      o->eval.classBalancedNmi = !o->allPointsNmi;
      const EvalReport report = evaluateClustering(pred, truth, ClassSchema::load(o->classes), o->eval);
      nlohmann::json j = report.toJson();
      j["run"] = makeRunRecord("eval", o->eval.seed, {{"pred", o->pred}, {"truth", o->truth}, {"classes", o->classes}});
      if (!o->reportJson.empty()) writeJsonFile(o->reportJson, j);
      if (o->json) std::printf("%s\n", j.dump().c_str());
      else std::printf("%s", report.table().c_str());
    });
  });
}

}  // namespace dc3dcd::cli
