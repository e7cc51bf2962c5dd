// Data-pipeline benchmark: time to build one NetworkBatch (cylinder cut, augmentation, grid
// pyramid, all neighbour / pooling / upsampling / cross-epoch tables, concatenation) on a
// synthetic city (~10 pts/m² on horizontal surfaces, walls at half that), after dl0 = 1 m, for the
// CPU preset (3 levels 1/2/4 m, r = 20 m, batch 4, max neighbours 25/30/38) and the paper preset
// (5 levels, r = 50 m, batch 10, 25/30/38/38/38). One JSON object per line.
//   bench_data_pipeline [tile_size_m=300] [batches=10]
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "../data/synthetic_scene.h"
#include "data/batch_queue.h"
#include "data/cylinder_dataset.h"

using namespace dc3dcd;
using Clock = std::chrono::steady_clock;

namespace {

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
// Process CPU time (all threads): on a shared, loaded machine wall time mostly measures waiting.
double cpuMs() { return 1000.0 * double(std::clock()) / CLOCKS_PER_SEC; }

struct Preset {
  const char* name;
  int levels;
  float radius;
  int batch;
  std::vector<int> maxNeighbours;
};

void run(const Preset& preset, const EpochPair& pair, std::size_t rawPoints, int batches) {
  PyramidSpec spec;
  spec.firstGridSize = 1.0f;
  spec.levels = preset.levels;
  spec.maxNeighbours = preset.maxNeighbours;
  DatasetOptions options;
  options.firstGridSize = 1.0f;
  options.cylinderRadius = preset.radius;
  CylinderDataset data(options, spec);
  auto t0 = Clock::now();
  data.addTile(pair, "synthetic");
  const double setupMs = msSince(t0);

  double trainMs = 0, minTrain = 1e300;
  const double cpu0 = cpuMs();
  double points1 = 0, points2 = 0, cylinders = 0;
  std::vector<double> levelPoints(std::size_t(preset.levels), 0.0);
  for (int b = 0; b < batches; ++b) {
    t0 = Clock::now();
    const NetworkBatch batch = data.trainingBatch(kDefaultSeed, std::uint64_t(b), preset.batch);
    const double ms = msSince(t0);
    trainMs += ms;
    minTrain = std::min(minTrain, ms);
    points1 += double(batch.epoch1.levels[0].size());
    points2 += double(batch.epoch2.levels[0].size());
    cylinders += batch.cylinders;
    for (int l = 0; l < preset.levels; ++l) levelPoints[std::size_t(l)] += double(batch.epoch2.levels[std::size_t(l)].size());
  }
  const double trainCpuMs = (cpuMs() - cpu0) / batches;
  double gridMs = 0;
  std::vector<std::size_t> order(data.gridCylinders().size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = (i * 7919) % order.size();  // spread over the tile
  const int gridBatches = int(std::min<std::size_t>(std::size_t(batches), CylinderDataset::batchCount(order.size(), preset.batch)));
  for (int b = 0; b < gridBatches; ++b) {
    t0 = Clock::now();
    const NetworkBatch batch = data.gridBatch(order, std::uint64_t(b), preset.batch);
    gridMs += msSince(t0);
  }
  // Throughput of the prefetch queue with 2 workers (1 OpenMP thread each).
  BatchQueueOptions q;
  q.workers = 2;
  q.threadsPerWorker = 1;
  t0 = Clock::now();
  {
    BatchQueue queue([&](std::uint64_t i) { return data.trainingBatch(kDefaultSeed, i, preset.batch); },
                     std::uint64_t(batches), q);
    while (queue.next()) {}
  }
  const double queueMs = msSince(t0) / batches;

  std::string levels;
  for (int l = 0; l < preset.levels; ++l)
    levels += (l ? "," : "") + std::to_string(int(levelPoints[std::size_t(l)] / cylinders + 0.5));
  std::printf(
      "{\"bench\":\"data_pipeline\",\"preset\":\"%s\",\"levels\":%d,\"radius_m\":%.0f,\"batch\":%d,"
      "\"omp_threads\":%d,\"raw_points_per_epoch\":%zu,\"dl0_points_epoch2\":%zu,\"grid_cylinders\":%zu,"
      "\"setup_ms\":%.1f,\"train_batch_ms\":%.2f,\"train_batch_cpu_ms\":%.2f,\"train_batch_min_ms\":%.2f,\"grid_batch_ms\":%.2f,"
      "\"queue2_batch_ms\":%.2f,\"dl0_points_per_cylinder_epoch1\":%.0f,\"dl0_points_per_cylinder_epoch2\":%.0f,"
      "\"epoch2_points_per_cylinder_per_level\":[%s]}\n",
      preset.name, preset.levels, double(preset.radius), preset.batch, omp_get_max_threads(), rawPoints,
      data.tile(0).dl0Second.size(), data.gridCylinders().size(), setupMs, trainMs / batches, trainCpuMs, minTrain,
      gridBatches ? gridMs / gridBatches : 0.0, queueMs, points1 / cylinders, points2 / cylinders, levels.c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  test::SceneOptions scene;
  scene.size = argc > 1 ? std::atof(argv[1]) : 300.0;
  const int batches = argc > 2 ? std::atoi(argv[2]) : 10;
  scene.density = 10;
  scene.buildings = int(scene.size * scene.size / 1500);
  const auto t0 = Clock::now();
  const EpochPair pair = test::syntheticCity(scene);
  std::fprintf(stderr, "scene %.0f m: %zu + %zu raw points in %.0f ms\n", scene.size, pair.epoch1().size(),
               pair.epoch2().size(), msSince(t0));
  run({"cpu", 3, 20.0f, 4, {25, 30, 38}}, pair, pair.epoch2().size(), batches);
  run({"paper", 5, 50.0f, 10, {25, 30, 38, 38, 38}}, pair, pair.epoch2().size(), batches);
  return 0;
}
