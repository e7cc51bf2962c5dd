// Benchmark (label bench, no GUI): how far a simulated analyst gets with a few decisions through
// the coarse-to-fine ReviewSession, against the K = 1000 majority-mapping oracle (every cluster
// named by its majority true class). On simulated pairs with ground truth (core/sim), clusters
// from our k-means baseline at K on the hand-crafted features (minutes on 2 cores).
//
// The analyst: one decision = one group or one cluster named by its majority true class (what
// an analyst sees when looking at it). Unnamed clusters score as unchanged (for mIoU_ch, over the
// change classes, that is the same as "no class"). Strategies:
// - flat: clusters biggest first, one decision each (the studio's part 1).
// - tree: the tree cut into G groups (default 50), groups biggest first, one decision each; then
//   the analyst opens the mixed groups and renames, biggest first, the members whose majority
//   differs from their group's class (one decision each; the members that are right cost none).
// - tree+suggest: the same walk, groups least confident first; a decision accepts the suggestion
//   when it is the majority class (still one decision), else names; unnamed clusters score by
//   their current suggestion (the suggestion column the analyst would accept wholesale).
// - analyst, analyst+suggest: see simulateAnalyst (the goal: >= 90 % of the oracle in 50
//   decisions with the studio's defaults: the group count chosen from the data).
// Prints one JSON line per (pair, strategy, budget):
//   {"bench":"simulated_analyst","strategy":"tree+suggest","decisions":50,"miou_ch":..,"oracle_miou_ch":..}
// and one per pair with the set-up timings (tree build, suggestions, split: wall seconds, contended
// when others run; tree_build_cpu_s is the building thread's CPU time).
// DC3DCD's clusters instead: DC3DCD_ANALYST_CLUSTERS=run/clusters.las (a `dc3dcd run` output on a
// simulated pair: cluster_id, cluster_margin, label_ch) with DC3DCD_ANALYST_EPOCH1=epoch1.las.
// DC3DCD_ANALYST_CACHE=DIR keeps each simulated pair's cluster table and truth counts there
// (scene-<seed>-<size>-<k>.json) and reuses them: strategy work without minutes of k-means (the
// set-up line, which needs the points, is printed only when the scene is computed).
// Environment: DC3DCD_ANALYST_PAIRS (1: the pairs' seeds, a list), DC3DCD_ANALYST_SIZE (200 m),
// DC3DCD_ANALYST_K (1000), DC3DCD_ANALYST_GROUPS (20,50: one run of each tree strategy per count),
// DC3DCD_ANALYST_BUDGETS (10,25,50,100; 0: nothing named, tree+suggest then scores the rules alone), DC3DCD_ANALYST_STRATEGIES (all five), DC3DCD_ANALYST_ANALYST_GROUPS (0: from
// the data; the analyst strategies' group counts).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "eval/clustering_metrics.h"
#include "eval/confusion_matrix.h"
#include "review/review_session.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "bench_env.h"
#include "simulated_analyst.h"

using namespace dc3dcd;
using test::simulateAnalyst;
using test::Truth;
using test::envList;

