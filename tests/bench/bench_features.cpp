// Benchmark of the hand-crafted features on a synthetic ALS-like scene (terrain, buildings with
// walls, trees): points per second for the 10 features, and the time of the k-d tree build, of
// SMRF, of the stability counts (bucketed counter vs k-d tree) and of radiusBatch (bounded vs
// kNN-then-cut). One JSON object per line.
// Usage: bench_features [points (default 1000000)] [features]   ("features": only the features)
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <limits>
#include <vector>

#include "common/rng.h"
#include "features/hand_crafted.h"
#include "geometry/column_counter.h"
#include "geometry/kd_tree.h"
#include "geometry/smrf.h"

using namespace dc3dcd;

namespace {

// Process CPU time (all threads): on a loaded machine wall time says little, CPU time per point
// still does.
double cpuNow() { return double(std::clock()) / CLOCKS_PER_SEC; }

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Building {
  double x0, y0, x1, y1, h;
};

// ~10 points / m² ALS-like scene: 70 % ground on a rolling terrain, roofs and walls of boxes,
// tree crowns. `changed` moves a few buildings (the second epoch).
std::vector<float> scene(std::size_t n, std::uint64_t seed, bool changed) {
  Rng rng(seed);
  const double side = std::sqrt(double(n) / 10.0);
  std::vector<Building> b;
  Rng layout(7);
  for (int i = 0; i < int(side * side / 2500); ++i) {
    const double x = side * uniform01(layout), y = side * uniform01(layout);
    const double w = 8 + 20 * uniform01(layout), d = 8 + 20 * uniform01(layout);
    const double h = 4 + 15 * uniform01(layout);
    if (changed && i % 7 == 0) continue;  // demolished
    b.push_back({x, y, x + w, y + d, h});
  }
  auto terrain = [](double x, double y) { return 0.02 * x + 1.5 * std::sin(x / 40) * std::cos(y / 55); };
  std::vector<float> xyz;
  xyz.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    double x = side * uniform01(rng), y = side * uniform01(rng);
    double z = terrain(x, y) + 0.02 * standardNormal(rng);
    const double u = uniform01(rng);
    for (const Building& k : b)
      if (x >= k.x0 && x <= k.x1 && y >= k.y0 && y <= k.y1) {
        z = terrain(k.x0, k.y0) + k.h + 0.02 * standardNormal(rng);
        if (u < 0.1) {  // wall point on the nearest edge
          x = uniform01(rng) < 0.5 ? k.x0 : k.x1;
          z = terrain(k.x0, k.y0) + k.h * uniform01(rng);
        }
        break;
      }
    if (u > 0.93) {  // tree crown
      const double cx = std::floor(x / 15) * 15 + 7.5, cy = std::floor(y / 15) * 15 + 7.5;
      if (std::hypot(x - cx, y - cy) < 4) z = terrain(x, y) + 4 + 8 * uniform01(rng);
    }
    xyz.insert(xyz.end(), {float(x - side / 2), float(y - side / 2), float(z)});
  }
  return xyz;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atoll(argv[1])) : 1000000;
  const int threads = omp_get_max_threads();
  const std::vector<float> e1 = scene(n, 1, false), e2 = scene(n * 9 / 10, 2, true);
  const std::size_t n2 = e2.size() / 3;
  const bool onlyFeatures = argc > 2 && std::string(argv[2]) == "features";

  double t = now(), c0 = 0;
  if (!onlyFeatures) {
  // k-d tree build.
  t = now();
  { const KdTree tree(e2.data(), n2, 3); }
  const double treeMs = 1e3 * (now() - t);
  std::printf("{\"bench\":\"kd_tree_build\",\"points\":%zu,\"threads\":%d,\"ms\":%.1f}\n", n2, threads, treeMs);

  // SMRF alone, with the reference's parameters.
  t = now();
  const SmrfResult smrf = smrfGround(e2.data(), n2);
  const double smrfMs = 1e3 * (now() - t);
  std::printf("{\"bench\":\"smrf\",\"points\":%zu,\"cells\":%d,\"ground_fraction\":%.3f,\"threads\":%d,\"ms\":%.1f}\n",
              n2, smrf.cols * smrf.rows, double(smrf.groundCount) / double(n2), threads, smrfMs);

  }
  // The 10 features of epoch 2 against epoch 1.
  t = now();
  c0 = cpuNow();
  const FeatureSet fs = computeHandCraftedFeatures(e2.data(), n2, e1.data(), e1.size() / 3);
  const double total = now() - t, cpu = cpuNow() - c0;
  std::size_t nonFinite = 0;
  for (float v : fs.values) nonFinite += !std::isfinite(v);
  std::printf("{\"bench\":\"features\",\"points\":%zu,\"other_points\":%zu,\"threads\":%d,\"total_s\":%.3f,"
              "\"points_per_s\":%.0f,\"tree_build_s\":%.3f,\"dtm_s\":%.3f,\"stability_index_s\":%.3f,"
              "\"neighbourhood_and_stability_s\":%.3f,\"cpu_s\":%.3f,\"points_per_cpu_s\":%.0f,"
              "\"non_finite\":%zu}\n",
              n2, e1.size() / 3, threads, total, double(n2) / total, fs.timings.treeBuild, fs.timings.dtm,
              fs.timings.stabilityIndex, fs.timings.neighbourhood, cpu, double(n2) / cpu, nonFinite);
  if (onlyFeatures) return nonFinite == 0 ? 0 : 1;

  // Stability counts: bucketed counter vs two k-d tree counts (3-D ball + 2-D cylinder).
  const std::size_t queries = std::min<std::size_t>(n2, 100000);
  const ColumnCounter counter(e1.data(), e1.size() / 3, 5.0f);
  const KdTree t3(e1.data(), e1.size() / 3, 3), t2(e1.data(), e1.size() / 3, 2);
  std::size_t sumA = 0, sumB = 0;
  t = now();
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : sumA)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(queries); ++q) {
    const auto c = counter.count(&e2[3 * q], 5.0f);
    sumA += c.ball + c.cylinder;
  }
  const double counterMs = 1e3 * (now() - t);
  t = now();
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : sumB)
  for (std::ptrdiff_t q = 0; q < std::ptrdiff_t(queries); ++q)
    sumB += t3.countWithin(&e2[3 * q], 5.0f) + t2.countWithin(&e2[3 * q], 5.0f);
  const double treeCountMs = 1e3 * (now() - t);
  std::printf("{\"bench\":\"stability_counts\",\"queries\":%zu,\"radius\":5,\"column_counter_ms\":%.1f,"
              "\"kd_tree_ms\":%.1f,\"speedup\":%.2f,\"identical\":%s}\n",
              queries, counterMs, treeCountMs, treeCountMs / counterMs, sumA == sumB ? "true" : "false");

  // radiusBatch (bounded kNN search) vs the former kNN-then-cut, small radius on sparse points
  // (a coarse pyramid level: every 20th point, r = 0.5 m, max 38 neighbours).
  std::vector<float> sparse;
  for (std::size_t i = 0; i < n2; i += 20) sparse.insert(sparse.end(), {e2[3 * i], e2[3 * i + 1], e2[3 * i + 2]});
  const std::size_t ns = sparse.size() / 3;
  const KdTree st(sparse.data(), ns, 3);
  t = now();
  const NeighbourTable bounded = st.radiusBatch(sparse.data(), ns, 0.5f, 38);
  const double boundedMs = 1e3 * (now() - t);
  t = now();
  NeighbourTable cut = st.knnBatch(sparse.data(), ns, 38);
  for (std::size_t i = 0; i < cut.index.size(); ++i)
    if (cut.sqDistance[i] > 0.25f) cut.index[i] = kNoNeighbour;
  const double cutMs = 1e3 * (now() - t);
  std::size_t same = 0;
  for (std::size_t q = 0; q < ns; ++q) same += bounded.count(q) == cut.count(q);
  std::printf("{\"bench\":\"radius_batch\",\"points\":%zu,\"radius\":0.5,\"max_neighbours\":38,\"bounded_ms\":%.1f,"
              "\"knn_then_cut_ms\":%.1f,\"speedup\":%.2f,\"same_counts\":%s}\n",
              ns, boundedMs, cutMs, cutMs / boundedMs, same == ns ? "true" : "false");
  return nonFinite == 0 && sumA == sumB ? 0 : 1;
}
