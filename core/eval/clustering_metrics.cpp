#include "eval/clustering_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "common/error.h"

namespace dc3dcd {

namespace {

// Dense ids 0..m−1 for arbitrary integer labels (first-seen order; NMI does not depend on it).
std::vector<std::int32_t> denseLabels(const std::int32_t* a, std::int64_t n, int* count) {
  std::vector<std::int32_t> out(n);
  const auto [lo, hi] = std::minmax_element(a, a + n);
  if (n > 0 && *lo >= 0 && *hi < (1 << 22)) {  // cluster ids and class ids: a lookup table
    std::vector<std::int32_t> table(std::size_t(*hi) + 1, -1);
    std::int32_t next = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      std::int32_t& id = table[a[i]];
      if (id < 0) id = next++;
      out[i] = id;
    }
    *count = next;
    return out;
  }
  std::unordered_map<std::int32_t, std::int32_t> ids;
  for (std::int64_t i = 0; i < n; ++i) {
    auto it = ids.find(a[i]);
    if (it == ids.end()) it = ids.emplace(a[i], std::int32_t(ids.size())).first;
    out[i] = it->second;
  }
  *count = int(ids.size());
  return out;
}

double entropyOf(const std::vector<std::int64_t>& counts, double total) {
  double h = 0;
  for (std::int64_t c : counts)
    if (c > 0) h -= (double(c) / total) * (std::log(double(c)) - std::log(total));
  return h;
}

}  // namespace

ContingencyTable::ContingencyTable(const std::int32_t* clusters, const std::int32_t* truth,
                                   std::int64_t n, int K, int C)
    : K_(K), C_(C), counts_(std::size_t(std::max(K, 0)) * std::max(C, 0), 0) {
  if (K < 1 || C < 1) throw Error("contingency table: need K >= 1 clusters and C >= 1 classes");
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int32_t k = clusters[i], c = truth[i];
    if (k < 0 || k >= K)
      throw Error("cluster id " + std::to_string(k) + " at point " + std::to_string(i) +
                  " outside 0.." + std::to_string(K - 1));
    if (c < 0 || c >= C)
      throw Error("truth class index " + std::to_string(c) + " at point " + std::to_string(i) +
                  " outside 0.." + std::to_string(C - 1));
    ++counts_[std::size_t(k) * C + c];
  }
  total_ = n;
}

std::int64_t ContingencyTable::clusterSize(int k) const {
  std::int64_t s = 0;
  for (int c = 0; c < C_; ++c) s += at(k, c);
  return s;
}

std::vector<int> majorityMapping(const ContingencyTable& t) {
  std::vector<int> mapping(t.clusters(), 0);
  for (int k = 0; k < t.clusters(); ++k) {
    std::int64_t best = 0;
    for (int c = 0; c < t.classes(); ++c)
      if (t.at(k, c) > best) {  // strict: ties keep the smaller class; no point keeps class 0
        best = t.at(k, c);
        mapping[k] = c;
      }
  }
  return mapping;
}

std::vector<int> majorityMapping(const std::int32_t* clusters, const std::int32_t* truth, std::int64_t n,
                                 int K, int C) {
  return majorityMapping(ContingencyTable(clusters, truth, n, K, C));
}

