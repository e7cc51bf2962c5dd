// The grid pyramid of a cylinder pair and the batching of several pairs, every index table
// against brute force: neighbours within the radius with the nearest kept at the limit, shadow
// padding, pooling, upsampling, cross-epoch 1-NN, and the offsets and shadow remapping of a
// 3-cylinder batch.
#include <algorithm>
#include <cmath>
#include <set>

#include "common/rng.h"
#include "data/pyramid.h"
#include "geometry/grid_subsampling.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

// Points on a ground plane, a box roof and a wall: several densities, so limits are hit.
std::vector<float> randomScene(Rng& rng, std::size_t n, float extent) {
  std::vector<float> xyz;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = float(extent * uniform01(rng)), y = float(extent * uniform01(rng));
    const double u = uniform01(rng);
    float z = float(0.03 * standardNormal(rng));
    if (u < 0.3) z += 6.0f;                                    // roof layer
    if (u > 0.85) z = float(8 * uniform01(rng));               // wall / vegetation column
    xyz.insert(xyz.end(), {x, y, z});
  }
  return xyz;
}

float sq(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// One radius table (local indices) against brute force.
std::size_t checkRadiusTable(const IndexTable& t, const std::vector<float>& queries, const std::vector<float>& supports,
                      float radius, int limit) {
  const std::int64_t nq = std::int64_t(queries.size() / 3), ns = std::int64_t(supports.size() / 3);
  REQUIRE(t.rows == nq);
  REQUIRE(t.cols == limit);
  REQUIRE(std::int64_t(t.index.size()) == nq * limit);
  const float r2 = radius * radius, tol = 1e-4f * r2;
  std::size_t limited = 0;
  for (std::int64_t q = 0; q < nq; ++q) {
    const float* qp = &queries[3 * q];
    std::vector<float> within;
    for (std::int64_t s = 0; s < ns; ++s)
      if (sq(qp, &supports[3 * s]) <= r2) within.push_back(sq(qp, &supports[3 * s]));
    std::sort(within.begin(), within.end());
    std::set<std::int64_t> seen;
    std::int64_t count = 0;
    float worst = 0;
    for (std::int64_t c = 0; c < limit; ++c) {
      const std::int64_t v = t.index[q * limit + c];
      if (v == ns) {  // shadow: only after the real ones
        for (std::int64_t c2 = c; c2 < limit; ++c2) CHECK_EQ(t.index[q * limit + c2], ns);
        break;
      }
      REQUIRE(v >= 0 && v < ns);
      CHECK(seen.insert(v).second);
      const float d = sq(qp, &supports[3 * v]);
      CHECK(d <= r2 + tol);
      worst = std::max(worst, d);
      ++count;
    }
    const std::int64_t expected = std::min<std::int64_t>(limit, std::int64_t(within.size()));
    CHECK_EQ(count, expected);
    // The nearest are kept: the listed ones are the `count` smallest distances.
    if (count > 0 && count < std::int64_t(within.size())) {
      ++limited;
      CHECK(worst <= within[std::size_t(count)] + tol);
    }
  }
  return limited;  // rows where the limit cut neighbours within the radius
}

void checkNearestTable(const IndexTable& t, const std::vector<float>& queries, const std::vector<float>& targets) {
  const std::int64_t nq = std::int64_t(queries.size() / 3), nt = std::int64_t(targets.size() / 3);
  REQUIRE(t.rows == nq);
  REQUIRE(t.cols == 1);
  for (std::int64_t q = 0; q < nq; ++q) {
    float best = INFINITY;
    for (std::int64_t s = 0; s < nt; ++s) best = std::min(best, sq(&queries[3 * q], &targets[3 * s]));
    const std::int64_t v = t.index[std::size_t(q)];
    REQUIRE(v >= 0 && v < nt);
    CHECK(sq(&queries[3 * q], &targets[3 * v]) <= best * (1 + 1e-5f) + 1e-9f);
  }
}

PyramidSpec smallSpec() {
  PyramidSpec spec;
  spec.firstGridSize = 1.0f;
  spec.levels = 3;
  spec.maxNeighbours = {9, 12, 15};  // small: most rows hit the limit at level 0
  return spec;
}

}  // namespace

TEST_CASE("pyramid levels are the grid barycentres of the previous level") {
  Rng rng(3);
  std::vector<float> xyz = randomScene(rng, 1500, 20);
  const PyramidSpec spec = smallSpec();
  const EpochPyramid p = buildEpochPyramid(xyz, spec);
  REQUIRE(p.levels.size() == 3);
  CHECK(p.levels[0].points == xyz);  // level 0 is not subsampled again
  for (int l = 1; l < 3; ++l) {
    const std::vector<float>& finer = p.levels[std::size_t(l) - 1].points;
    CHECK_NEAR(p.levels[std::size_t(l)].gridSize, std::ldexp(1.0, l), 1e-6);
    CHECK(p.levels[std::size_t(l)].points == gridSubsamplePositions(finer.data(), finer.size() / 3, std::ldexp(1.0, l)));
    CHECK(p.levels[std::size_t(l)].size() < p.levels[std::size_t(l) - 1].size());
  }
  for (const PyramidLevel& level : p.levels) CHECK(level.batchOffsets == (std::vector<std::int64_t>{0, level.size()}));
  CHECK(p.levels[0].pooling.index.empty());
  CHECK(p.levels[0].upsampling.index.empty());
}