namespace {

// CPU seconds of the calling thread: what a single-threaded step costs whatever else runs.
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The map the strategy's analyst leaves: the names, and for tree+suggest the suggestions.
std::map<std::int32_t, int> mapOf(const ReviewSession& s, bool withSuggestions) {
  std::map<std::int32_t, int> out = s.mapping();
  if (withSuggestions)
    for (const ClusterStats& c : s.clusters().clusters)
      if (!out.count(c.id)) {
        const Suggestion g = s.suggestion(c.id);
        if (g.source != Suggestion::Source::None) out[c.id] = g.classCode;
      }
  return out;
}

// Runs one strategy up to the largest budget; the score after each budget.
std::map<int, double> simulate(const std::string& strategy, const ClusterStatsTable& table, const Truth& truth,
                               int groups, const std::vector<int>& budgets) {
  ReviewSession s = ReviewSession::create({"e1", "e2", "clusters", "cluster_id"}, ClassSchema::urb3dcd(), table);
  const bool tree = strategy != "flat", suggest = strategy == "tree+suggest";
  if (tree) s.buildTree(nullptr, groups);
  if (suggest) s.setReviewOrder(ReviewOrder::LeastConfidentFirst);
  const int last = *std::max_element(budgets.begin(), budgets.end());
  std::map<int, double> score;
  int decisions = 0, accepted = 0;
  auto record = [&] {
    if (std::count(budgets.begin(), budgets.end(), decisions)) score[decisions] = truth.miou(mapOf(s, suggest));
  };
  auto decide = [&](const std::vector<std::int32_t>& members, std::int32_t group) {
    const int cls = truth.majority(members);
    if (group >= 0) {
      if (suggest && s.groupSuggestion(group).classCode == cls) {
        s.acceptGroupSuggestion(group, false);
        ++accepted;
      } else {
        s.nameGroup(group, cls, false);
      }
    } else {
      s.assign(members.front(), cls);
    }
    ++decisions;
    record();
  };
  record();  // budget 0: nothing named (with suggestions: every cluster as suggested, the rules' prior)
  if (!tree) {
    for (std::int32_t c : std::vector<std::int32_t>(s.reviewOrder())) {
      if (decisions >= last) break;
      decide({c}, -1);
    }
  } else {
    // Pass 1: every group, in the review order (re-read after each decision: it may re-sort).
    while (decisions < last) {
      std::int32_t next = -1;
      for (std::int32_t g : s.groupOrder())
        if (s.unnamedPoints(g) > 0) {
          next = g;
          break;
        }
      if (next < 0) break;
      decide(s.group(next)->members, next);
    }
    // Pass 2: inside mixed groups, the members whose majority differs from their class.
    std::vector<std::int32_t> fixes;
    for (std::int32_t c : s.reviewOrder())
      if (truth.majority({c}) != s.classOf(c)) fixes.push_back(c);
    std::stable_sort(fixes.begin(), fixes.end(), [&](std::int32_t a, std::int32_t b) {
      return s.cluster(a)->points > s.cluster(b)->points;
    });
    for (std::int32_t c : fixes) {
      if (decisions >= last) break;
      decide({c}, -1);
    }
  }
  for (int b : budgets)  // budgets beyond the last possible decision: the final state
    if (!score.count(b)) score[b] = truth.miou(mapOf(s, suggest));
  if (suggest)
    std::printf("{\"bench\":\"simulated_analyst_accepts\",\"strategy\":\"%s\",\"groups\":%d,\"accepted\":%d,\"decisions\":%d}\n",
                strategy.c_str(), groups, accepted, decisions);
  return score;
}

}  // namespace

