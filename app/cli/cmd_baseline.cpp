// dc3dcd baseline E1 E2 --k K: k-means on the hand-crafted features of epoch 2 (the paper's
// weakly supervised baseline), one cluster id per epoch-2 point.
#include <algorithm>
#include <cstdio>

#include "cli_support.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void addFeatureOptions(CLI::App* cmd, FeatureOptions& o);

namespace {

std::string sizeSummary(const std::vector<std::int64_t>& sizes) {
  std::vector<std::int64_t> s = sizes;
  std::sort(s.begin(), s.end());
  const auto empty = std::count(s.begin(), s.end(), 0);
  char line[256];
  std::snprintf(line, sizeof line, "cluster sizes: min %lld, median %lld, max %lld, empty %lld of %zu",
                (long long)s.front(), (long long)s[s.size() / 2], (long long)s.back(), (long long)empty, s.size());
  return line;
}

}  // namespace

void registerBaseline(CLI::App& app) {
  auto* cmd = app.add_subcommand("baseline", "k-means on the hand-crafted features of epoch 2: a cluster_id per epoch-2 point");
  struct Opts {
    std::string e1, e2, out, txt, init = "random";
    BaselineOptions baseline;
    bool json = false;
    PairPreparationOptions prep;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("epoch1", o->e1, "First epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->e2, "Second epoch (f0..f9 reused if present)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "Copy of epoch 2 with cluster_id (and f0..f9): .las .ply .txt");
  cmd->add_option("--txt", o->txt, "cluster_id, one per line in epoch-2 file order");
  cmd->add_option("--k", o->baseline.k, "Number of clusters (the paper: 1000)")->capture_default_str()->check(CLI::Range(1, 65534));
  cmd->add_option("--dl0", o->baseline.dl0, "Cluster the points of this voxel grid, m (0: raw points)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_flag("--standardize", o->baseline.standardize, "z-score each feature before clustering");
  cmd->add_option("--iterations", o->baseline.kmeans.iterations, "Lloyd iterations")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--init", o->init, "Seeding: random (faiss, the reference) or kmeans++")
      ->check(CLI::IsMember({"random", "kmeans++"}))->capture_default_str();
  cmd->add_option("--seed", o->baseline.seed, "Random seed")->capture_default_str();
  cmd->add_flag("--json", o->json, "Print the run summary as JSON");
  addFeatureOptions(cmd, o->baseline.features);
  addPairPreparationOptions(cmd, o->prep);
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      if (o->out.empty() && o->txt.empty()) throw UsageError("baseline: give -o FILE and/or --txt FILE");
      o->baseline.kmeans.init = o->init == "random" ? KMeansInit::Random : KMeansInit::PlusPlus;
      ProgressBar bar("baseline");
      PreparedPair prepared = loadPreparedPair(o->e1, o->e2, resolvePairPreparation(o->prep), bar);
      EpochPair& pair = prepared.pair;
      const BaselineResult r = runKMeansBaseline(pair, o->baseline, bar);
      nlohmann::json config = r.config;
      config["preparation"] = prepared.record;
      const nlohmann::json record = makeRunRecord("baseline", o->baseline.seed, config);
      attachRunRecord(pair.epoch2(), record);
      writeEpochResult(pair.epoch2(), r.clusterOfPoint, {o->out, o->txt}, bar);
      nlohmann::json summary = record;
      summary["points"] = r.clusterOfPoint.size();
      summary["clustered_points"] = r.clusteredPoints;
      summary["feature_seconds"] = r.featureSeconds;
      summary["cluster_seconds"] = r.clusterSeconds;
      summary["cluster_sizes"] = r.clusterSizes;
      if (o->json) {
        std::printf("%s\n", summary.dump().c_str());
      } else {
        std::printf("k-means baseline: %zu epoch-2 points, %zu clustered (dl0 %.2f m), K = %d, seed %llu\n",
                    r.clusterOfPoint.size(), r.clusteredPoints, o->baseline.dl0, o->baseline.k,
                    (unsigned long long)o->baseline.seed);
        std::printf("%s\nfeatures %.2f s, k-means %.2f s\n", sizeSummary(r.clusterSizes).c_str(),
                    r.featureSeconds, r.clusterSeconds);
      }
    });
  });
}

}  // namespace dc3dcd::cli
