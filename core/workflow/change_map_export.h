// Export of a named change map: the one code path behind the studio's Ctrl+E and `dc3dcd
// apply-mapping`. Epoch 2 is written as LAS with every original attribute, VLR, scale and offset
// kept (the LAS writer's round trip), plus `change_class` (extra bytes, uint8: the class code of
// the point's cluster, 255 = unassigned) and `cluster_id`; optionally `classification` rewritten
// to the schema's LAS codes (the writer moves to LAS 1.4 PF 6+ when a code is above 31). Beside
// it, optionally, the mapping JSON and a report (per-class points and plan areas, and the
// confusion matrix and scores when a ground truth is given). Every file is written atomically and
// carries the run record (a VLR in the LAS, "run" in the JSON files).
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "io/las.h"
#include "review/change_mapping.h"
#include "review/cluster_statistics.h"

namespace dc3dcd {

struct ChangeMapExportOptions {
  std::string lasPath;           // the change map (required; .las)
  std::string mappingPath;       // {"schema", "mapping"} JSON; empty: not written
  std::string reportPath;        // report JSON; empty: not written
  // Rewrite `classification` to the schema's LAS codes. Points of unnamed clusters (with
  // allowUnassigned) and unclustered points keep their original classification.
  bool rewriteClassification = false;
  // false: unnamed clusters block the export (Error saying how many and which); true: their
  // points get change_class 255.
  bool allowUnassigned = false;
  // Per-point ground-truth label ids (schema ids), or empty; named `truthName` in messages.
  std::vector<std::int32_t> truth;
  std::string truthName = "ground truth";
  // With a truth: also the binary scores (every change class collapsed to "changed", the classes
  // of the map likewise; eval/binary_change.h) under the report's "evaluation"/"binary".
  bool binary = false;
  std::string mappingName = "mapping";    // the mapping's file (or "session"), in messages
  std::string command = "apply-mapping";  // recorded in the run record
  nlohmann::json config = nlohmann::json::object();  // recorded in the run record
  double cellSize = 1.0;                  // plan-area cells of the report, m
};

struct ChangeMapExportResult {
  std::vector<std::int64_t> pointsPerClass;   // per schema class index
  std::vector<double> planAreaPerClass;       // m², per schema class index
  std::int64_t unassignedPoints = 0;          // points of unnamed clusters and unclustered points
  std::vector<std::int32_t> unnamedClusters;  // cluster ids present in the data with no class
  nlohmann::json report;                      // what reportPath receives
};

// The optional per-point columns of a change map.
struct ClassMapColumns {
  std::vector<std::int32_t> clusters;  // cluster_id (empty: not written)
  std::vector<float> confidence;       // change_confidence in [0, 1] (empty: not written)
};

// `epoch2` is the cloud written (taken by value: the studio passes a copy, the CLI moves it);
// `clusterOfPoint[i]` the cluster of point i (< 0: none). Throws Error on a length mismatch, a
// class code that does not fit change_class (0..254), unnamed clusters without allowUnassigned,
// a truth of the wrong length or with labels outside the schema; nothing is written then.
ChangeMapExportResult exportChangeMap(PointCloud epoch2, const std::vector<std::int32_t>& clusterOfPoint,
                                      const ChangeMapping& mapping, const ChangeMapExportOptions& options,
                                      Progress& progress = noProgress());

// The change map of a per-point classifier (a supervised model, refine, the random forest): every
// point has its own class code (`codeOfPoint`, kUnassigned → 255), not its cluster's. Written as
// exportChangeMap writes (change_class, classification on request, the run record), with the
// optional columns, and the same report (per-class points and plan areas, the scores of these
// classes with a truth) plus the keys of `report`. options.mappingPath is not used; an empty
// lasPath writes no cloud (the report only).
ChangeMapExportResult exportClassMap(PointCloud epoch2, const std::vector<int>& codeOfPoint, const ClassSchema& schema,
                                     const ClassMapColumns& columns, const ChangeMapExportOptions& options,
                                     const nlohmann::json& report = nlohmann::json::object(),
                                     Progress& progress = noProgress());

// exportClassMap's map written from parts of epoch 2 as they come (a tile predicted cell by cell):
// part point k goes to point at[k] of the LAS/LAZ file (LasPartsWriter, `planned` the whole
// cloud's content), so the cloud is byte for byte exportClassMap's of the whole, and the report's
// per-class points and plan areas are the whole's, while one part is held. No truth (the scores
// need every point at once). Nothing is written before commit().
class ClassMapParts {
 public:
  ClassMapParts(const ClassSchema& schema, const ChangeMapExportOptions& options, const LasContent& planned);
  ~ClassMapParts();
  void add(PointCloud part, const std::vector<int>& codeOfPoint, const ClassMapColumns& columns,
           const std::vector<std::uint32_t>& at);
  // `report`: keys the report gets besides the map's (as exportClassMap's `report`).
  ChangeMapExportResult commit(const nlohmann::json& report = nlohmann::json::object(), Progress& progress = noProgress());

 private:
  ClassSchema schema_;
  ChangeMapExportOptions options_;
  LasContent planned_;
  OccupiedPlanCells cells_;
  nlohmann::json record_;
  ChangeMapExportResult result_;
  std::size_t points_ = 0;
  std::unique_ptr<LasPartsWriter> cloud_;
};

}  // namespace dc3dcd
