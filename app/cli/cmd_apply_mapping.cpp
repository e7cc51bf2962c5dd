// dc3dcd apply-mapping MAP.json CLUSTERS -o FINAL.las: the studio's export, headless. MAP is a
// mapping file ({"schema", "mapping"}) or a review session (which has both, and its inputs).
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "eval/binary_change.h"
#include "io/cloud_io.h"
#include "review/change_mapping.h"
#include "review/cluster_statistics.h"
#include "review/session_files.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"
#include "workflow/training_labels.h"

namespace dc3dcd::cli {

namespace {

// The session's inputs when MAP is a session file, found as the studio and refine find them
// (review/session_files.h); empty otherwise.
ReviewInputs sessionInputs(const std::string& mapPath) {
  if (!isSessionFile(mapPath)) return {"", "", "", ""};
  return locatedInputs(ReviewSession::load(mapPath));
}

}  // namespace

void registerApplyMapping(CLI::App& app) {
  auto* cmd = app.add_subcommand("apply-mapping",
                                 "Name the clusters with a mapping (or a review session): the change map as LAS with change_class");
  struct Opts {
    std::string map, clusters, out, epoch2, attribute = attr::ClusterId, report, mappingOut, truth, truthAttr, schema;
    bool classification = false, allowUnassigned = false, json = false, binary = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("map", o->map, "Mapping JSON {\"schema\", \"mapping\": {\"<cluster id>\": class}}, or a session file")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("clusters", o->clusters, "Epoch 2 with cluster_id (baseline/predict output), or a column of "
                                           "cluster ids with --epoch2 (default: the session's)")->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "The change map: a copy of epoch 2 with change_class and cluster_id (.las)")->required();
  cmd->add_option("--epoch2", o->epoch2, "The cloud to write when CLUSTERS is a column of ids")->check(CLI::ExistingFile);
  cmd->add_option("--cluster-attribute", o->attribute, "Attribute of CLUSTERS holding the ids")->capture_default_str();
  cmd->add_flag("--classification", o->classification, "Also rewrite classification to the schema's LAS codes");
  cmd->add_flag("--allow-unassigned", o->allowUnassigned, "Write unnamed clusters as change_class 255 instead of failing");
  cmd->add_option("--report", o->report, "Report JSON: per-class points and plan areas (and scores with --truth)");
  cmd->add_option("--mapping-out", o->mappingOut, "Also write the mapping as {\"schema\", \"mapping\"} JSON");
  cmd->add_option("--truth", o->truth, "Ground truth of epoch 2: a text column or a cloud with label_ch")->check(CLI::ExistingFile);
  cmd->add_option("--truth-attribute", o->truthAttr, "Attribute of a --truth cloud (default label_ch, ...)");
  cmd->add_option("--schema", o->schema, "Class schema (urb3dcd, ahn, FILE.json) instead of the mapping's");
  cmd->add_flag("--binary", o->binary,
                "With --truth: also the binary scores (every change class collapsed to changed): mAcc, IoU unchanged, "
                "IoU changed");
  cmd->add_flag("--json", o->json, "Print the report as JSON");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("apply-mapping");
      SubProgress reading(bar, 0.0, 0.4), writing(bar, 0.4, 1.0);
      std::optional<ClassSchema> schema;
      if (!o->schema.empty()) schema = ClassSchema::load(o->schema);
      const ChangeMapping mapping = readChangeMapping(o->map, schema);
      const ReviewInputs session = sessionInputs(o->map);
      std::string clustersPath = o->clusters.empty() ? session.clusters : o->clusters;
      if (clustersPath.empty()) throw UsageError("apply-mapping: give CLUSTERS (MAP is not a session with inputs)");
      if (o->clusters.empty() && !session.clustersAttribute.empty()) o->attribute = session.clustersAttribute;

      PointCloud epoch2;
      std::vector<std::int32_t> clusters;
      if (isValueColumnFile(clustersPath)) {
        const std::string e2 = !o->epoch2.empty() ? o->epoch2 : session.epoch2;
        if (e2.empty()) throw UsageError(clustersPath + ": a column of cluster ids: give the epoch-2 cloud with --epoch2");
        clusters = readPerPointValues(clustersPath);
        epoch2 = readCloud(e2, reading);
        if (clusters.size() != epoch2.size())
          throwFileError(clustersPath, std::to_string(clusters.size()) + " cluster ids, but " + e2 + " has " +
                                           std::to_string(epoch2.size()) + " points");
      } else if (!o->epoch2.empty()) {
        clusters = clusterIdsIn(readCloud(clustersPath), clustersPath, o->attribute);
        epoch2 = readCloud(o->epoch2, reading);
        if (clusters.size() != epoch2.size())
          throwFileError(clustersPath, std::to_string(clusters.size()) + " points, but " + o->epoch2 + " has " +
                                           std::to_string(epoch2.size()));
      } else {
        epoch2 = readCloud(clustersPath, reading);
        clusters = clusterIdsIn(epoch2, clustersPath, o->attribute);
      }

      ChangeMapExportOptions x;
      x.lasPath = o->out;
      x.reportPath = o->report;
      x.mappingPath = o->mappingOut;
      x.rewriteClassification = o->classification;
      x.allowUnassigned = o->allowUnassigned;
      x.mappingName = o->map;
      x.config = {{"map", o->map}, {"clusters", clustersPath}, {"epoch2", o->epoch2}};
      if (!o->truth.empty()) {
        x.truth = readPerPointValues(o->truth, o->truthAttr);
        x.truthName = o->truth;
        x.config["truth"] = o->truth;
      }
      if (o->binary && o->truth.empty()) throw UsageError("apply-mapping: --binary scores against --truth: give it");
      x.binary = o->binary;
      const ChangeMapExportResult r = exportChangeMap(std::move(epoch2), clusters, mapping, x, writing);
      if (o->json) {
        std::printf("%s\n", r.report.dump().c_str());
        return;
      }
      std::printf("change map %s: %zu points, %d of %d clusters named, %lld points unassigned\n", o->out.c_str(),
                  clusters.size(), r.report["named_clusters"].get<int>(), r.report["clusters"].get<int>(),
                  (long long)r.unassignedPoints);
      for (int c = 0; c < mapping.schema.size(); ++c)
        std::printf("  %-20s %10lld points %12.0f m2\n", mapping.schema.names[std::size_t(c)].c_str(),
                    (long long)r.pointsPerClass[std::size_t(c)], r.planAreaPerClass[std::size_t(c)]);
      if (r.report.contains("evaluation") && r.report["evaluation"].contains("mIoU_ch") &&
          r.report["evaluation"]["mIoU_ch"].is_number())
        std::printf("against %s: mIoU_ch %.2f%%, OA %.2f%%\n", o->truth.c_str(),
                    100 * r.report["evaluation"]["mIoU_ch"].get<double>(),
                    100 * r.report["evaluation"]["OA"].get<double>());
      if (r.report.contains("evaluation") && r.report["evaluation"].contains("binary"))
        std::printf("%s\n", binaryScoresLine(r.report["evaluation"]["binary"]).c_str());
    });
  });
}

}  // namespace dc3dcd::cli
