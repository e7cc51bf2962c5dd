// The change-balanced k-means fit (cluster/change_balance.h): the context's cells, the shares
// that flatten their histogram, the per-row draw, and what it is for: a rare context gets more
// of the K centroids.
#include <cmath>
#include <limits>
#include <numeric>

#include "cluster/change_balance.h"
#include "cluster/kmeans.h"
#include "common/rng.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("change balance: doubling bins from 0.5 m, one cell per (above, below, cloud-to-cloud)") {
  CHECK_EQ(changeBalanceCell(0, 0, 0), 0);
  CHECK_EQ(changeBalanceCell(0, 0, 0.49f), 0);
  CHECK_EQ(changeBalanceCell(0, 0, 0.5f), 1);
  CHECK_EQ(changeBalanceCell(0, 0, 1.0f), 2);
  CHECK_EQ(changeBalanceCell(0, 0, 7.9f), 4);
  CHECK_EQ(changeBalanceCell(0, 0, 8.0f), 5);
  CHECK_EQ(changeBalanceCell(0, 0, 500.0f), 5);
  CHECK_EQ(changeBalanceCell(0, 0, std::numeric_limits<float>::quiet_NaN()), 0);
  CHECK_EQ(changeBalanceCell(0, 0, -3.0f), 0);
  // A demolition (epoch 1 above), a hole (below) and a new roof (far from epoch 1) differ.
  CHECK_EQ(changeBalanceCell(3.0f, 0, 0), 3 * kChangeBalanceBins * kChangeBalanceBins);
  CHECK_EQ(changeBalanceCell(0, 3.0f, 0), 3 * kChangeBalanceBins);
  CHECK_EQ(changeBalanceCell(8, 8, 8), kChangeBalanceCells - 1);
}

TEST_CASE("change balance: the shares keep the asked part of the rows, min(n, c·sqrt(n)) per cell") {
  std::vector<double> counts(kChangeBalanceCells, 0.0);
  counts[0] = 100000;  // the unchanged ground
  counts[1] = 20000;
  counts[40] = 300;    // a few changed places
  counts[77] = 50;
  const double total = std::accumulate(counts.begin(), counts.end(), 0.0);
  const std::vector<double> keep = changeBalanceKeepShares(counts, 0.5);
  REQUIRE(keep.size() == counts.size());
  double kept = 0;
  for (std::size_t b = 0; b < counts.size(); ++b) kept += counts[b] * keep[b];
  CHECK_NEAR(kept, 0.5 * total, 1e-6 * total);
  CHECK_EQ(keep[40], 1.0);
  CHECK_EQ(keep[77], 1.0);
  CHECK(keep[0] < keep[1]);
  CHECK(keep[1] < 1.0);
  // Both reduced cells keep c·sqrt(n) rows for one c.
  CHECK_NEAR(counts[0] * keep[0] / std::sqrt(counts[0]), counts[1] * keep[1] / std::sqrt(counts[1]), 1e-6);
  for (double k : changeBalanceKeepShares(counts, 1.0)) CHECK_EQ(k, 1.0);
  for (double k : changeBalanceKeepShares(std::vector<double>(kChangeBalanceCells, 0.0), 0.5)) CHECK_EQ(k, 1.0);
  CHECK_THROWS_WITH(changeBalanceKeepShares({1.0, 2.0}, 0.5), "counts");
}

TEST_CASE("change balance: a row's draw depends on its id and the seed alone, at the asked rate") {
  int kept = 0, same = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const bool a = keepBalancedRow(std::uint64_t(i), 11, 0.3);
    CHECK(a == keepBalancedRow(std::uint64_t(i), 11, 0.3));
    kept += a;
    same += a == keepBalancedRow(std::uint64_t(i), 12, 0.3);
  }
  CHECK_NEAR(double(kept) / n, 0.3, 0.005);
  // Another seed draws other rows: agreement at chance, 0.3² + 0.7² = 0.58.
  CHECK_NEAR(double(same) / n, 0.58, 0.01);
  CHECK(keepBalancedRow(5, 11, 1.0));
  CHECK(!keepBalancedRow(5, 11, 0.0));
}

TEST_CASE("change balance: k-means on the balanced rows gives a rare context more centroids") {
  // 2-D features: 20 000 'unchanged' rows around the origin and 400 'changed' rows spread along a
  // line far away; K = 40. Fitted on every row, the line gets few centroids; on the balanced share
  // (each group its own cell), many more, and its rows lie closer to their centroids.
  Rng rng(3);
  std::vector<float> rows;
  std::vector<int> cell;
  std::vector<std::uint64_t> ids;
  for (int i = 0; i < 20000; ++i) {
    rows.push_back(float(standardNormal(rng)));
    rows.push_back(float(standardNormal(rng)));
    cell.push_back(0);
  }
  for (int i = 0; i < 400; ++i) {
    rows.push_back(float(20 + 40 * uniform01(rng)));
    rows.push_back(float(0.2 * standardNormal(rng)));
    cell.push_back(changeBalanceCell(0, 0, 9.0f));
  }
  std::vector<double> counts(kChangeBalanceCells, 0.0);
  for (int c : cell) ++counts[std::size_t(c)];
  const std::vector<double> keep = changeBalanceKeepShares(counts, 0.25);
  std::vector<float> fitted;
  for (std::size_t r = 0; r < cell.size(); ++r)
    if (keepBalancedRow(r, 99, keep[std::size_t(cell[r])])) fitted.insert(fitted.end(), {rows[2 * r], rows[2 * r + 1]});
  KMeansOptions o;
  o.k = 40;
  o.seed = 5;
  auto onTheLine = [](const KMeansResult& r) {
    int n = 0;
    for (int k = 0; k < r.k; ++k) n += r.centroids[std::size_t(2 * k)] > 10;
    return n;
  };
  auto lineError = [&](const KMeansResult& r) {  // mean squared distance of the line's rows
    double sum = 0;
    for (std::size_t i = 20000; i < cell.size(); ++i) {
      double best = 1e30;
      for (int k = 0; k < r.k; ++k) {
        const double dx = rows[2 * i] - r.centroids[std::size_t(2 * k)], dy = rows[2 * i + 1] - r.centroids[std::size_t(2 * k + 1)];
        best = std::min(best, dx * dx + dy * dy);
      }
      sum += best;
    }
    return sum / 400;
  };
  const KMeansResult all = kmeans(rows.data(), std::int64_t(cell.size()), 2, o);
  const KMeansResult balanced = kmeans(fitted.data(), std::int64_t(fitted.size() / 2), 2, o);
  CHECK(onTheLine(balanced) >= 2 * std::max(1, onTheLine(all)));
  CHECK(lineError(balanced) < 0.5 * lineError(all));
}
