// dc3dcd eval --pred (FILE | DIR) --truth (FILE | DIR): majority mapping cluster → class and the
// paper's metrics. Directories are tiles, matched by name, scored as ONE cumulative confusion
// matrix under one mapping fitted on all of them (eval/tile_eval.h).
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "eval/binary_change.h"
#include "eval/tile_eval.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"
#include "workflow/tile_files.h"

namespace dc3dcd::cli {

void registerEval(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "Map clusters to classes by majority vote against ground truth and print the metrics "
                                              "(two directories of tiles: one cumulative confusion matrix)");
  struct Opts {
    std::string pred, truth, classes = "urb3dcd", predAttr, truthAttr, reportJson;
    EvalOptions eval;
    bool json = false, allPointsNmi = false, binary = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--pred", o->pred,
                  "Cluster ids: a text column, or a cloud with cluster_id; or a directory of per-tile files "
                  "(<tile>.txt or <tile>.las, as predict DIR writes)")
      ->required()->check(CLI::ExistingPath);
  cmd->add_option("--truth", o->truth,
                  "Truth labels: a text column, or a cloud with label_ch; with --pred DIR, a directory of pairs "
                  "(each tile's epoch 2) or of per-tile text files <tile>.txt")
      ->required()->check(CLI::ExistingPath);
  cmd->add_option("--classes", o->classes, "Class schema: urb3dcd, ahn, or a JSON file")->capture_default_str();
  cmd->add_option("--pred-attribute", o->predAttr, "Attribute of a --pred cloud (default cluster_id, ...)");
  cmd->add_option("--truth-attribute", o->truthAttr, "Attribute of a --truth cloud (default label_ch, ...)");
  cmd->add_option("--k", o->eval.clusters, "Number of clusters K (default: 1 + the largest id)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--nmi-all-points", o->allPointsNmi, "NMI on every point instead of a class-balanced subsample");
  cmd->add_option("--seed", o->eval.seed, "Seed of the class-balanced NMI subsample")->capture_default_str();
  cmd->add_flag("--binary", o->binary,
                "Binary change (the paper's AHN experiment): truth collapsed to unchanged / changed, clusters mapped "
                "onto those two by majority; mAcc, IoU unchanged, IoU changed");
  cmd->add_flag("--json", o->json, "Print the report as JSON");
  cmd->add_option("--report", o->reportJson, "Also write the JSON report to this file");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const bool predTiles = std::filesystem::is_directory(o->pred), truthTiles = std::filesystem::is_directory(o->truth);
      if (predTiles != truthTiles)
        throw UsageError("eval: --pred and --truth are both files or both directories of tiles (" + o->pred + ", " +
                         o->truth + ")");
      const std::string predAttr = o->predAttr.empty() ? "cluster_id" : o->predAttr;
      std::vector<TileLabels> tiles;
      if (predTiles) {
        tiles = readTileLabels(o->pred, o->truth, predAttr, o->truthAttr);
      } else {
        tiles.push_back({o->pred, readPerPointValues(o->pred, predAttr), readPerPointValues(o->truth, o->truthAttr)});
        if (tiles[0].clusters.size() != tiles[0].truthIds.size())
          throw Error(o->pred + ": " + std::to_string(tiles[0].clusters.size()) + " predictions, but " + o->truth +
                      " has " + std::to_string(tiles[0].truthIds.size()) + " labels");
      }
      o->eval.classBalancedNmi = !o->allPointsNmi;
      ClassSchema schema = ClassSchema::load(o->classes);
      if (o->binary) {
        for (TileLabels& t : tiles) t.truthIds = binaryIds(t.truthIds, schema, o->truth.c_str());
        schema = binarySchema();
      }
      const TiledEvalReport report = evaluateTiles(std::move(tiles), schema, o->eval);
      nlohmann::json j = predTiles ? report.toJson() : report.cumulative.toJson();
      if (o->binary) j["binary"] = binaryScores(report.cumulative);
      j["run"] = makeRunRecord("eval", o->eval.seed, {{"pred", o->pred}, {"truth", o->truth}, {"classes", o->classes}});
      if (!o->reportJson.empty()) writeJsonFile(o->reportJson, j);
      if (o->json) std::printf("%s\n", j.dump().c_str());
      else std::printf("%s", report.table().c_str());
      if (o->binary && !o->json) std::printf("%s\n", binaryScoresLine(j["binary"]).c_str());
    });
  });
}

}  // namespace dc3dcd::cli
