// Whole-cloud prediction: summed log-probabilities → argmax per dl0 point against brute force
// (dense and streaming with cover counts), the memory cap, and the transfer to raw points (own
// voxel, 1-NN fallback for uncovered voxels); plus a grid pass over a dataset that finalises
// every point exactly at its last covering cylinder.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "data/cylinder_dataset.h"
#include "data/prediction_accumulator.h"
#include "synthetic_scene.h"
#include "testing.h"

using namespace dc3dcd;

namespace {

struct Visit {
  std::vector<std::uint32_t> points;
  std::vector<float> logProbs;
};

// Random "cylinders": contiguous windows over points sorted along a line (spatial order).
std::vector<Visit> randomVisits(Rng& rng, std::size_t n, int k, std::size_t visits, std::size_t window) {
  std::vector<Visit> out;
  for (std::size_t v = 0; v < visits; ++v) {
    Visit visit;
    const std::size_t start = std::size_t(double(v) / double(visits) * double(n - window));
    for (std::size_t i = start; i < start + window; ++i)
      if (uniform01(rng) < 0.8) visit.points.push_back(std::uint32_t(i));
    for (std::size_t r = 0; r < visit.points.size() * std::size_t(k); ++r) visit.logProbs.push_back(float(-5 * uniform01(rng)));
    out.push_back(std::move(visit));
  }
  return out;
}

std::vector<std::int32_t> bruteArgmax(const std::vector<Visit>& visits, std::size_t n, int k,
                                      std::vector<std::uint32_t>& covered) {
  std::vector<double> sums(n * std::size_t(k), 0.0);
  covered.assign(n, 0);
  for (const Visit& v : visits)
    for (std::size_t r = 0; r < v.points.size(); ++r) {
      ++covered[v.points[r]];
      for (int c = 0; c < k; ++c) sums[v.points[r] * std::size_t(k) + std::size_t(c)] += v.logProbs[r * std::size_t(k) + std::size_t(c)];
    }
  std::vector<std::int32_t> out(n, -1);
  for (std::size_t p = 0; p < n; ++p)
    if (covered[p]) out[p] = std::int32_t(std::max_element(&sums[p * std::size_t(k)], &sums[p * std::size_t(k)] + k) - &sums[p * std::size_t(k)]);
  return out;
}

}  // namespace

TEST_CASE("argmax of summed log-probabilities equals brute force, dense and streaming") {
  Rng rng(21);
  const std::size_t n = 3000;
  const int k = 37;
  const std::vector<Visit> visits = randomVisits(rng, n, k, 120, 300);
  std::vector<std::uint32_t> covered;
  const std::vector<std::int32_t> expected = bruteArgmax(visits, n, k, covered);
  CHECK(std::count(covered.begin(), covered.end(), 0u) > 0);  // some points never covered

  PredictionAccumulator dense(n, k);
  for (const Visit& v : visits) dense.add(v.points.data(), v.points.size(), v.logProbs.data());
  const CloudPrediction a = dense.finish();
  CHECK(a.cluster == expected);
  CHECK(a.covered == covered);

  std::vector<std::uint16_t> cover(covered.begin(), covered.end());
  PredictionAccumulator streaming(n, k, cover);
  for (const Visit& v : visits) streaming.add(v.points.data(), v.points.size(), v.logProbs.data());
  CHECK_EQ(streaming.livePoints(), 0u);           // every point finalised at its last cylinder
  CHECK(streaming.peakLivePoints() < n / 2);      // only a moving window was alive
  const CloudPrediction b = streaming.finish();
  CHECK(b.cluster == expected);
  CHECK(b.covered == covered);
}

TEST_CASE("ties go to the smallest cluster; misuse is an error") {
  PredictionAccumulator acc(2, 3);
  const std::uint32_t pts[2] = {0, 1};
  const float lp[6] = {-1, -0.5f, -0.5f, -2, -2, -2};
  acc.add(pts, 2, lp);
  const CloudPrediction p = acc.finish();
  CHECK(p.cluster == (std::vector<std::int32_t>{1, 0}));
  CHECK_THROWS_WITH(PredictionAccumulator(5, 3, {1, 1}), "2 cover counts for 5 points");
  PredictionAccumulator once(2, 3, {1, 1});
  once.add(pts, 1, lp);
  CHECK_THROWS_WITH(once.add(pts, 1, lp), "more cylinders (2) than its cover count (1)");
  PredictionAccumulator capped(5000, 100, {}, 100 * 2000);  // room for 2000 live points
  std::vector<std::uint32_t> many(3000);
  std::iota(many.begin(), many.end(), 0u);
  std::vector<float> zeros(3000 * 100, 0.0f);
  CHECK_THROWS_WITH(capped.add(many.data(), many.size(), zeros.data()), "waiting for their last cylinder");
  const std::uint32_t bad = 9;
  CHECK_THROWS_WITH(acc.add(&bad, 1, lp), "after finish");
}

