#include "data/pyramid.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <omp.h>

#include "common/error.h"
#include "geometry/grid_subsampling.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {

// Below this many queries a table is built on the calling thread: forking an OpenMP team per
// small cylinder table costs more than the searches (and spins on a loaded machine).
constexpr std::size_t kParallelQueries = 4096;

class ScopedSerialBelow {
 public:
  explicit ScopedSerialBelow(std::size_t queries) : saved_(omp_get_max_threads()) {
    if (queries < kParallelQueries) omp_set_num_threads(1);
  }
  ~ScopedSerialBelow() { omp_set_num_threads(saved_); }

 private:
  int saved_;
};

// kd-tree rows (local indices, kNoNeighbour padding) → IndexTable with the shadow convention.
IndexTable toIndexTable(const NeighbourTable& t, std::int64_t shadow) {
  IndexTable out;
  out.rows = std::int64_t(t.rows);
  out.cols = std::int64_t(t.cols);
  out.index.resize(t.index.size());
  for (std::size_t i = 0; i < t.index.size(); ++i)
    out.index[i] = t.index[i] == kNoNeighbour ? shadow : std::int64_t(t.index[i]);
  return out;
}

IndexTable nearestTable(const KdTree& targets, const std::vector<float>& queries) {
  const ScopedSerialBelow serial(queries.size() / 3);
  const std::vector<std::uint32_t> nn = targets.nearestBatch(queries.data(), queries.size() / 3);
  IndexTable out;
  out.rows = std::int64_t(nn.size());
  out.cols = 1;
  out.index.assign(nn.begin(), nn.end());
  return out;
}

IndexTable radiusTable(const KdTree& supports, const std::vector<float>& queries, float radius, int limit) {
  const ScopedSerialBelow serial(queries.size() / 3);
  return toIndexTable(supports.radiusBatch(queries.data(), queries.size() / 3, radius, std::size_t(limit)),
                      std::int64_t(supports.size()));
}

}  // namespace

void validatePyramidSpec(const PyramidSpec& spec) {
  if (spec.levels < 1) throw Error("pyramid: levels must be >= 1, found " + std::to_string(spec.levels));
  if (!(spec.firstGridSize > 0) || !std::isfinite(spec.firstGridSize))
    throw Error("pyramid: firstGridSize (dl0) must be > 0, found " + std::to_string(spec.firstGridSize));
  if (!(spec.radiusFactor > 0) || !std::isfinite(spec.radiusFactor))
    throw Error("pyramid: radiusFactor must be > 0, found " + std::to_string(spec.radiusFactor));
  if (spec.maxNeighbours.size() < std::size_t(spec.levels))
    throw Error("pyramid: maxNeighbours has " + std::to_string(spec.maxNeighbours.size()) +
                " entries, expected one per level (" + std::to_string(spec.levels) + ")");
  for (std::size_t l = 0; l < std::size_t(spec.levels); ++l)
    if (spec.maxNeighbours[l] < 1)
      throw Error("pyramid: maxNeighbours[" + std::to_string(l) + "] must be >= 1, found " +
                  std::to_string(spec.maxNeighbours[l]));
}

float levelGridSize(const PyramidSpec& spec, int level) { return spec.firstGridSize * std::ldexp(1.0f, level); }

EpochPyramid buildEpochPyramid(std::vector<float> level0, const PyramidSpec& spec) {
  validatePyramidSpec(spec);
  if (level0.empty() || level0.size() % 3) throw Error("pyramid: a cylinder epoch needs at least one point");
  EpochPyramid pyramid;
  pyramid.levels.resize(std::size_t(spec.levels));
  std::vector<KdTree> trees;
  trees.reserve(std::size_t(spec.levels));
  for (int l = 0; l < spec.levels; ++l) {
    PyramidLevel& level = pyramid.levels[std::size_t(l)];
    level.gridSize = levelGridSize(spec, l);
    if (l == 0) {
      level.points = std::move(level0);
    } else {
      const std::vector<float>& finer = pyramid.levels[std::size_t(l) - 1].points;
      level.points = gridSubsamplePositions(finer.data(), finer.size() / 3, level.gridSize);
    }
    level.batchOffsets = {0, level.size()};
    trees.emplace_back(level.points.data(), std::size_t(level.size()), 3);
    level.neighbours = radiusTable(trees.back(), level.points, spec.radiusFactor * level.gridSize,
                                   spec.maxNeighbours[std::size_t(l)]);
    if (l == 0) continue;
    const PyramidLevel& finer = pyramid.levels[std::size_t(l) - 1];
    level.pooling = radiusTable(trees[std::size_t(l) - 1], level.points, spec.radiusFactor * finer.gridSize,
                                spec.maxNeighbours[std::size_t(l) - 1]);
    level.upsampling = nearestTable(trees.back(), finer.points);
  }
  return pyramid;
}

