// Cluster tables for review tests: clusters with given ids and sizes (plan area = points, a unit
// box at x = id), or the table of per-point ids.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "review/cluster_statistics.h"

namespace reviewtest {

inline dc3dcd::ClusterStatsTable tableOfRows(const std::vector<std::pair<std::int32_t, std::int64_t>>& rows) {
  dc3dcd::ClusterStatsTable t;
  for (const auto& [id, n] : rows) {
    dc3dcd::ClusterStats s;
    s.id = id;
    s.points = n;
    s.planArea = double(n);
    s.bounds.extend(Eigen::Vector3d(id, 0, 0));
    s.bounds.extend(Eigen::Vector3d(id + 1.0, 1, 1));
    s.centroid = Eigen::Vector3d(id + 0.5, 0.5, 0.5);
    t.clusters.push_back(s);
    t.points += n;
  }
  return t;
}

inline dc3dcd::ClusterStatsTable tableOfIds(const std::vector<std::int32_t>& ids) {
  std::map<std::int32_t, std::int64_t> sizes;
  for (auto id : ids)
    if (id >= 0) ++sizes[id];
  return tableOfRows({sizes.begin(), sizes.end()});
}

}  // namespace reviewtest
