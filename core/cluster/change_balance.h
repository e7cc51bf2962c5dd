// Which feature rows an epoch's k-means fits (training.kmeansChangeBalance). Changes are a few
// per cent of a survey's points, so k-means on every row spends almost all of its K centroids on
// the unchanged ground, roofs and trees, the more so the larger the area (at 1 km² a cluster
// holds ~6000 points on average). The rows are sorted into cells
// of their change context (epoch 1 above, below, the cloud-to-cloud distance, each in doubling
// bins), and each cell keeps c·√n of its n rows (all of a cell smaller than that): the
// histogram is flattened the way the loss weights flatten the clusters' sizes (1/√n). Every row
// is still assigned and votes; only the centroids move towards the rare contexts. Which rows are
// kept depends on the row's id and the seed alone, so ranks that split a chunk keep the rows one
// process keeps.
#pragma once

#include <cstdint>
#include <vector>

#include "common/process_group.h"

namespace dc3dcd {

inline constexpr int kChangeBalanceBins = 6;  // per context column: < 0.5 m, 0.5-1, 1-2, 2-4, 4-8, ≥ 8 m
inline constexpr int kChangeBalanceCells = kChangeBalanceBins * kChangeBalanceBins * kChangeBalanceBins;

// The cell of a row from its change context (metres; NaN or negative counts as 0).
int changeBalanceCell(float above, float below, float cloudToCloud);

// Per cell, the share of its rows to keep so that `share` of all rows are kept in total and each
// cell keeps min(n, c·√n). `counts` has kChangeBalanceCells entries; share in (0, 1].
std::vector<double> changeBalanceKeepShares(const std::vector<double>& counts, double share);

// Whether the row `id` of a cell kept at `keepShare` is fitted (a hash of the id and the seed).
bool keepBalancedRow(std::uint64_t id, std::uint64_t seed, double keepShare);

// The rows of one chunk the k-means fits: `rows` (n × d, n = ids.size()), each row's id and
// cell; `share` of all members' rows kept, the cells counted over all members of `ranks` (null:
// this process alone), so that members splitting a chunk keep the rows one process keeps on the
// whole of it. The kept rows go to `fitted` in order; returns how many were kept over all members.
double changeBalancedRows(const float* rows, const std::vector<std::uint64_t>& ids, const std::vector<std::uint8_t>& cells,
                          int d, double share, std::uint64_t seed, Collectives* ranks, std::vector<float>& fitted);

}  // namespace dc3dcd
