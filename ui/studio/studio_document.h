// What the studio's parts share: the document (the loaded pair, its clusters, the review session
// and what the views derive from them) and the commands a part may ask of the window (run a
// session command, start a worker job, report). Each part (view_painter.h, groups_panel.h,
// clusters_panel.h, session_controller.h, studio_actions.h) holds a reference to both and to
// nothing else of the window, so a part can be read, and changed, alone.
#pragma once

#include <QString>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eval/class_schema.h"
#include "jobs/studio_jobs.h"
#include "review/cluster_split.h"
#include "review/review_session.h"
#include "studio/job_runner.h"

namespace dc3dcd::ui {

// GUI thread only. The per-point vectors are 10 M long at 10 M points: shared or moved, never copied.
struct StudioDocument {
  // Shared with the jobs that read it (k-means, a clusters file, training).
  std::shared_ptr<const LoadedPair> pair;
  std::optional<LoadedClusters> clusters;  // the ids the views draw (the session's splits applied)
  std::unique_ptr<ReviewSession> session;
  ClassSchema schema = ClassSchema::urb3dcd();  // of new sessions (a loaded session keeps its own)
  std::string registration;                     // of new sessions (--register)
  std::vector<std::int32_t> clusterOf1;         // epoch-1 points: the cluster of the epoch-2 point under them
  std::vector<std::int32_t> refinedClass2;      // refine's class per epoch-2 point (empty: none)
  // The clusters file's per-point ids, kept once the session has splits, and the splits
  // `clusters` has applied, in order.
  std::shared_ptr<const std::vector<std::int32_t>> baseIds;
  std::vector<ClusterSplit> appliedSplits;
  // Counts the installs (a new pair, clusters or session): a worker's result for an earlier one
  // is dropped.
  std::uint64_t installs = 0;

  // The session's schema, else the one new sessions get.
  const ClassSchema& currentSchema() const { return session ? session->schema() : schema; }
  void mapClustersToEpoch1();
};

// What the window does for its parts.
class StudioCommands {
 public:
  using Apply = JobRunner::Apply;
  virtual ~StudioCommands() = default;
  // Runs a session command: times the redraw it causes, reports its error (and a listener's) as
  // a message.
  virtual void act(const std::function<void()>& command) = 0;
  // Starts a worker job (refused, with a message, while one runs).
  virtual void startJob(const QString& title, std::function<Apply(Progress&)> work) = 0;
  // Starts it now, or once the running job has ended (the last one asked for waits).
  virtual void startJobWhenFree(const QString& title, std::function<Apply(Progress&)> work) = 0;
  virtual bool busy() const = 0;
  // True, with a message naming the running job, while one runs.
  virtual bool refuseWhileBusy() = 0;
  virtual void showError(const QString& title, const QString& message) = 0;
  virtual void showMessage(const QString& text, int milliseconds) = 0;
  // Installs a job's result: a new pair (views rebuilt), clusters, a session.
  virtual void install(std::optional<LoadedPair> pair, std::optional<LoadedClusters> clusters,
                       std::unique_ptr<ReviewSession> session) = 0;
};

}  // namespace dc3dcd::ui
