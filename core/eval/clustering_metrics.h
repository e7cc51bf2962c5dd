// Cluster-versus-truth quantities (reference-method.md §6.1, §6.3): the K × C contingency table,
// the majority mapping cluster → class, scikit-learn's NMI (arithmetic normalisation), the
// class-balanced subsample it is computed on, and per-cluster sizes and class entropies.
#pragma once

#include <cstdint>
#include <vector>

#include "common/rng.h"

namespace dc3dcd {

// counts(k, c) = points of cluster k whose truth class index is c.
class ContingencyTable {
 public:
  // clusters[i] in [0, K), truth[i] in [0, C); throws Error naming the first point outside.
  ContingencyTable(const std::int32_t* clusters, const std::int32_t* truth, std::int64_t n, int K, int C);

  int clusters() const { return K_; }
  int classes() const { return C_; }
  std::int64_t at(int k, int c) const { return counts_[std::size_t(k) * C_ + c]; }
  std::int64_t clusterSize(int k) const;
  std::int64_t total() const { return total_; }

 private:
  int K_, C_;
  std::int64_t total_ = 0;
  std::vector<std::int64_t> counts_;
};

// §6.1: each cluster → the class with most of its points; ties to the smallest class index;
// clusters without any point → class 0 (the reference's argmax of an all-NaN row).
std::vector<int> majorityMapping(const ContingencyTable& table);
std::vector<int> majorityMapping(const std::int32_t* clusters, const std::int32_t* truth, std::int64_t n,
                                 int K, int C);

// scikit-learn's normalized_mutual_info_score (average_method "arithmetic"):
// I(A;B) / ((H(A) + H(B)) / 2), natural log. Labels are any integers. Both labellings with a
// single value (or n = 0) → 1; I = 0 otherwise → 0, as scikit-learn.
double nmi(const std::int32_t* a, const std::int32_t* b, std::int64_t n);
double nmi(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b);

// §6.3 "rd_eq_sampling": for each class present in `truth` (indices in [0, C)), as many points
// drawn without replacement as the smallest present class has. Returns sorted point indices.
std::vector<std::int64_t> classBalancedSample(const std::int32_t* truth, std::int64_t n, int C, Rng& rng);

struct ClusterStatistics {
  std::vector<std::int64_t> sizes;  // per cluster
  std::vector<double> entropy;      // per cluster: class entropy (natural log); NaN when empty
  int nonEmpty = 0, empty = 0;
  std::int64_t smallest = 0, largest = 0;  // over non-empty clusters
  double meanSize = 0, medianSize = 0;     // over non-empty clusters
  double meanEntropy = 0;                  // over non-empty clusters (the paper's "mean entropy")
};

ClusterStatistics clusterStatistics(const ContingencyTable& table);

}  // namespace dc3dcd