TEST_CASE("neighbour, pooling and upsampling tables equal brute force") {
  Rng rng(4);
  for (const bool tight : {true, false}) {
    PyramidSpec spec = smallSpec();
    if (!tight) spec.maxNeighbours = {400, 400, 400};  // never reached: every point within r listed
    const EpochPyramid p = buildEpochPyramid(randomScene(rng, 1200, 18), spec);
    for (int l = 0; l < 3; ++l) {
      const PyramidLevel& level = p.levels[std::size_t(l)];
      const std::size_t limited = checkRadiusTable(level.neighbours, level.points, level.points,
                                                   2.5f * level.gridSize, spec.maxNeighbours[std::size_t(l)]);
      if (l == 0) CHECK(tight ? limited > 100 : limited == 0);
      if (l == 0) continue;
      const PyramidLevel& finer = p.levels[std::size_t(l) - 1];
      checkRadiusTable(level.pooling, level.points, finer.points, 2.5f * finer.gridSize,
                       spec.maxNeighbours[std::size_t(l) - 1]);
      checkNearestTable(level.upsampling, finer.points, level.points);
    }
  }
}

TEST_CASE("the limit keeps the nearest neighbours and pads with the shadow index") {
  // A query with 5 supports at known distances, limit 3: keeps the 3 nearest; a lone point far
  // from the others gets itself then shadows.
  std::vector<float> xyz = {0, 0, 0, 0.3f, 0, 0, 0, 0.5f, 0, 0, 0, 0.7f, 0.9f, 0, 0, 100, 100, 100};
  PyramidSpec spec;
  spec.levels = 1;
  spec.maxNeighbours = {3};
  const EpochPyramid p = buildEpochPyramid(xyz, spec);
  const IndexTable& t = p.levels[0].neighbours;
  CHECK((std::vector<std::int64_t>(t.index.begin(), t.index.begin() + 3) == std::vector<std::int64_t>{0, 1, 2}));
  CHECK((std::vector<std::int64_t>(t.index.begin() + 15, t.index.end()) == std::vector<std::int64_t>{5, 6, 6}));
}

TEST_CASE("cross-epoch nearest per level equals brute force") {
  Rng rng(5);
  const PyramidSpec spec = smallSpec();
  const EpochPyramid e1 = buildEpochPyramid(randomScene(rng, 900, 16), spec);
  const EpochPyramid e2 = buildEpochPyramid(randomScene(rng, 700, 16), spec);
  const std::vector<IndexTable> cross = crossEpochNearest(e1, e2);
  REQUIRE(cross.size() == 3);
  for (std::size_t l = 0; l < 3; ++l) checkNearestTable(cross[l], e2.levels[l].points, e1.levels[l].points);
}

namespace {
CylinderPair randomPair(Rng& rng, std::size_t n1, std::size_t n2, std::uint32_t tile) {
  CylinderPair pair;
  pair.tile = tile;
  pair.centre = {float(tile) * 10.0f, 1.0f, -1};
  pair.xyz1 = randomScene(rng, n1, 14);
  pair.xyz2 = randomScene(rng, n2, 14);
  pair.featureChannels = 2;
  for (std::size_t i = 0; i < n1; ++i) pair.features1.insert(pair.features1.end(), {1.0f, float(i)});
  for (std::size_t i = 0; i < n2; ++i) pair.features2.insert(pair.features2.end(), {1.0f, -float(i)});
  for (std::size_t i = 0; i < n2; ++i) {
    pair.sourceIndex2.push_back(std::uint32_t(1000 * tile + i));
    pair.labels2.push_back(std::int32_t(tile));
  }
  return pair;
}

// Concatenated table == per-cylinder table shifted by the target offset, shadows remapped.
void checkConcatenated(const IndexTable& all, const std::vector<const IndexTable*>& parts,
                       const std::vector<std::int64_t>& partTargetRows) {
  std::int64_t total = 0;
  for (const std::int64_t r : partTargetRows) total += r;
  std::int64_t row = 0, targetOffset = 0;
  for (std::size_t b = 0; b < parts.size(); ++b) {
    const IndexTable& part = *parts[b];
    REQUIRE(part.cols == all.cols);
    for (std::int64_t r = 0; r < part.rows; ++r, ++row)
      for (std::int64_t c = 0; c < part.cols; ++c) {
        const std::int64_t local = part.index[std::size_t(r * part.cols + c)];
        const std::int64_t global = all.index[std::size_t(row * all.cols + c)];
        if (local == partTargetRows[b]) {
          CHECK_EQ(global, total);
        } else {
          CHECK_EQ(global, local + targetOffset);
          // Stays inside its own cylinder.
          CHECK(global >= targetOffset && global < targetOffset + partTargetRows[b]);
        }
      }
    targetOffset += partTargetRows[b];
  }
  CHECK_EQ(row, all.rows);
}
}  // namespace