std::vector<IndexTable> crossEpochNearest(const EpochPyramid& epoch1, const EpochPyramid& epoch2) {
  if (epoch1.levels.size() != epoch2.levels.size()) throw Error("pyramid: the epochs have different level counts");
  std::vector<IndexTable> out;
  for (std::size_t l = 0; l < epoch1.levels.size(); ++l) {
    const std::vector<float>& p1 = epoch1.levels[l].points;
    out.push_back(nearestTable(KdTree(p1.data(), p1.size() / 3, 3), epoch2.levels[l].points));
  }
  return out;
}

NetworkBatch buildCylinderBatch(CylinderPair pair, const PyramidSpec& spec) {
  const std::size_t n1 = pair.xyz1.size() / 3, n2 = pair.xyz2.size() / 3;
  const std::size_t channels = std::size_t(pair.featureChannels);
  if (pair.features1.size() != n1 * channels || pair.features2.size() != n2 * channels)
    throw Error("cylinder pair: features do not match the points (" + std::to_string(channels) + " channels)");
  if (pair.sourceIndex2.size() != n2 || (!pair.labels2.empty() && pair.labels2.size() != n2))
    throw Error("cylinder pair: source indices or labels do not match the epoch-2 points");
  NetworkBatch batch;
  batch.epoch1 = buildEpochPyramid(std::move(pair.xyz1), spec);
  batch.epoch2 = buildEpochPyramid(std::move(pair.xyz2), spec);
  batch.epoch1.features = std::move(pair.features1);
  batch.epoch2.features = std::move(pair.features2);
  batch.epoch1.featureChannels = batch.epoch2.featureChannels = pair.featureChannels;
  batch.crossNearest = crossEpochNearest(batch.epoch1, batch.epoch2);
  batch.sourceIndex2 = std::move(pair.sourceIndex2);
  batch.labels2 = std::move(pair.labels2);
  batch.cylinders = 1;
  batch.tileOfCylinder = {pair.tile};
  batch.centres = {pair.centre.x, pair.centre.y};
  return batch;
}

// ---- Concatenation ----------------------------------------------------------------------------

