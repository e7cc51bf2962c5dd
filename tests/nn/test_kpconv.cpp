// The KPConv operator: a toy neighbourhood computed by hand (linear influence, sum aggregation,
// no normalisation, shadow point), and the fused CPU operator against the LibTorch reference —
// forward in float (1e-5 relative) and double, analytic gradients of both in double, finite
// differences on a few entries — on random clouds with padded slots, points without neighbours
// and Cin = 1, with 1 and 2 threads.
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "common/rng.h"
#include "nn/kernel_points.h"
#include "nn/kpconv_op.h"
#include "testing.h"

using namespace dc3dcd;
using namespace dc3dcd::nn;

namespace {

struct Problem {
  torch::Tensor query, support, neighbours, features, weights, kernel;
  double sigma = 1.0;
};

// Support points uniform in a box, queries = a subset of them plus a few isolated ones (no
// neighbour at all), neighbours by brute force within 2.5σ (nearest first, at most H), padded
// with Ns.
Problem randomProblem(std::uint64_t seed, int ns, int nqFromSupport, int isolated, int h, int cin,
                      int cout, int k, torch::ScalarType type) {
  Rng rng(seed);
  Problem p;
  p.sigma = 1.0;
  std::vector<double> s(3 * ns), q;
  for (double& v : s) v = 4.0 * uniform01(rng);
  for (int i = 0; i < nqFromSupport; ++i) {
    const std::size_t j = uniformIndex(rng, ns);
    q.insert(q.end(), {s[3 * j], s[3 * j + 1], s[3 * j + 2]});
  }
  for (int i = 0; i < isolated; ++i) q.insert(q.end(), {100.0 + 10 * i, 0.0, 0.0});
  const int nq = int(q.size() / 3);
  std::vector<std::int64_t> nb(std::size_t(nq) * h, ns);
  const double radius = 2.5 * p.sigma;
  for (int i = 0; i < nq; ++i) {
    std::vector<std::pair<double, int>> found;
    for (int j = 0; j < ns; ++j) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += std::pow(s[3 * j + a] - q[3 * i + a], 2);
      if (d2 <= radius * radius) found.push_back({d2, j});
    }
    std::sort(found.begin(), found.end());
    for (int c = 0; c < std::min<int>(h, found.size()); ++c) nb[std::size_t(i) * h + c] = found[c].second;
  }
  auto opts = torch::TensorOptions().dtype(torch::kDouble);
  p.support = torch::from_blob(s.data(), {ns, 3}, opts).clone().to(type);
  p.query = torch::from_blob(q.data(), {nq, 3}, opts).clone().to(type);
  p.neighbours = torch::from_blob(nb.data(), {nq, h}, torch::kLong).clone();
  std::vector<double> f(std::size_t(ns) * cin), w(std::size_t(k) * cin * cout);
  for (double& v : f) v = standardNormal(rng);
  for (double& v : w) v = standardNormal(rng) / std::sqrt(double(k * cin));
  p.features = torch::from_blob(f.data(), {ns, cin}, opts).clone().to(type);
  p.weights = torch::from_blob(w.data(), {k, cin, cout}, opts).clone().to(type);
  const std::vector<float> kp = placeKernelPoints(unitKernelDisposition(k), 1.5 * p.sigma, rng);
  p.kernel = torch::from_blob(const_cast<float*>(kp.data()), {k, 3}, torch::kFloat).clone().to(type);
  return p;
}

double maxRelativeDifference(const torch::Tensor& a, const torch::Tensor& b) {
  const double scale = std::max(1e-30, b.abs().max().item<double>());
  return (a - b).abs().max().item<double>() / scale;
}

struct Grads {
  torch::Tensor out, dFeatures, dWeights;
};