TEST_CASE("a batch of 3 cylinders concatenates with offsets and remapped shadows") {
  Rng rng(6);
  const PyramidSpec spec = smallSpec();
  std::vector<NetworkBatch> singles;
  std::vector<NetworkBatch> copies;
  const std::size_t sizes[3][2] = {{600, 500}, {150, 260}, {420, 90}};
  for (std::uint32_t b = 0; b < 3; ++b) {
    singles.push_back(buildCylinderBatch(randomPair(rng, sizes[b][0], sizes[b][1], b), spec));
    copies.push_back(singles.back());
  }
  const NetworkBatch batch = concatenateBatches(std::move(copies));
  CHECK_EQ(batch.cylinders, 3);
  CHECK(batch.tileOfCylinder == (std::vector<std::uint32_t>{0, 1, 2}));
  CHECK(batch.centres == (std::vector<float>{0, 1, 10, 1, 20, 1}));
  for (const bool second : {false, true}) {
    const auto epochOf = [&](const NetworkBatch& x) -> const EpochPyramid& { return second ? x.epoch2 : x.epoch1; };
    const EpochPyramid& all = epochOf(batch);
    CHECK_EQ(all.featureChannels, 2);
    std::vector<float> features;
    for (const NetworkBatch& s : singles) features.insert(features.end(), epochOf(s).features.begin(), epochOf(s).features.end());
    CHECK(all.features == features);
    for (std::size_t l = 0; l < 3; ++l) {
      std::vector<std::int64_t> rows, finerRows, offsets{0};
      std::vector<const IndexTable*> nb, pool, up;
      std::vector<float> points;
      for (const NetworkBatch& s : singles) {
        const PyramidLevel& level = epochOf(s).levels[l];
        rows.push_back(level.size());
        offsets.push_back(offsets.back() + level.size());
        points.insert(points.end(), level.points.begin(), level.points.end());
        nb.push_back(&level.neighbours);
        pool.push_back(&level.pooling);
        up.push_back(&level.upsampling);
        if (l) finerRows.push_back(epochOf(s).levels[l - 1].size());
      }
      const PyramidLevel& level = all.levels[l];
      CHECK(level.batchOffsets == offsets);
      CHECK(level.points == points);
      checkConcatenated(level.neighbours, nb, rows);
      if (l) {
        checkConcatenated(level.pooling, pool, finerRows);
        checkConcatenated(level.upsampling, up, rows);
      }
    }
  }
  for (std::size_t l = 0; l < 3; ++l) {
    std::vector<const IndexTable*> parts;
    std::vector<std::int64_t> rows1;
    for (const NetworkBatch& s : singles) {
      parts.push_back(&s.crossNearest[l]);
      rows1.push_back(s.epoch1.levels[l].size());
    }
    checkConcatenated(batch.crossNearest[l], parts, rows1);
  }
  std::vector<std::uint32_t> source;
  std::vector<std::int32_t> labels;
  for (const NetworkBatch& s : singles) {
    source.insert(source.end(), s.sourceIndex2.begin(), s.sourceIndex2.end());
    labels.insert(labels.end(), s.labels2.begin(), s.labels2.end());
  }
  CHECK(batch.sourceIndex2 == source);
  CHECK(batch.labels2 == labels);
  // Concatenating batches of batches gives the same as one concatenation.
  std::vector<NetworkBatch> firstTwo{singles[0], singles[1]};
  const NetworkBatch nested = concatenateBatches({concatenateBatches(std::move(firstTwo)), singles[2]});
  for (std::size_t l = 0; l < 3; ++l) {
    CHECK(nested.epoch2.levels[l].neighbours.index == batch.epoch2.levels[l].neighbours.index);
    CHECK(nested.epoch1.levels[l].batchOffsets == batch.epoch1.levels[l].batchOffsets);
    CHECK(nested.crossNearest[l].index == batch.crossNearest[l].index);
  }
}

TEST_CASE("bad specs and mismatched parts are errors") {
  PyramidSpec spec;
  spec.levels = 5;
  spec.maxNeighbours = {25, 30};
  CHECK_THROWS_WITH(validatePyramidSpec(spec), "maxNeighbours has 2 entries");
  spec.maxNeighbours = {25, 30, 0, 38, 38};
  CHECK_THROWS_WITH(validatePyramidSpec(spec), "maxNeighbours[2]");
  spec = PyramidSpec{};
  spec.firstGridSize = 0;
  CHECK_THROWS_WITH(validatePyramidSpec(spec), "firstGridSize");
  CHECK_THROWS_WITH(buildEpochPyramid({}, PyramidSpec{}), "at least one point");
  Rng rng(7);
  CylinderPair a = randomPair(rng, 50, 50, 0), b = randomPair(rng, 50, 50, 1);
  b.labels2.clear();
  CHECK_THROWS_WITH(concatenateBatches({buildCylinderBatch(a, smallSpec()), buildCylinderBatch(b, smallSpec())}),
                    "some cylinders have labels");
}