namespace {

// Appends `part` (indices local to a target of `partTargetRows` rows) shifted by `targetOffset`;
// local shadow slots become `totalTargetRows`.
void appendTable(IndexTable& out, const IndexTable& part, std::int64_t partTargetRows, std::int64_t targetOffset,
                 std::int64_t totalTargetRows) {
  if (out.rows == 0 && out.index.empty()) out.cols = part.cols;
  if (part.cols != out.cols)
    throw Error("batch: index tables of different widths (" + std::to_string(part.cols) + " vs " +
                std::to_string(out.cols) + ")");
  out.rows += part.rows;
  for (const std::int64_t v : part.index)
    out.index.push_back(v == partTargetRows ? totalTargetRows : v + targetOffset);
}

std::vector<std::int64_t> levelRows(const std::vector<NetworkBatch>& parts, bool second, std::size_t level) {
  std::vector<std::int64_t> rows;
  for (const NetworkBatch& p : parts) rows.push_back((second ? p.epoch2 : p.epoch1).levels[level].size());
  return rows;
}

EpochPyramid concatenateEpoch(const std::vector<NetworkBatch>& parts, bool second) {
  const auto epochOf = [&](const NetworkBatch& b) -> const EpochPyramid& { return second ? b.epoch2 : b.epoch1; };
  const EpochPyramid& first = epochOf(parts.front());
  EpochPyramid out;
  out.featureChannels = first.featureChannels;
  out.levels.resize(first.levels.size());
  for (std::size_t l = 0; l < out.levels.size(); ++l) {
    const std::vector<std::int64_t> rows = levelRows(parts, second, l);
    const std::vector<std::int64_t> finerRows = l ? levelRows(parts, second, l - 1) : std::vector<std::int64_t>{};
    std::int64_t total = 0, totalFiner = 0;
    for (std::size_t b = 0; b < parts.size(); ++b) {
      total += rows[b];
      if (l) totalFiner += finerRows[b];
    }
    PyramidLevel& level = out.levels[l];
    level.gridSize = first.levels[l].gridSize;
    level.batchOffsets = {0};
    // Reserve once: growing by each part's exact size would copy the tables B times.
    std::size_t points = 0, neighbours = 0, pooling = 0, upsampling = 0;
    for (const NetworkBatch& p : parts) {
      const PyramidLevel& part = epochOf(p).levels[l];
      points += part.points.size();
      neighbours += part.neighbours.index.size();
      pooling += part.pooling.index.size();
      upsampling += part.upsampling.index.size();
    }
    level.points.reserve(points);
    level.neighbours.index.reserve(neighbours);
    level.pooling.index.reserve(pooling);
    level.upsampling.index.reserve(upsampling);
    std::int64_t offset = 0, finerOffset = 0;
    for (std::size_t b = 0; b < parts.size(); ++b) {
      const PyramidLevel& part = epochOf(parts[b]).levels[l];
      level.points.insert(level.points.end(), part.points.begin(), part.points.end());
      for (std::size_t c = 1; c < part.batchOffsets.size(); ++c) level.batchOffsets.push_back(offset + part.batchOffsets[c]);
      appendTable(level.neighbours, part.neighbours, rows[b], offset, total);
      if (l) {
        appendTable(level.pooling, part.pooling, finerRows[b], finerOffset, totalFiner);
        appendTable(level.upsampling, part.upsampling, rows[b], offset, total);
      }
      offset += rows[b];
      if (l) finerOffset += finerRows[b];
    }
  }
  std::size_t features = 0;
  for (const NetworkBatch& p : parts) features += epochOf(p).features.size();
  out.features.reserve(features);
  for (const NetworkBatch& p : parts) {
    const EpochPyramid& e = epochOf(p);
    out.features.insert(out.features.end(), e.features.begin(), e.features.end());
  }
  return out;
}

void checkCompatible(const NetworkBatch& a, const NetworkBatch& b) {
  if (a.epoch1.levels.size() != b.epoch1.levels.size() || a.epoch2.levels.size() != b.epoch2.levels.size())
    throw Error("batch: cylinders with different pyramid depths");
  if (a.epoch1.featureChannels != b.epoch1.featureChannels || a.epoch2.featureChannels != b.epoch2.featureChannels)
    throw Error("batch: cylinders with different feature channels");
  if (a.labels2.empty() != b.labels2.empty()) throw Error("batch: some cylinders have labels, others not");
}

}  // namespace

NetworkBatch concatenateBatches(std::vector<NetworkBatch> parts) {
  if (parts.empty()) throw Error("batch: no cylinder to batch");
  if (parts.size() == 1) return std::move(parts.front());
  for (const NetworkBatch& p : parts) checkCompatible(parts.front(), p);
  NetworkBatch out;
  out.epoch1 = concatenateEpoch(parts, false);
  out.epoch2 = concatenateEpoch(parts, true);
  out.crossNearest.resize(parts.front().crossNearest.size());
  for (std::size_t l = 0; l < out.crossNearest.size(); ++l) {
    const std::vector<std::int64_t> rows1 = levelRows(parts, false, l);
    std::int64_t total1 = 0;
    for (const std::int64_t r : rows1) total1 += r;
    std::int64_t offset1 = 0;
    std::size_t size = 0;
    for (const NetworkBatch& p : parts) size += p.crossNearest[l].index.size();
    out.crossNearest[l].index.reserve(size);
    for (std::size_t b = 0; b < parts.size(); ++b) {
      appendTable(out.crossNearest[l], parts[b].crossNearest[l], rows1[b], offset1, total1);
      offset1 += rows1[b];
    }
  }
  std::size_t points2 = 0;
  for (const NetworkBatch& p : parts) points2 += p.sourceIndex2.size();
  out.sourceIndex2.reserve(points2);
  out.labels2.reserve(parts.front().labels2.empty() ? 0 : points2);
  for (NetworkBatch& p : parts) {
    out.sourceIndex2.insert(out.sourceIndex2.end(), p.sourceIndex2.begin(), p.sourceIndex2.end());
    out.labels2.insert(out.labels2.end(), p.labels2.begin(), p.labels2.end());
    out.tileOfCylinder.insert(out.tileOfCylinder.end(), p.tileOfCylinder.begin(), p.tileOfCylinder.end());
    out.centres.insert(out.centres.end(), p.centres.begin(), p.centres.end());
    out.cylinders += p.cylinders;
  }
  return out;
}

}  // namespace dc3dcd
