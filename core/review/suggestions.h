// A suggested change class per cluster (or group), with a confidence, so that the analyst mostly
// confirms (Enter) instead of choosing. Two sources:
// - Rules (before anything is named): a prior from the cluster's statistics for the classes of
//   Urb3DCD (found in the schema by name, case-insensitive: "Unchanged", "New building",
//   "Demolition", "New vegetation", "Vegetation growth", "Missing vegetation", "Mobile objects";
//   a schema without them gets no rule suggestion): mean height change, share without an epoch-1
//   neighbour, planarity / verticality / normalised height from the mean features when present.
//   Confidence of a rule is modest (<= 0.6): it is a guess from a handful of numbers.
// - Named clusters (as soon as some are named): the 5 nearest named clusters in the standardised
//   statistics space (DescriptorScaling, the tree's space), each vote weighted by
//   1 / (distance + 0.1 · spacing), spacing = the median nearest-neighbour distance between the
//   table's clusters; a class's score = its share of the votes × closeness, closeness =
//   1 / (1 + d_nearest / spacing). The rule's vote joins with weight (1 − closeness): far from
//   every named cluster the prior still speaks, and a class nobody named yet can be suggested.
// Pure functions of (table, schema, mapping): same state → same suggestions.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "eval/class_schema.h"
#include "review/cluster_statistics.h"

namespace dc3dcd {

struct Suggestion {
  enum class Source { None, Rules, NamedClusters };
  int classCode = -1;        // kUnassigned (-1) with Source::None
  double confidence = 0;     // in [0, 1]
  Source source = Source::None;
};

class Suggester {
 public:
  Suggester() = default;
  // The table's statistics space is standardised once here.
  Suggester(const ClusterStatsTable& table, const ClassSchema& schema);

  // Suggestion for one row of statistics (a cluster's, or a group's points-weighted mean: see
  // groupStats), given the named clusters (cluster id → class code; ids of the table).
  Suggestion suggest(const ClusterStats& row, const std::map<std::int32_t, int>& named) const;
  // The rule prior alone.
  Suggestion rule(const ClusterStats& row) const;

 private:
  ClassSchema schema_;
  std::vector<std::int32_t> ids_;
  std::vector<std::int64_t> points_;
  DescriptorScaling scaling_;
  std::vector<float> space_;  // standardised rows, ids_ order
  int dims_ = 0;
  double spacing_ = 1;  // median nearest-neighbour distance among the table's rows
};

// The points-weighted mean statistics of several clusters (a group): points and plan area summed,
// means weighted by points, bounds united. `members` must be rows of `table`.
ClusterStats groupStats(const ClusterStatsTable& table, const std::vector<std::int32_t>& members);

}  // namespace dc3dcd