// Loss = Σ out ⊙ R for a fixed random R, so every output entry gets a distinct gradient.
Grads runWithGrads(const Problem& p, KPConvImpl impl, const torch::Tensor& r) {
  torch::Tensor f = p.features.clone().requires_grad_(true), w = p.weights.clone().requires_grad_(true);
  torch::Tensor out = kpconv(p.query, p.support, p.neighbours, f, w, p.kernel, p.sigma, impl);
  (out * r).sum().backward();
  return {out.detach(), f.grad(), w.grad()};
}

}  // namespace

TEST_CASE("toy neighbourhood by hand: linear influence, sum, shadow point") {
  // One query at the origin; kernel points at the origin and at (1, 0, 0); σ = 1.
  // Neighbour a = (0.5, 0, 0), f = 2: h0 = 0.5, h1 = 0.5. Neighbour b = (0, 0.8, 0), f = 1:
  // h0 = 0.2, h1 = max(0, 1 − √1.64) = 0. Third slot padded (index 3 = Ns). Support point c is
  // far away (not listed). W0 = 3, W1 = 5 (Cin = Cout = 1).
  // f_q = (0.5·2 + 0.2·1)·3 + (0.5·2)·5 = 3.6 + 5 = 8.6 — a sum, not a mean over 2 neighbours.
  for (auto type : {torch::kFloat, torch::kDouble}) {
    auto o = torch::TensorOptions().dtype(type);
    torch::Tensor query = torch::zeros({1, 3}, o);
    torch::Tensor support = torch::tensor({0.5, 0.0, 0.0, 0.0, 0.8, 0.0, 9.0, 9.0, 9.0}, o).view({3, 3});
    torch::Tensor nb = torch::tensor({0, 1, 3}, torch::kLong).view({1, 3});
    torch::Tensor features = torch::tensor({2.0, 1.0, 100.0}, o).view({3, 1});
    torch::Tensor weights = torch::tensor({3.0, 5.0}, o).view({2, 1, 1});
    torch::Tensor kernel = torch::tensor({0.0, 0.0, 0.0, 1.0, 0.0, 0.0}, o).view({2, 3});
    for (auto impl : {KPConvImpl::Fused, KPConvImpl::Reference}) {
      torch::Tensor out = kpconv(query, support, nb, features, weights, kernel, 1.0, impl);
      REQUIRE(out.sizes() == torch::IntArrayRef({1, 1}));
      CHECK_NEAR(out.item<double>(), 8.6, 1e-5);
    }
    // A query whose slots are all padded gets exactly zero.
    torch::Tensor empty = torch::full({1, 3}, 3, torch::kLong);
    CHECK_EQ(kpconv(query, support, empty, features, weights, kernel, 1.0, KPConvImpl::Fused).item<double>(), 0.0);
  }
}

TEST_CASE("fused forward equals the reference in float (1e-5 relative) and double") {
  for (int threads : {1, 2}) {
    at::set_num_threads(threads);
    for (int cin : {1, 7, 32}) {
      const Problem pf = randomProblem(11 + cin, 400, 300, 3, 20, cin, 9, 15, torch::kFloat);
      const torch::Tensor a = kpconvFused(pf.query, pf.support, pf.neighbours, pf.features, pf.weights, pf.kernel, pf.sigma);
      const torch::Tensor b = kpconvReference(pf.query, pf.support, pf.neighbours, pf.features, pf.weights, pf.kernel, pf.sigma);
      CHECK(maxRelativeDifference(a, b) < 1e-5);
      // Padded slots exist, and isolated queries (all slots padded) give exactly 0.
      CHECK((pf.neighbours == pf.support.size(0)).any().item<bool>());
      CHECK_EQ(a.slice(0, 300).abs().max().item<double>(), 0.0);
      const Problem pd = randomProblem(11 + cin, 400, 300, 3, 20, cin, 9, 15, torch::kDouble);
      const torch::Tensor c = kpconvFused(pd.query, pd.support, pd.neighbours, pd.features, pd.weights, pd.kernel, pd.sigma);
      const torch::Tensor d = kpconvReference(pd.query, pd.support, pd.neighbours, pd.features, pd.weights, pd.kernel, pd.sigma);
      CHECK(maxRelativeDifference(c, d) < 1e-12);
    }
  }
}