TEST_CASE("raw points take their voxel's prediction, uncovered voxels the nearest covered one") {
  // dl0 points at x = 0, 1, 2, 3; voxel 2 never covered.
  const std::vector<float> dl0 = {0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0};
  CloudPrediction pred;
  pred.cluster = {5, 6, -1, 8};
  pred.covered = {1, 2, 0, 1};
  // Raw point 1 is nearer to voxel 1's barycentre but belongs to voxel 0 (own voxel wins);
  // raw points of voxel 2 go to the nearest covered dl0 point (x = 1 or x = 3).
  const std::vector<float> raw = {0.1f, 0, 0, 0.6f, 0, 0, 1.9f, 0, 0, 2.2f, 0, 0, 2.9f, 0, 0};
  const std::vector<std::uint32_t> voxelOf = {0, 0, 2, 2, 3};
  CHECK(transferToRawPoints(pred, dl0.data(), raw.data(), voxelOf) == (std::vector<std::int32_t>{5, 5, 6, 8, 8}));
  CloudPrediction none;
  none.cluster.assign(4, -1);
  none.covered.assign(4, 0);
  CHECK(transferToRawPoints(none, dl0.data(), raw.data(), voxelOf) == (std::vector<std::int32_t>(5, -1)));
  const std::vector<std::uint32_t> badVoxel = {0, 0, 9, 2, 3};
  CHECK_THROWS_WITH(transferToRawPoints(pred, dl0.data(), raw.data(), badVoxel), "maps to no dl0 point");
}

TEST_CASE("a grid pass over a dataset finalises each point at its last cylinder") {
  PyramidSpec spec;
  spec.levels = 2;
  spec.maxNeighbours = {25, 30};
  DatasetOptions o;
  o.cylinderRadius = 8;
  CylinderDataset data(o, spec);
  test::SceneOptions s;
  s.size = 80;
  s.density = 3;
  const EpochPair pair = test::syntheticCity(s);
  data.addTile(pair, "tile");
  const DatasetTile& tile = data.tile(0);
  const int k = 6;
  std::vector<std::size_t> order(data.gridCylinders().size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  // Fake network: log-probabilities depend on the point and the cylinder.
  const auto logProbs = [&](const NetworkBatch& b) {
    std::vector<float> out;
    for (std::size_t c = 0; c < std::size_t(b.cylinders); ++c)
      for (std::int64_t i = b.epoch2.levels[0].batchOffsets[c]; i < b.epoch2.levels[0].batchOffsets[c + 1]; ++i)
        for (int j = 0; j < k; ++j)
          out.push_back(-float(std::fabs(std::sin(0.37 * double(b.sourceIndex2[std::size_t(i)]) + j + 0.01 * b.centres[2 * c]))));
    return out;
  };
  PredictionAccumulator streaming(tile.dl0Second.size(), k, data.gridCoverCounts(0));
  PredictionAccumulator dense(tile.dl0Second.size(), k);
  for (std::size_t b = 0; b < CylinderDataset::batchCount(order.size(), 4); ++b) {
    const NetworkBatch batch = data.gridBatch(order, b, 4);
    const std::vector<float> lp = logProbs(batch);
    streaming.add(batch.sourceIndex2.data(), batch.sourceIndex2.size(), lp.data());
    dense.add(batch.sourceIndex2.data(), batch.sourceIndex2.size(), lp.data());
  }
  CHECK_EQ(streaming.livePoints(), 0u);
  CHECK(streaming.peakLivePoints() < tile.dl0Second.size());
  const CloudPrediction a = streaming.finish(), d = dense.finish();
  CHECK(a.cluster == d.cluster);
  CHECK(a.covered == d.covered);
  const std::vector<std::uint16_t> cover = data.gridCoverCounts(0);
  CHECK(std::equal(cover.begin(), cover.end(), a.covered.begin()));
  const std::vector<std::int32_t> raw = transferToRawPoints(a, tile.dl0Second.positions(), pair.epoch2().positions(), tile.voxelOfRaw2);
  REQUIRE(raw.size() == pair.epoch2().size());
  for (std::size_t i = 0; i < raw.size(); i += 11) CHECK_EQ(raw[i], a.cluster[tile.voxelOfRaw2[i]]);
}
