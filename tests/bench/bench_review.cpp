// Benchmark (label bench): the analyst's loop without a display on a simulated pair — cluster
// statistics, the session's per-key cost (assign + advance + atomic save of the whole session)
// for K ≈ 1000 clusters carrying mean features, undo, reload, and the change-map export.
// Env DC3DCD_BENCH_SIZE: tile side in metres (default 400, ~1 M points per epoch).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/log.h"
#include "features/hand_crafted.h"
#include "review/review_session.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/change_map_export.h"

using namespace dc3dcd;

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

TEST_CASE("review loop figures") {
  setLogLevel(LogLevel::Warning);
  CitySimOptions o;
  const char* env = std::getenv("DC3DCD_BENCH_SIZE");
  o.size = env ? std::atof(env) : 400.0;
  SimulatedPair sim = simulateCityPair(o);
  EpochPair pair(std::move(sim.epoch1), std::move(sim.epoch2));
  PointCloud& e2 = pair.epoch2();
  // ~1000 pseudo-clusters: square cells sized for it, and features f0..f9 to average.
  const double cell = o.size / 32.0;
  std::vector<std::int32_t> clusters(e2.size());
  for (std::size_t i = 0; i < e2.size(); ++i) {
    const Eigen::Vector3d a = e2.position(i) - o.origin;
    clusters[i] = std::int32_t(std::clamp(a.x() / cell, 0.0, 31.0)) * 32 + std::int32_t(std::clamp(a.y() / cell, 0.0, 31.0));
  }
  for (int f = 0; f < kHandCraftedFeatures; ++f) e2.add(featureName(f), std::vector<float>(e2.size(), float(f)));

  auto t0 = std::chrono::steady_clock::now();
  const ClusterStatsTable table = computeClusterStatistics(pair, clusters);
  const double statsSeconds = since(t0);

  const std::string path = test::tempDir() + "/bench.session.json";
  ReviewSession s = ReviewSession::create({"e1.las", "e2.las", "km.las", "cluster_id"}, ClassSchema::urb3dcd(), table, path);
  std::vector<double> key;
  for (std::size_t k = 0; k < s.reviewOrder().size(); ++k) {
    t0 = std::chrono::steady_clock::now();
    s.assignCurrentAndAdvance(int(k % 7));
    key.push_back(since(t0));
  }
  std::sort(key.begin(), key.end());
  t0 = std::chrono::steady_clock::now();
  for (int u = 0; u < 100; ++u) s.undo();
  const double undoMs = since(t0) * 1000 / 100;
  t0 = std::chrono::steady_clock::now();
  ReviewSession back = ReviewSession::load(path);
  const double loadMs = since(t0) * 1000;
  CHECK(back.mapping() == s.mapping());

  ChangeMapExportOptions x;
  x.lasPath = test::tempDir() + "/final.las";
  x.allowUnassigned = true;
  x.rewriteClassification = true;
  t0 = std::chrono::steady_clock::now();
  exportChangeMap(e2, clusters, s.changeMapping(), x);
  const double exportSeconds = since(t0);

  const nlohmann::json j = {{"points_epoch1", pair.epoch1().size()},
                            {"points_epoch2", e2.size()},
                            {"clusters", table.clusters.size()},
                            {"statistics_s", statsSeconds},
                            {"session_bytes", std::filesystem::file_size(path)},
                            {"key_ms_median", 1000 * key[key.size() / 2]},
                            {"key_ms_max", 1000 * key.back()},
                            {"undo_ms_mean", undoMs},
                            {"load_ms", loadMs},
                            {"export_s", exportSeconds}};
  std::printf("%s\n", j.dump().c_str());
}