TEST_CASE("fused gradients equal the reference's (double) and finite differences") {
  for (int threads : {1, 2}) {
    at::set_num_threads(threads);
    for (int cin : {1, 5}) {
      const Problem p = randomProblem(5 + cin, 150, 120, 2, 16, cin, 4, 15, torch::kDouble);
      Rng rng(3);
      std::vector<double> rv(std::size_t(p.query.size(0)) * 4);
      for (double& v : rv) v = standardNormal(rng);
      const torch::Tensor r = torch::from_blob(rv.data(), {p.query.size(0), 4}, torch::kDouble).clone();
      const Grads fused = runWithGrads(p, KPConvImpl::Fused, r);
      const Grads ref = runWithGrads(p, KPConvImpl::Reference, r);
      CHECK(maxRelativeDifference(fused.out, ref.out) < 1e-12);
      CHECK(maxRelativeDifference(fused.dFeatures, ref.dFeatures) < 1e-12);
      CHECK(maxRelativeDifference(fused.dWeights, ref.dWeights) < 1e-12);
      // Support points referenced by no query get a zero gradient, others generally not.
      CHECK(fused.dFeatures.abs().sum().item<double>() > 0);
      // Central finite differences of L = Σ out ⊙ R on a few entries.
      auto loss = [&](const torch::Tensor& f, const torch::Tensor& w) {
        return (kpconvFused(p.query, p.support, p.neighbours, f, w, p.kernel, p.sigma) * r).sum().item<double>();
      };
      const double eps = 1e-6;
      for (int e = 0; e < 5; ++e) {
        const std::int64_t fi = std::int64_t(uniformIndex(rng, p.features.numel()));
        torch::Tensor fp = p.features.clone(), fm = p.features.clone();
        fp.view(-1)[fi] += eps;
        fm.view(-1)[fi] -= eps;
        const double numeric = (loss(fp, p.weights) - loss(fm, p.weights)) / (2 * eps);
        CHECK_NEAR(numeric, fused.dFeatures.view(-1)[fi].item<double>(), 1e-6);
        const std::int64_t wi = std::int64_t(uniformIndex(rng, p.weights.numel()));
        torch::Tensor wp = p.weights.clone(), wm = p.weights.clone();
        wp.view(-1)[wi] += eps;
        wm.view(-1)[wi] -= eps;
        const double numericW = (loss(p.features, wp) - loss(p.features, wm)) / (2 * eps);
        CHECK_NEAR(numericW, fused.dWeights.view(-1)[wi].item<double>(), 1e-6);
      }
    }
  }
}

TEST_CASE("fused op: no feature gradient requested, chunked problems, bad arguments") {
  at::set_num_threads(2);
  // Large enough that A is built in several chunks (K·Cin·4 bytes × rows > 16 MB).
  const Problem p = randomProblem(77, 3000, 6000, 0, 8, 64, 8, 15, torch::kFloat);
  torch::Tensor w = p.weights.clone().requires_grad_(true);
  torch::Tensor out = kpconvFused(p.query, p.support, p.neighbours, p.features, w, p.kernel, p.sigma);
  out.sum().backward();
  torch::Tensor w2 = p.weights.clone().requires_grad_(true);
  kpconvReference(p.query, p.support, p.neighbours, p.features, w2, p.kernel, p.sigma).sum().backward();
  CHECK(maxRelativeDifference(w.grad(), w2.grad()) < 1e-4);
  CHECK_THROWS_WITH(kpconvFused(p.query, p.support, p.neighbours.slice(0, 1), p.features, p.weights, p.kernel, 1.0),
                    "neighbours must be [Nq, H]");
  CHECK_THROWS_WITH(kpconvFused(p.query, p.support, p.neighbours, p.features.slice(1, 1), p.weights, p.kernel, 1.0),
                    "weights must be [K, Cin, Cout]");
}
