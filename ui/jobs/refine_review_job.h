// Refine from my names, in the studio (Review > Refine from my names, Ctrl+R): the CLI's `refine
// SESSION` (dl_workflow/refine_job.h) on the session's saved file, then the refined map as a
// second session the analyst keeps reviewing: the session's clusters cut by the refined classes
// (review/class_map_clusters.h), each part named with its class, so the new session draws the
// refined map, a cluster refine split shows as several, and every name stays open to change. The
// first session is left as it was. Files, numbered so that no earlier refine is overwritten
// (<session stem>.refined-N): .las (the refined change map, as `refine -o`), .report.json,
// .dc3dcd (the fine-tuned model: `dc3dcd predict` applies it to other tiles), .clusters.las (the
// new session's cluster ids with the refined network's cluster_margin, so that refining the second
// session weighs and can hold out as the first) and .session.json. No Torch header here (plain structs only).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/progress.h"
#include "jobs/studio_jobs.h"
#include "review/review_session.h"
#include "train/epoch_record.h"

namespace dc3dcd::ui {

struct RefineRequest {
  std::string sessionPath;    // the saved session (its clusters file's run record names the model)
  int epochs = 5;             // fine-tuning epochs (refine's default)
  double holdout = 0;         // share of the least confident labelled points left out
  std::uint64_t seed = 1;
};

struct RefinedReview {
  LoadedClusters clusters;                 // the class map's clusters (source: the .clusters.las)
  std::unique_ptr<ReviewSession> session;  // the second session, named from the refined map
  std::vector<std::int32_t> networkClass;  // refined class code per epoch-2 point (-1: none)
  std::string base;                        // <session stem>.refined-N (the files' common stem)
  double agreement = 0;                    // share of the named points whose class refine kept
  int splitClusters = 0;                   // clusters of the first session the refined map cuts
  std::vector<EpochRecord> log;
};

// The stem for the next refine of `sessionPath`'s outputs: <stem>.refined-N, N the first free
// (<stem> without a .refined-M of its own: refines of refines number on).
std::string nextRefineBase(const std::string& sessionPath);

// Throws Error (no model behind the clusters, nothing named, files) or Cancelled. `pair` is the
// loaded pair the new session's statistics are computed on (the refine reads its own copy).
RefinedReview refineReviewJob(const LoadedPair& pair, const RefineRequest& request, Progress& progress,
                              const std::function<void(const std::vector<EpochRecord>&)>& onEpoch = {});

}  // namespace dc3dcd::ui