TEST_CASE("simulated analyst: decisions to reach the K-cluster oracle's mIoU_ch") {
  const auto pairs = envList<std::uint64_t>("DC3DCD_ANALYST_PAIRS", {1});
  const double size = envList<double>("DC3DCD_ANALYST_SIZE", {200})[0];
  const int k = envList<int>("DC3DCD_ANALYST_K", {1000})[0];
  const auto groupCounts = envList<int>("DC3DCD_ANALYST_GROUPS", {20, 50});
  const auto analystGroups = envList<int>("DC3DCD_ANALYST_ANALYST_GROUPS", {0});
  const auto budgets = envList<int>("DC3DCD_ANALYST_BUDGETS", {10, 25, 50, 100});
  const ClassSchema schema = ClassSchema::urb3dcd();
  // DC3DCD clusters instead of k-means: a `dc3dcd run` / `predict` output (epoch 2 with cluster_id,
  // cluster_margin and the simulated label_ch) and its epoch 1.
  const char* dcClusters = std::getenv("DC3DCD_ANALYST_CLUSTERS");
  const char* dcEpoch1 = std::getenv("DC3DCD_ANALYST_EPOCH1");
  const bool dc3dcd = dcClusters && *dcClusters && dcEpoch1 && *dcEpoch1;
  const char* cacheDir = std::getenv("DC3DCD_ANALYST_CACHE");
  for (std::uint64_t seed : dc3dcd ? std::vector<std::uint64_t>{0} : pairs) {
    std::optional<EpochPair> loaded;
    std::vector<std::int32_t> truthIds, clusterOfPoint;
    ClusterStatsTable table;
    Truth truth;
    truth.classes = schema.size();
    double clusterSeconds = 0, statsSeconds = 0;
    const std::string cachePath =
        cacheDir && *cacheDir && !dc3dcd
            ? std::string(cacheDir) + "/scene-" + std::to_string(seed) + "-" + std::to_string(int(size)) + "-" + std::to_string(k) + ".json"
            : std::string();
    if (!cachePath.empty() && std::filesystem::exists(cachePath)) {
      const nlohmann::json j = nlohmann::json::parse(std::ifstream(cachePath));
      table = ClusterStatsTable::fromJson(j.at("table"), cachePath);
      for (const auto& [id, row] : j.at("truth").items()) truth.counts[std::stoi(id)] = row.get<std::vector<std::int64_t>>();
    } else {
      auto t0 = std::chrono::steady_clock::now();
      if (dc3dcd) {
        loaded.emplace(loadEpochPair(dcEpoch1, dcClusters));
        truthIds = integerValues(loaded->epoch2(), attr::ChangeLabel);
        clusterOfPoint = clusterIdsOf(loaded->epoch2(), dcClusters);
        ensureFeatureChannels(*loaded, {});  // the tree's statistics and the splits use f0..f9
      } else {
        CitySimOptions sim;
        sim.seed = seed;
        sim.size = size;
        SimulatedPair sp = simulateCityPair(sim);
        truthIds = integerValues(sp.epoch2, attr::ChangeLabel);
        loaded.emplace(std::move(sp.epoch1), std::move(sp.epoch2));
        BaselineOptions o;
        o.k = k;
        o.seed = seed;
        clusterOfPoint = runKMeansBaseline(*loaded, o).clusterOfPoint;
        clusterSeconds = seconds(t0);
      }
      t0 = std::chrono::steady_clock::now();
      table = computeClusterStatistics(*loaded, clusterOfPoint);
      statsSeconds = seconds(t0);
      for (std::size_t i = 0; i < truthIds.size(); ++i) {
        const std::int32_t c = clusterOfPoint[i];
        if (c < 0) continue;
        auto& row = truth.counts[c];
        row.resize(std::size_t(truth.classes), 0);
        ++row[std::size_t(schema.indexOf(truthIds[i]))];
      }
      if (!cachePath.empty()) {
        nlohmann::json counts = nlohmann::json::object();
        for (const auto& [c, row] : truth.counts) counts[std::to_string(c)] = row;
        writeTextFileAtomically(cachePath, nlohmann::json{{"table", table.toJson()}, {"truth", counts}}.dump());
      }
    }
    std::map<std::int32_t, int> oracle;
    for (const auto& [c, n] : truth.counts) oracle[c] = truth.majority({c});
    const double oracleMiou = truth.miou(oracle);
    REQUIRE(oracleMiou > 0);

    if (loaded) {  // the set-up timings need the points
      // The GUI-thread budget: the tree at K clusters, and a full round of suggestions.
      auto t0 = std::chrono::steady_clock::now();
      const double cpu0 = threadCpuSeconds();
      const ClusterTree tree = ClusterTree::build(table);
      const double treeCpu = threadCpuSeconds() - cpu0;
      const double treeSeconds = seconds(t0);
      ReviewSession probe = ReviewSession::create({"e1", "e2", "c", "cluster_id"}, schema, table);
      for (int m = 0; m < 20; ++m) probe.assign(probe.reviewOrder()[std::size_t(m)], oracle[probe.reviewOrder()[std::size_t(m)]]);
      t0 = std::chrono::steady_clock::now();
      for (const ClusterStats& c : probe.clusters().clusters) (void)probe.suggestion(c.id);
      const double suggestSeconds = seconds(t0);
      // A split of the biggest group of a 20-group cut (the studio's worker-thread step).
      std::vector<std::int32_t> biggest;
      std::int64_t splitPoints = 0;
      for (const auto& members : tree.cut(20)) {
        std::int64_t n = 0;
        for (std::int32_t m : members) n += table.find(m)->points;
        if (n > splitPoints) {
          splitPoints = n;
          biggest = members;
        }
      }
      t0 = std::chrono::steady_clock::now();
      const ClusterSplit split = planSplit(*loaded, clusterOfPoint, {biggest, 4, 1, probe.nextClusterId()});
      const double splitSeconds = seconds(t0);
      std::printf("{\"bench\":\"simulated_analyst_setup\",\"clusters\":\"%s\",\"pair_seed\":%llu,\"points\":%zu,\"k\":%zu,\"kmeans_s\":%.2f,"
                  "\"stats_s\":%.2f,\"tree_build_s\":%.3f,\"tree_build_cpu_s\":%.3f,\"suggest_all_s\":%.3f,\"split_points\":%lld,\"split_s\":%.3f}\n",
                  dc3dcd ? "dc3dcd" : "kmeans", (unsigned long long)seed, truthIds.size(), table.clusters.size(), clusterSeconds, statsSeconds,
                  treeSeconds, treeCpu, suggestSeconds, (long long)splitPoints, splitSeconds);
      CHECK_EQ(split.parts(), 4);
    }

    {  // The data-chosen group count (the studio's default) against the spread it allows.
      const ClusterTree tree = ClusterTree::build(table);
      for (double within : {0.05, 0.1, ClusterTree::kHomogeneousWithin, 0.3})
        std::printf("{\"bench\":\"simulated_analyst_groups\",\"pair_seed\":%llu,\"max_within\":%.2f,\"groups\":%d}\n",
                    (unsigned long long)seed, within, tree.homogeneousGroups(within));
    }
    const std::vector<std::string> strategies =
        envList<std::string>("DC3DCD_ANALYST_STRATEGIES", {"flat", "tree", "tree+suggest", "analyst", "analyst+suggest"});
    for (const std::string& strategy : strategies) {
      if (strategy.rfind("analyst", 0) != 0) continue;
      for (int groups : analystGroups) {
        int accepted = 0, chosen = 0;
        std::map<int, int> looks;
        const std::map<int, double> score =
            simulateAnalyst(strategy == "analyst+suggest", table, truth, groups, budgets, accepted, chosen, looks);
        for (const auto& [decisions, miou] : score)
          std::printf("{\"bench\":\"simulated_analyst\",\"clusters\":\"%s\",\"pair_seed\":%llu,\"strategy\":\"%s\",\"groups\":%d,"
                      "\"decisions\":%d,\"looked\":%d,\"miou_ch\":%.2f,\"oracle_miou_ch\":%.2f,\"share_of_oracle\":%.3f,\"accepted\":%d}\n",
                      dc3dcd ? "dc3dcd" : "kmeans", (unsigned long long)seed, strategy.c_str(), chosen, decisions, looks[decisions], miou,
                      oracleMiou, miou / oracleMiou, accepted);
        std::fflush(stdout);
      }
    }
    for (const std::string& strategy : strategies) {
      if (strategy.rfind("analyst", 0) == 0) continue;
      for (int groups : strategy == "flat" ? std::vector<int>{0} : groupCounts) {
        const std::map<int, double> score = simulate(strategy, table, truth, groups, budgets);
        for (const auto& [decisions, miou] : score)
          std::printf("{\"bench\":\"simulated_analyst\",\"clusters\":\"%s\",\"pair_seed\":%llu,\"strategy\":\"%s\",\"groups\":%d,"
                      "\"decisions\":%d,\"miou_ch\":%.2f,\"oracle_miou_ch\":%.2f,\"share_of_oracle\":%.3f}\n",
                      dc3dcd ? "dc3dcd" : "kmeans", (unsigned long long)seed, strategy.c_str(), groups, decisions, miou, oracleMiou, miou / oracleMiou);
        std::fflush(stdout);
      }
    }
  }
}
