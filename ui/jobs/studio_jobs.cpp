#include "jobs/studio_jobs.h"

#include <chrono>
#include <cmath>

#include "common/error.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "review/pair_change_view.h"
#include "review/session_files.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::ui {

namespace {
double since(std::chrono::steady_clock::time_point t0) { return secondsSince(t0); }

// "studio load: <step> 1.23 s" at debug level (bench_studio shows them), then restarts the clock.
void logStep(const char* step, std::chrono::steady_clock::time_point& t) {
  logDebug(std::string("studio load: ") + step + " " + std::to_string(secondsSince(t)) + " s");
  t = std::chrono::steady_clock::now();
}

// The pair as read, or with epoch 2 aligned on epoch 1 (the CLI's --register, same estimate).
EpochPair loadRegisteredPair(const std::string& path1, const std::string& path2, const std::string& method,
                             Progress& progress, LoadedPair& out) {
  if (method.empty()) return loadEpochPair(path1, path2, progress);
  PairPreparation prep;
  prep.registerEpochs = true;
  prep.registration.method = parseRegistrationMethod(method);
  PreparedPair p = loadPreparedPair(path1, path2, prep, progress);
  out.registration = method;
  if (p.registration) out.registrationSummary = registrationSummary(*p.registration);
  return std::move(p.pair);
}
}  // namespace

LoadedPair loadPairJob(const std::string& path1, const std::string& path2, Progress& progress,
                       const std::string& registration) {
  const auto t0 = std::chrono::steady_clock::now();
  LoadedPair out;
  out.path1 = path1;
  out.path2 = path2;
  SubProgress readP(progress, 0.0, 0.8);
  auto step = t0;
  auto pair = std::make_shared<EpochPair>(loadRegisteredPair(path1, path2, registration, readP, out));
  logStep("read both epochs", step);
  progress.checkCancel();
  SubProgress viewP(progress, 0.8, 1.0);
  PairChangeView view = pairChangeView(*pair, {}, viewP);
  out.change2 = std::move(view.change2);
  out.heightChange2 = std::move(view.heightChange2);
  out.heightChange1 = std::move(view.heightChange1);
  out.epoch2Under1 = std::move(view.epoch2Under1);
  logStep("height change of both epochs", step);
  out.pair = std::move(pair);
  out.seconds = since(t0);
  progress.report(1.0, "loaded");
  return out;
}

LoadedClusters clustersFromIds(const LoadedPair& pair, std::vector<std::int32_t> ids, std::string source,
                               Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = pair.pair->epoch2().size();
  if (ids.size() != n)
    throwFileError(source, std::to_string(ids.size()) + " cluster ids for the " + std::to_string(n) +
                               " points of epoch 2 (" + pair.path2 + ")");
  normaliseClusterIds(ids);
  LoadedClusters out;
  auto step = t0;
  out.stats = pair.change2.heightChange.size() == n
                  ? statisticsFromPointChange(pair.pair->epoch2(), ids, pair.change2, {})
                  : computeClusterStatistics(*pair.pair, ids, {}, progress);
  logStep("cluster statistics", step);
  if (out.stats.clusters.empty()) throwFileError(source, "no point has a cluster id");
  out.clusterOfPoint = std::move(ids);
  out.source = std::move(source);
  out.seconds = since(t0);
  return out;
}

LoadedClusters resumedClusters(const ReviewSession& session, std::vector<std::int32_t> ids, std::size_t epoch2Points,
                               const std::string& path) {
  LoadedClusters c;
  c.clusterOfPoint = resumedClusterIds(session, std::move(ids), epoch2Points, path);
  c.stats = session.clusters();
  c.source = path;
  return c;
}

void applySessionSplits(const ReviewSession& session, const EpochPair& pair, LoadedClusters& clusters) {
  const std::vector<const ClusterSplit*> splits = session.splits();
  if (splits.empty()) return;
  for (const ClusterSplit* s : splits) clusters.appliedSplits.push_back(*s);
  auto unsplit = std::make_shared<const std::vector<std::int32_t>>(std::move(clusters.clusterOfPoint));
  clusters.clusterOfPoint = applySplits(pair, *unsplit, clusters.appliedSplits, session.baseClusters().options);
  clusters.unsplitIds = std::move(unsplit);
}

LoadedClusters loadClustersJob(const LoadedPair& pair, const std::string& path, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  progress.report(0.0, "reading clusters");
  std::vector<std::int32_t> ids;
  try {
    ids = readPerPointValues(path, attr::ClusterId);
  } catch (const Cancelled&) {
    throw;
  } catch (const Error&) {
    ids = readPerPointValues(path);  // a cloud without cluster_id: the first integer column found
  }
  auto step = t0;
  logStep("read the cluster ids", step);
  progress.checkCancel();
  SubProgress statsP(progress, 0.3, 1.0);
  LoadedClusters out = clustersFromIds(pair, std::move(ids), path, statsP);
  out.seconds = since(t0);
  return out;
}

LoadedClusters kmeansJob(const LoadedPair& pair, int k, std::uint64_t seed, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  EpochPair copy = *pair.pair;
  BaselineOptions options;
  options.k = k;
  options.seed = seed;
  SubProgress kmP(progress, 0.0, 0.85);
  BaselineResult r = runKMeansBaseline(copy, options, kmP);
  progress.checkCancel();
  SubProgress statsP(progress, 0.85, 1.0);
  LoadedClusters out = clustersFromIds(pair, std::move(r.clusterOfPoint),
                                       "k-means K=" + std::to_string(k) + " seed=" + std::to_string(seed), statsP);
  out.seconds = since(t0);
  return out;
}

}  // namespace dc3dcd::ui
