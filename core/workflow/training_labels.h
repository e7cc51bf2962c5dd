// The truth a supervised step learns from (`train --supervised LABELS`, `baseline --method rf
// --labels LABELS`, `refine`): always explicit — named on the command line or held by the
// analyst's session, never a monitoring score. LABELS is, in this order of recognition:
//   - a session file (JSON, "format": "dc3dcd-session"): the analyst's names over the session's
//     clusters file (its splits applied); unnamed clusters have no label;
//   - a mapping JSON {"schema", "mapping": {"<cluster id>": class}} with its clusters file
//     (LabelOptions::clusters: a cloud with cluster_id, or a column of ids);
//   - a file of per-point class ids, one per epoch-2 point (a text column, or a cloud's label_ch,
//     change_class or classification: readPerPointValues), for one pair;
//   - a directory of per-tile label files (<tile>.txt or clouds, as --truth DIR), for tiles;
//   - else the name of an epoch-2 attribute holding class ids (label_ch).
// Class ids are those of the schema (--classes; a session or mapping brings its own); 255, the
// change maps' "unassigned", and -1 mean "no label"; any other id outside the schema is an Error
// naming the file, the point and the schema's ids.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "eval/class_schema.h"
#include "review/change_mapping.h"
#include "review/session_files.h"  // isSessionFile, locateSessionInput
#include "workflow/tile_files.h"

namespace dc3dcd {

struct LabelOptions {
  std::string labels;              // LABELS (see above)
  std::string clusters;            // the clusters file of a mapping JSON (a session names its own)
  std::string clustersAttribute = "cluster_id";
  std::string schema = "urb3dcd";  // the schema of class-id labels (--classes)
};

// One tile's labels, per raw epoch-2 point.
struct PointLabels {
  std::vector<std::int32_t> classIndex;  // class index of the schema, -1 = no label
  // From named clusters only: the point's cluster id and its cluster_margin (NaN where the
  // clusters file has none for it, empty when it has no cluster_margin at all).
  std::vector<std::int32_t> cluster;
  std::vector<float> margin;
};

struct TrainingLabels {
  ClassSchema schema;
  std::vector<PointLabels> tiles;       // one per pair, in order
  std::optional<ChangeMapping> mapping; // the analyst's names, when the labels come from them
  std::string kind;                     // "labels-file", "labels-dir", "attribute", "mapping", "session"
  std::string source;                   // what to show: the file or attribute, and counts
  nlohmann::json record;                // for run records: kind, path, schema, labelled points
  std::int64_t labelledPoints() const;
  // Per class index, the labelled points of all tiles.
  std::vector<std::int64_t> pointsPerClass() const;
};

// Reads LABELS for `pairs` (epoch 2 of each, in the order of `files`). Throws UsageError for a
// form that does not fit (a labels file for several tiles, a mapping without its clusters file),
// Error naming the file on bad content (wrong point count, unknown class id, no label at all).
TrainingLabels readTrainingLabels(const LabelOptions& options, const std::vector<PairFiles>& files,
                                  const std::vector<const EpochPair*>& pairs);

// True when `path` is a text file whose first data line holds one value: a column of per-point
// values (cluster ids, labels), not a cloud.
bool isValueColumnFile(const std::string& path);

// The cluster ids of a cloud's `attribute` (cluster_id: its no-data value and negative ids as -1,
// clusterIdsOf); throws Error naming `path` when the cloud has no such attribute.
std::vector<std::int32_t> clusterIdsIn(const PointCloud& cloud, const std::string& path, const std::string& attribute);

}  // namespace dc3dcd
