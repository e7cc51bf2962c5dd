#include "review/suggestions.h"

#include <algorithm>
#include <cctype>
#include <cmath>


namespace dc3dcd {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The schema's code for an Urb3DCD class name, or -1.
int codeNamed(const ClassSchema& schema, const char* name) {
  for (int c = 0; c < schema.size(); ++c)
    if (lower(schema.names[std::size_t(c)]) == name) return schema.ids[std::size_t(c)];
  return -1;
}

double distance(const float* a, const float* b, int d) {
  double s = 0;
  for (int j = 0; j < d; ++j) s += (double(a[j]) - b[j]) * (double(a[j]) - b[j]);
  return std::sqrt(s);
}

}  // namespace

Suggester::Suggester(const ClusterStatsTable& table, const ClassSchema& schema) : schema_(schema) {
  for (const ClusterStats& s : table.clusters) {
    ids_.push_back(s.id);
    points_.push_back(s.points);
  }
  scaling_ = DescriptorScaling::fit(table);
  dims_ = scaling_.dims();
  const std::size_t n = table.clusters.size();
  for (const ClusterStats& s : table.clusters) {
    const std::vector<float> z = scaling_.apply(s);
    space_.insert(space_.end(), z.begin(), z.end());
  }
  // Median nearest-neighbour distance: the scale on which "close to a named cluster" is judged.
  std::vector<double> nearest;
  for (std::size_t a = 0; a < n; ++a) {
    double best = INFINITY;
    for (std::size_t b = 0; b < n; ++b)
      if (a != b) best = std::min(best, distance(&space_[a * std::size_t(dims_)], &space_[b * std::size_t(dims_)], dims_));
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (!nearest.empty()) {
    std::nth_element(nearest.begin(), nearest.begin() + std::ptrdiff_t(nearest.size() / 2), nearest.end());
    spacing_ = std::max(nearest[nearest.size() / 2], 1e-6);
  }
}

Suggestion Suggester::rule(const ClusterStats& s) const {
  const int unchanged = codeNamed(schema_, "unchanged"), building = codeNamed(schema_, "new building"),
            demolition = codeNamed(schema_, "demolition"), newVeg = codeNamed(schema_, "new vegetation"),
            growth = codeNamed(schema_, "vegetation growth"), missing = codeNamed(schema_, "missing vegetation"),
            mobile = codeNamed(schema_, "mobile objects");
  auto pick = [](int code, double confidence) {
    return code < 0 ? Suggestion{} : Suggestion{code, confidence, Suggestion::Source::Rules};
  };
  // Mostly where epoch 1 never surveyed: no change can be told there, whatever the numbers say
  // (its points have no epoch-1 neighbour by construction). Unchanged is the change map's
  // "nothing detected"; the low confidence keeps it a prior the analyst's names override.
  if (s.shareOutsideEpoch1 > 0.5) return pick(unchanged, 0.25);
  const double dz = s.meanHeightChange, fresh = s.shareWithoutEpoch1;
  // Surface moved down: the ground under something gone. A building is usually taller than a tree.
  if (dz <= -1.0) return dz < -6.0 ? pick(demolition, 0.35) : pick(missing, 0.3);
  if (std::abs(dz) < 0.5 && fresh < 0.3) return pick(unchanged, 0.6);
  const bool haveFeatures = s.meanFeatures.size() >= 10;
  if (!haveFeatures) {
    if (fresh < 0.3) return pick(unchanged, 0.3);
    return dz > 2.5 ? pick(building, 0.3) : pick(growth, 0.2);
  }
  const double normalZ = std::abs(s.meanFeatures[2]), planarity = s.meanFeatures[4], aboveGround = s.meanFeatures[8];
  if (fresh < 0.3) return pick(unchanged, 0.35);
  if (aboveGround < 0.5) return pick(unchanged, 0.3);
  if (aboveGround < 2.5 && dz < 2.5) return pick(mobile, 0.35);
  if (dz > 2.5 && (planarity > 0.5 || normalZ > 0.9)) return pick(building, 0.5);
  if (fresh > 0.7 && dz > 2.0) return pick(newVeg, 0.45);
  return pick(growth, 0.35);
}

Suggestion Suggester::suggest(const ClusterStats& row, const std::map<std::int32_t, int>& named) const {
  const Suggestion prior = rule(row);
  if (named.empty() || dims_ == 0) return prior;
  // k nearest named clusters.
  const std::vector<float> z = scaling_.apply(row);
  std::vector<std::pair<double, int>> near;  // (distance, class code)
  for (std::size_t r = 0; r < ids_.size(); ++r) {
    auto it = named.find(ids_[r]);
    if (it == named.end()) continue;
    near.emplace_back(distance(z.data(), &space_[r * std::size_t(dims_)], dims_), it->second);
  }
  if (near.empty()) return prior;
  const std::size_t k = std::min<std::size_t>(5, near.size());
  std::partial_sort(near.begin(), near.begin() + std::ptrdiff_t(k), near.end());
  std::map<int, double> votes;
  double total = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const double w = 1.0 / (near[i].first + 0.1 * spacing_);
    votes[near[i].second] += w;
    total += w;
  }
  const double closeness = 1.0 / (1.0 + near[0].first / spacing_);
  std::map<int, double> score;
  for (const auto& [code, v] : votes) score[code] = v / total * closeness;
  // The rule's voice shrinks as the analyst's named neighbours come close.
  if (prior.source != Suggestion::Source::None) score[prior.classCode] += prior.confidence * (1 - closeness);
  Suggestion out;
  for (const auto& [code, v] : score)
    if (v > out.confidence) out = {code, std::min(1.0, v), Suggestion::Source::NamedClusters};
  if (out.classCode == prior.classCode && votes.count(out.classCode) == 0) out.source = Suggestion::Source::Rules;
  return out;
}

ClusterStats groupStats(const ClusterStatsTable& table, const std::vector<std::int32_t>& members) {
  ClusterStats g;
  double n = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double margin = 0;
  for (std::int32_t id : members) {
    const ClusterStats* s = table.find(id);
    if (!s) continue;
    const double w = double(s->points);
    if (g.points == 0) g.id = id;
    g.points += s->points;
    g.planArea += s->planArea;
    g.meanHeightChange += w * s->meanHeightChange;
    g.shareWithoutEpoch1 += w * s->shareWithoutEpoch1;
    g.shareOutsideEpoch1 += w * s->shareOutsideEpoch1;
    centroid += w * s->centroid;
    margin += w * s->meanMargin;
    g.bounds.extend(s->bounds);
    if (g.meanFeatures.size() < s->meanFeatures.size()) g.meanFeatures.resize(s->meanFeatures.size(), 0.0);
    for (std::size_t f = 0; f < s->meanFeatures.size(); ++f) g.meanFeatures[f] += w * s->meanFeatures[f];
    n += w;
  }
  if (n > 0) {
    g.meanHeightChange /= n;
    g.shareWithoutEpoch1 /= n;
    g.shareOutsideEpoch1 /= n;
    g.centroid = centroid / n;
    g.meanMargin = margin / n;
    for (double& f : g.meanFeatures) f /= n;
  }
  return g;
}

}  // namespace dc3dcd
