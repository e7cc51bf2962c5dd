#include "jobs/refine_review_job.h"

#include <filesystem>

#include "common/error.h"
#include "dl_workflow/refine_job.h"
#include "review/class_map_clusters.h"
#include "review/work_folder.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::ui {

namespace fs = std::filesystem;

std::string nextRefineBase(const std::string& sessionPath) {
  std::string stem = sessionPath;
  const std::string suffix = ".session.json";
  if (stem.size() > suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
    stem.resize(stem.size() - suffix.size());
  // A refine of a refined session numbers on in the same family (tile.refined-2, not
  // tile.refined-1.refined-1).
  const std::size_t at = stem.rfind(".refined-");
  if (at != std::string::npos && at + 9 < stem.size() &&
      stem.find_first_not_of("0123456789", at + 9) == std::string::npos)
    stem.resize(at);
  return firstFreeNumbered(stem + ".refined", {".las", ".session.json", ".dc3dcd", ".clusters.las"});
}

RefinedReview refineReviewJob(const LoadedPair& pair, const RefineRequest& request, Progress& progress,
                              const std::function<void(const std::vector<EpochRecord>&)>& onEpoch) {
  if (request.sessionPath.empty()) throw Error("refine: the session has no file (save it first)");
  RefinedReview out;
  out.base = nextRefineBase(request.sessionPath);
  RefineOptions o;
  o.mapping = request.sessionPath;
  o.outPath = out.base + ".las";
  o.reportPath = out.base + ".report.json";
  o.modelOut = out.base + ".dc3dcd";
  // The second session's clusters, with the refined network's margins: its own refine can weigh
  // them and hold the least confident out.
  o.reviewClustersPath = out.base + ".clusters.las";
  o.epochs = request.epochs;
  o.holdout = request.holdout;
  o.seed = request.seed;
  SubProgress refine(progress, 0.0, 0.9), stats(progress, 0.9, 1.0);
  RefineResult r;
  try {
    r = runRefineJob(o, refine, onEpoch);
  } catch (const RefineModelMissing&) {
    throw Error("Refine needs the DC3DCD model behind the clusters, and " + request.sessionPath +
                "'s clusters name none: train DC3DCD on this pair (Ctrl+T) or open the clusters of a "
                "`dc3dcd run` folder (its model.dc3dcd beside them)");
  }
  progress.checkCancel();
  if (r.cluster.size() != pair.pair->epoch2().size())
    throw Error(o.outPath + ": refine gave " + std::to_string(r.cluster.size()) + " points, the studio's epoch 2 has " +
                std::to_string(pair.pair->epoch2().size()));
  ClassMapClusters& map = r.reviewClusters;
  const std::string& idsPath = o.reviewClustersPath;
  out.clusters = clustersFromIds(pair, std::move(map.clusterOfPoint), idsPath, stats);
  const ReviewSession first = ReviewSession::load(request.sessionPath);
  ReviewInputs inputs = first.inputs();
  inputs.clusters = idsPath;
  inputs.clustersAttribute = "cluster_id";
  inputs.model = r.model;  // the class-map clusters have no run record: a second refine starts here too
  out.session = std::make_unique<ReviewSession>(
      ReviewSession::create(inputs, first.schema(), out.clusters.stats, out.base + ".session.json"));
  nameClassMapClusters(*out.session, map.classOf);
  out.networkClass.assign(r.code.begin(), r.code.end());
  out.agreement = r.agreement;
  out.splitClusters = map.splitClusters;
  out.log = std::move(r.log);
  return out;
}

}  // namespace dc3dcd::ui
