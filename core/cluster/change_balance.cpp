#include "cluster/change_balance.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/rng.h"

namespace dc3dcd {

namespace {

int bin(float metres) {
  if (!(metres >= 0.5f)) return 0;  // NaN too
  const int b = 1 + int(std::floor(std::log2(double(metres) / 0.5)));
  return std::min(b, kChangeBalanceBins - 1);
}

double keptRows(const std::vector<double>& counts, double c) {
  double kept = 0;
  for (double n : counts) kept += std::min(n, c * std::sqrt(n));
  return kept;
}

}  // namespace

int changeBalanceCell(float above, float below, float cloudToCloud) {
  return (bin(above) * kChangeBalanceBins + bin(below)) * kChangeBalanceBins + bin(cloudToCloud);
}

std::vector<double> changeBalanceKeepShares(const std::vector<double>& counts, double share) {
  if (counts.size() != std::size_t(kChangeBalanceCells)) throw std::invalid_argument("changeBalanceKeepShares: counts");
  std::vector<double> keep(counts.size(), 1.0);
  const double total = std::accumulate(counts.begin(), counts.end(), 0.0);
  if (total <= 0 || share >= 1) return keep;
  // keptRows grows with c from 0 to total: bisect for the c that keeps share · total.
  double lo = 0, hi = 1;
  while (keptRows(counts, hi) < share * total) hi *= 2;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (keptRows(counts, mid) < share * total ? lo : hi) = mid;
  }
  for (std::size_t b = 0; b < counts.size(); ++b)
    if (counts[b] > 0) keep[b] = std::min(1.0, hi / std::sqrt(counts[b]));
  return keep;
}

bool keepBalancedRow(std::uint64_t id, std::uint64_t seed, double keepShare) {
  if (keepShare >= 1) return true;
  // The top 53 bits of a mixed 64-bit value: uniform in [0, 1).
  const double u = double(deriveSeed(seed, id) >> 11) * 0x1.0p-53;
  return u < keepShare;
}

double changeBalancedRows(const float* rows, const std::vector<std::uint64_t>& ids, const std::vector<std::uint8_t>& cells,
                          int d, double share, std::uint64_t seed, Collectives* ranks, std::vector<float>& fitted) {
  if (cells.size() != ids.size()) throw std::invalid_argument("changeBalancedRows: one cell per row");
  std::vector<double> counts(std::size_t(kChangeBalanceCells), 0.0);
  for (std::uint8_t c : cells) ++counts.at(c);
  if (ranks) ranks->allreduceSum(counts.data(), counts.size());
  const std::vector<double> keep = changeBalanceKeepShares(counts, share);
  fitted.clear();
  const std::size_t dim = std::size_t(d);
  for (std::size_t r = 0; r < ids.size(); ++r)
    if (keepBalancedRow(ids[r], seed, keep[cells[r]])) fitted.insert(fitted.end(), rows + r * dim, rows + (r + 1) * dim);
  double kept = double(fitted.size() / dim);
  if (ranks) ranks->allreduceSum(&kept, 1);
  return kept;
}

}  // namespace dc3dcd
