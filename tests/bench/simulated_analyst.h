// The simulated analyst of the review benchmarks (bench_simulated_analyst, bench_supervised):
// one decision = one group or one cluster named by its majority true class, through the same
// ReviewSession the studio drives. Header-only, benchmarks only.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "eval/clustering_metrics.h"
#include "eval/confusion_matrix.h"
#include "review/review_session.h"

namespace dc3dcd::test {

// Truth class counts per cluster: the analyst's eyes and the scorer.
struct Truth {
  int classes = 0;
  std::map<std::int32_t, std::vector<std::int64_t>> counts;  // cluster → points per class

  int majority(const std::vector<std::int32_t>& members) const {
    std::vector<std::int64_t> sum(std::size_t(classes), 0);
    for (std::int32_t m : members)
      for (int c = 0; c < classes; ++c) sum[std::size_t(c)] += counts.at(m)[std::size_t(c)];
    return int(std::max_element(sum.begin(), sum.end()) - sum.begin());
  }
  // mIoU_ch (%) of the map cluster → class (schema ids = indices for Urb3DCD).
  double miou(const std::map<std::int32_t, int>& classOf) const {
    ConfusionMatrix m(classes);
    for (const auto& [cluster, n] : counts) {
      auto it = classOf.find(cluster);
      const int predicted = it == classOf.end() ? 0 : it->second;
      for (int c = 0; c < classes; ++c)
        if (n[std::size_t(c)] > 0) m.add(c, predicted, n[std::size_t(c)]);
    }
    return 100 * computeMetrics(m).mIoUChange;
  }
};

// The analyst the goal is measured on, doing only what the studio does, one key per
// decision. The tree cut into `groups` groups (0 = kGroupsFromData: the count the session chooses,
// the studio's default), groups in the "most unexplained first" order. Pass 1: every group is
// looked at; one whose points are mostly unchanged is passed over (N: no decision), any other is
// named (Ctrl+class key), or its suggestion accepted (Enter) when that is its majority. Pass 2:
// the members whose majority differs from what they have (unnamed: unchanged) renamed, biggest
// first. Which members the analyst looks at: "analyst" finds the wrong ones of every group it
// opens (the tree strategy's convention: the eyes on the 3-D view); "analyst+suggest" looks only
// at the members the suggestion column flags (suggested class ≠ what they have), biggest first,
// read again after every decision, and may look in vain. The last decision of every budget is "the rest is Unchanged"
// (nameUnnamed): it leaves the score as it is (unnamed clusters score as unchanged) but is
// counted. `looks`: groups and clusters looked at so far (a look that finds nothing wrong is free).
inline std::map<int, double> simulateAnalyst(bool bySuggestions, const ClusterStatsTable& table, const Truth& truth, int groups,
                                      const std::vector<int>& budgets, int& accepted, int& chosenGroups,
                                      std::map<int, int>& looks,
                                      std::map<std::int32_t, int>* finalMapping = nullptr) {
  ReviewSession s = ReviewSession::create({"e1", "e2", "clusters", "cluster_id"}, ClassSchema::urb3dcd(), table);
  s.buildTree(nullptr, groups);
  chosenGroups = int(s.groups().size());
  s.setReviewOrder(ReviewOrder::MostUnexplainedFirst);
  const int unchanged = 0;  // Urb3DCD: codes are the truth's class indices
  const int last = *std::max_element(budgets.begin(), budgets.end());
  std::map<int, double> score;
  int decisions = 0, looked = 0;
  accepted = 0;
  auto record = [&] {  // the budget's last decision is the rest → Unchanged
    if (std::count(budgets.begin(), budgets.end(), decisions + 1)) {
      score[decisions + 1] = truth.miou(s.mapping());
      looks[decisions + 1] = looked;
    }
  };
  if (std::count(budgets.begin(), budgets.end(), 0)) score[0] = truth.miou(s.mapping()), looks[0] = 0;  // nothing named
  record();
  auto named = [&](std::int32_t c) { return s.classOf(c) == kUnassigned ? unchanged : s.classOf(c); };
  std::set<std::int32_t> seen;
  while (decisions + 1 < last) {
    std::int32_t next = -1;
    for (std::int32_t g : s.groupOrder())
      if (!seen.count(g) && s.unnamedPoints(g) > 0) {
        next = g;
        break;
      }
    if (next < 0) break;
    seen.insert(next);
    ++looked;
    const int cls = truth.majority(s.group(next)->members);
    if (cls == unchanged) continue;
    if (s.groupSuggestion(next).classCode == cls) {
      s.acceptGroupSuggestion(next, false);
      ++accepted;
    } else {
      s.nameGroup(next, cls, false);
    }
    ++decisions;
    record();
  }
  // The next member to look at, biggest first: a wrong one (the eyes), or one the suggestion
  // column flags now (it follows every name given, so the flags are read again after each).
  std::set<std::int32_t> inspected;
  auto nextMember = [&]() -> std::int32_t {
    std::int32_t best = -1;
    for (const ClusterStats& c : s.clusters().clusters) {
      if (inspected.count(c.id) || (best >= 0 && s.cluster(best)->points >= c.points)) continue;
      const int shown = bySuggestions ? s.suggestion(c.id).classCode : truth.majority({c.id});
      if (shown != named(c.id)) best = c.id;
    }
    return best;
  };
  while (decisions + 1 < last) {
    const std::int32_t c = nextMember();
    if (c < 0) break;
    inspected.insert(c);
    ++looked;
    const int cls = truth.majority({c});
    if (cls == named(c)) continue;
    if (s.suggestion(c).classCode == cls) {
      s.acceptSuggestion(c);
      ++accepted;
    } else {
      s.assign(c, cls);
    }
    ++decisions;
    record();
  }
  s.nameUnnamed(unchanged);
  if (finalMapping) *finalMapping = s.mapping();
  for (int b : budgets)
    if (!score.count(b)) {
      score[b] = truth.miou(s.mapping());
      looks[b] = looked;
    }
  return score;
}

}  // namespace dc3dcd::test
