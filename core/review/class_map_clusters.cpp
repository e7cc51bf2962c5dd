#include "review/class_map_clusters.h"

#include <algorithm>
#include <string>

#include "common/error.h"
#include "review/change_mapping.h"
#include "review/review_session.h"

namespace dc3dcd {

namespace {
int classOrNone(int code) { return code < 0 || code == 255 ? kUnassigned : code; }
}  // namespace

ClassMapClusters clustersOfClassMap(const std::vector<std::int32_t>& cluster, const std::vector<int>& code) {
  if (cluster.size() != code.size())
    throw Error("class map: " + std::to_string(code.size()) + " classes for " + std::to_string(cluster.size()) +
                " clustered points");
  // Points per (cluster, class): a cluster's parts are few (a handful of classes).
  std::map<std::int32_t, std::map<int, std::int64_t>> parts;
  std::int32_t maxId = -1;
  for (std::size_t i = 0; i < cluster.size(); ++i) {
    if (cluster[i] < 0) continue;
    ++parts[cluster[i]][classOrNone(code[i])];
    maxId = std::max(maxId, cluster[i]);
  }
  ClassMapClusters out;
  std::map<std::pair<std::int32_t, int>, std::int32_t> idOf;
  std::int32_t next = maxId + 1;
  for (const auto& [id, byClass] : parts) {
    // The most common class keeps the id (ties: the smaller code, for the same result every time).
    auto keep = byClass.begin();
    for (auto it = byClass.begin(); it != byClass.end(); ++it)
      if (it->second > keep->second) keep = it;
    for (const auto& [cls, points] : byClass) {
      const std::int32_t newId = cls == keep->first ? id : next++;
      idOf[{id, cls}] = newId;
      out.classOf[newId] = cls;
    }
    out.splitClusters += byClass.size() > 1;
  }
  out.clusterOfPoint.resize(cluster.size(), -1);
  for (std::size_t i = 0; i < cluster.size(); ++i)
    if (cluster[i] >= 0) out.clusterOfPoint[i] = idOf.at({cluster[i], classOrNone(code[i])});
  return out;
}

int nameClassMapClusters(ReviewSession& session, const std::map<std::int32_t, int>& classOf) {
  std::map<int, std::vector<std::int32_t>> byClass;
  for (const auto& [id, cls] : classOf)
    if (cls != kUnassigned && session.cluster(id)) byClass[cls].push_back(id);
  int named = 0;
  for (const auto& [cls, ids] : byClass) {
    session.assignBatch(ids, cls);
    named += int(ids.size());
  }
  return named;
}

}  // namespace dc3dcd
