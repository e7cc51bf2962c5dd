#include "cluster/ward_merge.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

#include "common/error.h"

namespace dc3dcd {

WardMerge wardMerge(const float* centres, const std::vector<std::int64_t>& sizes, int k, int d, int groups) {
  if (groups < 1) throw Error("Ward merge: the number of groups must be >= 1");
  if (int(sizes.size()) != k) throw Error("Ward merge: one size per cluster expected");
  std::vector<int> live;
  for (int i = 0; i < k; ++i)
    if (sizes[std::size_t(i)] > 0) live.push_back(i);
  if (live.empty()) throw Error("Ward merge: every cluster is empty");
  const std::size_t n = live.size();
  // Ward distance of two singletons: n_a n_b / (n_a + n_b) · ‖c_a − c_b‖² (the SSE increase).
  std::vector<double> dist(n * n, 0.0), weight(n);
  for (std::size_t a = 0; a < n; ++a) weight[a] = double(sizes[std::size_t(live[a])]);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      double s = 0;
      for (int j = 0; j < d; ++j) {
        const double x = double(centres[std::size_t(live[a]) * d + j]) - centres[std::size_t(live[b]) * d + j];
        s += x * x;
      }
      dist[a * n + b] = dist[b * n + a] = weight[a] * weight[b] / (weight[a] + weight[b]) * s;
    }
  std::vector<std::size_t> root(n);
  std::iota(root.begin(), root.end(), 0);
  std::vector<char> alive(n, 1);
  WardMerge out;
  for (std::size_t remaining = n; remaining > std::size_t(groups); --remaining) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t ba = 0, bb = 0;
    for (std::size_t a = 0; a < n; ++a) {
      if (!alive[a]) continue;
      for (std::size_t b = a + 1; b < n; ++b)
        if (alive[b] && dist[a * n + b] < best) {  // strict: ties keep the smallest pair
          best = dist[a * n + b];
          ba = a;
          bb = b;
        }
    }
    // Lance–Williams for Ward: d(a∪b, c) = ((n_a+n_c) d(a,c) + (n_b+n_c) d(b,c) − n_c d(a,b)) / (n_a+n_b+n_c).
    for (std::size_t c = 0; c < n; ++c) {
      if (!alive[c] || c == ba || c == bb) continue;
      const double na = weight[ba], nb = weight[bb], nc = weight[c];
      const double v = ((na + nc) * dist[ba * n + c] + (nb + nc) * dist[bb * n + c] - nc * best) / (na + nb + nc);
      dist[ba * n + c] = dist[c * n + ba] = v;
    }
    weight[ba] += weight[bb];
    alive[bb] = 0;
    for (std::size_t& r : root)
      if (r == bb) r = ba;
    out.merges.emplace_back(live[ba], live[bb]);
    out.cost.push_back(best);
  }
  // Number the groups by their smallest member (live is ascending, so first appearance).
  std::vector<std::int32_t> groupOfRoot(n, -1);
  out.group.assign(std::size_t(k), -1);
  for (std::size_t a = 0; a < n; ++a) {
    if (groupOfRoot[root[a]] < 0) groupOfRoot[root[a]] = out.groups++;
    out.group[std::size_t(live[a])] = groupOfRoot[root[a]];
  }
  // Empty clusters: the group of the nearest non-empty centre.
  for (int i = 0; i < k; ++i) {
    if (out.group[std::size_t(i)] >= 0) continue;
    double best = std::numeric_limits<double>::infinity();
    for (int other : live) {
      double s = 0;
      for (int j = 0; j < d; ++j) {
        const double x = double(centres[std::size_t(i) * d + j]) - centres[std::size_t(other) * d + j];
        s += x * x;
      }
      if (s < best) {
        best = s;
        out.group[std::size_t(i)] = out.group[std::size_t(other)];
      }
    }
  }
  return out;
}

}  // namespace dc3dcd