double nmi(const std::int32_t* a, const std::int32_t* b, std::int64_t n) {
  int ka = 0, kb = 0;
  const std::vector<std::int32_t> da = denseLabels(a, n, &ka), db = denseLabels(b, n, &kb);
  if ((ka == 1 && kb == 1) || n == 0) return 1.0;  // scikit-learn: "no clustering" limit case
  std::vector<std::int64_t> ca(ka, 0), cb(kb, 0);
  for (std::int64_t i = 0; i < n; ++i) {
    ++ca[da[i]];
    ++cb[db[i]];
  }
  // Joint counts: dense when small (K × K for two pseudo-label arrays), else hashed.
  std::unordered_map<std::int64_t, std::int64_t> sparse;
  std::vector<std::int64_t> dense;
  const bool useDense = std::int64_t(ka) * kb <= (std::int64_t(1) << 24);
  if (useDense) dense.assign(std::size_t(ka) * kb, 0);
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int64_t key = std::int64_t(da[i]) * kb + db[i];
    if (useDense) ++dense[key];
    else ++sparse[key];
  }
  const double N = double(n);
  double mi = 0;
  auto term = [&](std::int64_t key, std::int64_t nij) {
    if (nij == 0) return;
    const double ai = double(ca[key / kb]), bj = double(cb[key % kb]);
    mi += (double(nij) / N) * (std::log(double(nij)) + std::log(N) - std::log(ai) - std::log(bj));
  };
  if (useDense)
    for (std::size_t key = 0; key < dense.size(); ++key) term(std::int64_t(key), dense[key]);
  else
    for (const auto& [key, nij] : sparse) term(key, nij);
  mi = std::max(0.0, mi);
  if (mi <= std::numeric_limits<double>::epsilon() * ka * kb) return 0.0;
  const double normaliser = (entropyOf(ca, N) + entropyOf(cb, N)) / 2;
  return mi / normaliser;
}

double nmi(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
  if (a.size() != b.size())
    throw Error("NMI: labellings of different lengths (" + std::to_string(a.size()) + " and " +
                std::to_string(b.size()) + " points)");
  return nmi(a.data(), b.data(), std::int64_t(a.size()));
}

std::vector<std::int64_t> classBalancedSample(const std::int32_t* truth, std::int64_t n, int C, Rng& rng) {
  std::vector<std::vector<std::int64_t>> members(C);
  for (std::int64_t i = 0; i < n; ++i) {
    if (truth[i] < 0 || truth[i] >= C)
      throw Error("truth class index " + std::to_string(truth[i]) + " at point " + std::to_string(i) +
                  " outside 0.." + std::to_string(C - 1));
    members[truth[i]].push_back(i);
  }
  std::size_t smallest = std::numeric_limits<std::size_t>::max();
  for (const auto& m : members)
    if (!m.empty()) smallest = std::min(smallest, m.size());
  std::vector<std::int64_t> sample;
  for (auto& m : members) {
    if (m.empty()) continue;
    for (std::size_t i = 0; i < smallest; ++i) {  // partial Fisher–Yates
      const std::size_t j = i + std::size_t(uniformIndex(rng, m.size() - i));
      std::swap(m[i], m[j]);
      sample.push_back(m[i]);
    }
  }
  std::sort(sample.begin(), sample.end());
  return sample;
}

ClusterStatistics clusterStatistics(const ContingencyTable& t) {
  ClusterStatistics s;
  const int K = t.clusters();
  s.sizes.resize(K);
  s.entropy.assign(K, std::numeric_limits<double>::quiet_NaN());
  std::vector<std::int64_t> nonEmptySizes, row(t.classes());
  double entropySum = 0;
  for (int k = 0; k < K; ++k) {
    s.sizes[k] = t.clusterSize(k);
    if (s.sizes[k] == 0) continue;
    for (int c = 0; c < t.classes(); ++c) row[c] = t.at(k, c);
    s.entropy[k] = entropyOf(row, double(s.sizes[k]));
    entropySum += s.entropy[k];
    nonEmptySizes.push_back(s.sizes[k]);
  }
  s.nonEmpty = int(nonEmptySizes.size());
  s.empty = K - s.nonEmpty;
  if (s.nonEmpty == 0) return s;
  std::sort(nonEmptySizes.begin(), nonEmptySizes.end());
  s.smallest = nonEmptySizes.front();
  s.largest = nonEmptySizes.back();
  double total = 0;
  for (std::int64_t v : nonEmptySizes) total += double(v);
  s.meanSize = total / s.nonEmpty;
  const std::size_t m = nonEmptySizes.size();
  s.medianSize = m % 2 ? double(nonEmptySizes[m / 2])
                       : 0.5 * double(nonEmptySizes[m / 2 - 1] + nonEmptySizes[m / 2]);
  s.meanEntropy = entropySum / s.nonEmpty;
  return s;
}

}  // namespace dc3dcd
