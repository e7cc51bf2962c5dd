#include "review/cluster_tree.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "cluster/ward_merge.h"
#include "common/error.h"

namespace dc3dcd {

std::vector<float> ClusterTree::statisticsSpace(const ClusterStatsTable& table, int& dims) {
  const DescriptorScaling z = DescriptorScaling::fit(table);
  dims = z.dims();
  std::vector<float> out;
  for (const ClusterStats& s : table.clusters) {
    std::vector<float> row = z.apply(s);
    for (int c = 0; c < 2; ++c) row[std::size_t(c)] *= kChangeColumnWeight;  // height change, newness
    out.insert(out.end(), row.begin(), row.end());
  }
  return out;
}

ClusterTree ClusterTree::build(const ClusterStatsTable& table, const ClusterCentroids* centroids) {
  if (table.clusters.empty()) throw Error("cluster tree: no cluster");
  const int k = int(table.clusters.size());
  ClusterTree t;
  std::vector<float> space;
  int dims = 0;
  if (centroids) {
    if (centroids->dims < 1 || centroids->values.size() != centroids->ids.size() * std::size_t(centroids->dims))
      throw Error("cluster tree: the centroids are not ids × dims values");
    std::map<std::int32_t, std::size_t> rowOf;
    for (std::size_t r = 0; r < centroids->ids.size(); ++r) rowOf[centroids->ids[r]] = r;
    dims = centroids->dims;
    space.resize(std::size_t(k) * std::size_t(dims));
    for (int c = 0; c < k; ++c) {
      auto it = rowOf.find(table.clusters[std::size_t(c)].id);
      if (it == rowOf.end())
        throw Error("cluster tree: no centroid for cluster " + std::to_string(table.clusters[std::size_t(c)].id));
      std::copy_n(centroids->values.begin() + std::ptrdiff_t(it->second * std::size_t(dims)), dims,
                  space.begin() + std::ptrdiff_t(std::size_t(c) * std::size_t(dims)));
    }
    t.space_ = Space::Centroids;
  } else {
    space = statisticsSpace(table, dims);
    t.space_ = Space::Statistics;
  }
  std::vector<std::int64_t> sizes;
  for (const ClusterStats& s : table.clusters) sizes.push_back(s.points);
  // The full dendrogram: merged down to one group, every merge recorded with its cost.
  const WardMerge w = wardMerge(space.data(), sizes, k, std::max(dims, 1), 1);
  t.leaves_ = k;
  for (const ClusterStats& s : table.clusters) t.nodes_.push_back({s.id, -1, -1, 0.0, s.points});
  // wardMerge names a group by the row of one of its clusters: follow each row's current node.
  std::vector<int> nodeOfRow(static_cast<std::size_t>(k));
  for (int r = 0; r < k; ++r) nodeOfRow[std::size_t(r)] = r;
  for (std::size_t m = 0; m < w.merges.size(); ++m) {
    const int a = nodeOfRow[std::size_t(w.merges[m].first)], b = nodeOfRow[std::size_t(w.merges[m].second)];
    t.nodes_.push_back({-1, a, b, w.cost[m], t.nodes_[std::size_t(a)].points + t.nodes_[std::size_t(b)].points});
    nodeOfRow[std::size_t(w.merges[m].first)] = int(t.nodes_.size()) - 1;
  }
  return t;
}

std::vector<std::int32_t> ClusterTree::clustersUnder(int node) const {
  std::vector<std::int32_t> out;
  std::vector<int> stack{node};
  while (!stack.empty()) {
    const Node& n = nodes_[std::size_t(stack.back())];
    stack.pop_back();
    if (n.cluster >= 0) out.push_back(n.cluster);
    else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::vector<std::int32_t>> ClusterTree::cut(int groups) const {
  if (nodes_.empty()) return {};
  const int merges = int(nodes_.size()) - leaves_;
  const int g = std::clamp(groups, 1, leaves_);
  // Roots after the first (leaves − g) merges; a forest when the tree holds empty clusters apart.
  const int kept = std::min(merges, leaves_ - g);
  std::vector<char> isChild(std::size_t(leaves_ + kept), 0);
  for (int m = 0; m < kept; ++m) {
    const Node& n = nodes_[std::size_t(leaves_ + m)];
    isChild[std::size_t(n.left)] = isChild[std::size_t(n.right)] = 1;
  }
  std::vector<std::vector<std::int32_t>> out;
  for (int node = 0; node < leaves_ + kept; ++node)
    if (!isChild[std::size_t(node)]) out.push_back(clustersUnder(node));
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return out;
}

int ClusterTree::homogeneousGroups(double maxWithin) const {
  if (nodes_.empty()) return 1;
  // Within sum of squares of every node: the Ward costs of the merges below it.
  std::vector<double> within(nodes_.size(), 0.0);
  for (std::size_t m = std::size_t(leaves_); m < nodes_.size(); ++m)
    within[m] = within[std::size_t(nodes_[m].left)] + within[std::size_t(nodes_[m].right)] + nodes_[m].height;
  const int merges = int(nodes_.size()) - leaves_;
  // The sum over the roots (a tree holding empty clusters apart is a forest).
  std::vector<char> isChild(nodes_.size(), 0);
  for (int m = 0; m < merges; ++m) {
    const Node& n = nodes_[std::size_t(leaves_ + m)];
    isChild[std::size_t(n.left)] = isChild[std::size_t(n.right)] = 1;
  }
  double total = 0;
  int groups = 0;
  for (std::size_t node = 0; node < nodes_.size(); ++node)
    if (!isChild[node]) {
      total += within[node];
      ++groups;
    }
  // Undo the merges from the last, each taking its cost out of the groups' sum of squares.
  double left = total;
  for (int m = merges - 1; m >= 0 && left > maxWithin * total; --m) {
    left -= nodes_[std::size_t(leaves_ + m)].height;
    ++groups;
  }
  return std::clamp(groups, 1, leaves_);
}

nlohmann::json ClusterTree::toJson() const {
  nlohmann::json leaves = nlohmann::json::array(), merges = nlohmann::json::array();
  for (int i = 0; i < leaves_; ++i) leaves.push_back(nodes_[std::size_t(i)].cluster);
  for (std::size_t m = std::size_t(leaves_); m < nodes_.size(); ++m)
    merges.push_back({nodes_[m].left, nodes_[m].right, nodes_[m].height});
  return {{"space", space_ == Space::Centroids ? "centroids" : "statistics"}, {"leaves", leaves}, {"merges", merges}};
}

ClusterTree ClusterTree::fromJson(const nlohmann::json& j, const std::string& source, const ClusterStatsTable& table) try {
  auto fail = [&](const std::string& field, const std::string& what) {
    throw Error(source + ": tree." + field + ": " + what);
  };
  if (!j.is_object()) fail("", "expected an object");
  ClusterTree t;
  const std::string space = j.value("space", std::string());
  if (space == "centroids") t.space_ = Space::Centroids;
  else if (space == "statistics") t.space_ = Space::Statistics;
  else fail("space", "expected \"centroids\" or \"statistics\"");
  if (!j.contains("leaves") || !j["leaves"].is_array() || j["leaves"].empty())
    fail("leaves", "expected a non-empty array of cluster ids");
  for (const auto& v : j["leaves"]) {
    if (!v.is_number_integer() || v.get<long long>() < 0) fail("leaves", "expected cluster ids");
    const ClusterStats* row = table.find(v.get<std::int32_t>());
    if (!row) fail("leaves", "cluster " + v.dump() + " is not in the cluster table");
    t.nodes_.push_back({row->id, -1, -1, 0.0, row->points});
  }
  t.leaves_ = int(t.nodes_.size());
  if (!j.contains("merges") || !j["merges"].is_array() || int(j["merges"].size()) >= t.leaves_)
    fail("merges", "expected at most leaves − 1 merges");
  std::vector<char> used(std::size_t(t.leaves_) + j["merges"].size(), 0);
  for (std::size_t m = 0; m < j["merges"].size(); ++m) {
    const auto& v = j["merges"][m];
    const std::string field = "merges[" + std::to_string(m) + "]";
    if (!v.is_array() || v.size() != 3 || !v[0].is_number_integer() || !v[1].is_number_integer() || !v[2].is_number())
      fail(field, "expected [left node, right node, height]");
    const int a = v[0].get<int>(), b = v[1].get<int>();
    const int self = t.leaves_ + int(m);
    if (a < 0 || b < 0 || a >= self || b >= self || a == b || used[std::size_t(a)] || used[std::size_t(b)])
      fail(field, "children must be two distinct earlier nodes not merged before");
    used[std::size_t(a)] = used[std::size_t(b)] = 1;
    t.nodes_.push_back({-1, a, b, v[2].get<double>(), t.nodes_[std::size_t(a)].points + t.nodes_[std::size_t(b)].points});
  }
  return t;
} catch (const nlohmann::json::exception& e) {
  // A field of another JSON type than expected (an object for a string): still one clean error.
  throwFileError(source, std::string("tree: a field has an unexpected type: ") + e.what());
}

}  // namespace dc3dcd
