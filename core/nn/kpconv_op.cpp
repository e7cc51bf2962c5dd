#include "nn/kpconv_op.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace dc3dcd::nn {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("KPConv: " + what);
}

void checkArguments(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                    const Tensor& features, const Tensor& weights, const Tensor& kernelPoints) {
  require(query.dim() == 2 && query.size(1) == 3, "query points must be [Nq, 3]");
  require(support.dim() == 2 && support.size(1) == 3, "support points must be [Ns, 3]");
  require(neighbours.dim() == 2 && neighbours.size(0) == query.size(0),
          "neighbours must be [Nq, H] with Nq = " + std::to_string(query.size(0)));
  require(neighbours.scalar_type() == torch::kLong, "neighbours must be int64");
  require(features.dim() == 2 && features.size(0) == support.size(0),
          "features must be [Ns, Cin] with Ns = " + std::to_string(support.size(0)));
  require(weights.dim() == 3 && weights.size(1) == features.size(1),
          "weights must be [K, Cin, Cout] with Cin = " + std::to_string(features.size(1)));
  require(kernelPoints.dim() == 2 && kernelPoints.size(1) == 3 && kernelPoints.size(0) == weights.size(0),
          "kernel points must be [K, 3] with K = " + std::to_string(weights.size(0)));
}

// ---------------------------------------------------------------------------------------------
// Fused CPU operator

template <class T>
struct Geometry {
  const T* query;
  const T* support;
  const std::int64_t* neighbours;
  std::int64_t nq, ns, H;
  const T* kernel;
  int K;
  T sigma;
};

template <class T>
Geometry<T> geometryOf(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                       const Tensor& kernelPoints, double sigma) {
  return {query.data_ptr<T>(), support.data_ptr<T>(), neighbours.data_ptr<std::int64_t>(),
          query.size(0), support.size(0), neighbours.size(1), kernelPoints.data_ptr<T>(),
          int(kernelPoints.size(0)), T(sigma)};
}

// The non-zero influences of support point n on query i: kernel index and h, `count` returned.
// The same arithmetic, in the same order, as kpconvReference.
template <class T>
inline int influences(const Geometry<T>& g, std::int64_t i, std::int64_t n, int* ks, T* hs) {
  const T* q = g.query + 3 * i;
  const T* s = g.support + 3 * n;
  const T dx = s[0] - q[0], dy = s[1] - q[1], dz = s[2] - q[2];
  const T sigma2 = g.sigma * g.sigma;
  int count = 0;
  for (int k = 0; k < g.K; ++k) {
    const T* x = g.kernel + 3 * k;
    const T ex = dx - x[0], ey = dy - x[1], ez = dz - x[2];
    const T d2 = ex * ex + ey * ey + ez * ez;
    if (d2 < sigma2) {
      ks[count] = k;
      hs[count] = T(1) - std::sqrt(d2) / g.sigma;
      ++count;
    }
  }
  return count;
}

// Visits every (kernel point k, influence h, support point n) of query i.
template <class T, class Visit>
inline void forEachInfluence(const Geometry<T>& g, std::int64_t i, int* ks, T* hs, Visit&& visit) {
  const std::int64_t* row = g.neighbours + i * g.H;
  for (std::int64_t j = 0; j < g.H; ++j) {
    const std::int64_t n = row[j];
    if (n < 0 || n >= g.ns) continue;  // padded slot: the shadow point has zero features
    const int count = influences(g, i, n, ks, hs);
    for (int t = 0; t < count; ++t) visit(ks[t], hs[t], n);
  }
}

// Rows [row0, row0 + rows) of A = kernel-weighted neighbour sums, [rows, K·Cin] row-major.
template <class T>
void buildWeightedSums(const Geometry<T>& g, const T* features, std::int64_t cin, std::int64_t row0,
                       std::int64_t rows, T* a) {
  const std::int64_t width = g.K * cin;
  at::parallel_for(0, rows, 16, [&](std::int64_t begin, std::int64_t end) {
    std::vector<int> ks(g.K);
    std::vector<T> hs(g.K);
    for (std::int64_t r = begin; r < end; ++r) {
      T* out = a + r * width;
      std::fill(out, out + width, T(0));
      forEachInfluence(g, row0 + r, ks.data(), hs.data(), [&](int k, T h, std::int64_t n) {
        const T* f = features + n * cin;
        T* dst = out + k * cin;
        for (std::int64_t c = 0; c < cin; ++c) dst[c] += h * f[c];
      });
    }
  });
}

// dFeatures[n] += Σ h · dA[i, k, :] for rows [row0 + begin, row0 + end) into `buffer` [Ns, Cin].
template <class T>
void scatterGradients(const Geometry<T>& g, const T* dA, std::int64_t cin, std::int64_t row0,
                      std::int64_t begin, std::int64_t end, T* buffer) {
  const std::int64_t width = g.K * cin;
  std::vector<int> ks(g.K);
  std::vector<T> hs(g.K);
  for (std::int64_t r = begin; r < end; ++r) {
    const T* src = dA + r * width;
    forEachInfluence(g, row0 + r, ks.data(), hs.data(), [&](int k, T h, std::int64_t n) {
      const T* s = src + k * cin;
      T* dst = buffer + n * cin;
      for (std::int64_t c = 0; c < cin; ++c) dst[c] += h * s[c];
    });
  }
}

// Query rows per chunk: A of one chunk stays around 16 MB (cache-friendly, bounded memory) but
// is tall enough for an efficient GEMM.
std::int64_t chunkRows(std::int64_t nq, std::int64_t width, std::size_t elementSize) {
  const std::int64_t budget = std::int64_t(16) << 20;
  const std::int64_t rows = std::max<std::int64_t>(256, budget / std::max<std::int64_t>(1, width * elementSize));
  return std::max<std::int64_t>(1, std::min(nq, rows));
}

template <class T>
Tensor fusedForward(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                    const Tensor& features, const Tensor& weights, const Tensor& kernelPoints,
                    double sigma) {
  const Geometry<T> g = geometryOf<T>(query, support, neighbours, kernelPoints, sigma);
  const std::int64_t cin = features.size(1), cout = weights.size(2), width = g.K * cin;
  const Tensor w = weights.reshape({width, cout});
  Tensor out = torch::empty({g.nq, cout}, features.options());
  if (g.nq == 0) return out;
  const std::int64_t chunk = chunkRows(g.nq, width, sizeof(T));
  Tensor a = torch::empty({chunk, width}, features.options());
  for (std::int64_t row0 = 0; row0 < g.nq; row0 += chunk) {
    const std::int64_t rows = std::min(chunk, g.nq - row0);
    Tensor block = a.narrow(0, 0, rows);
    buildWeightedSums(g, features.data_ptr<T>(), cin, row0, rows, block.data_ptr<T>());
    Tensor dst = out.narrow(0, row0, rows);
    at::mm_out(dst, block, w);
  }
  return out;
}

template <class T>
std::pair<Tensor, Tensor> fusedBackward(const Tensor& gradOut, const Tensor& query,
                                        const Tensor& support, const Tensor& neighbours,
                                        const Tensor& features, const Tensor& weights,
                                        const Tensor& kernelPoints, double sigma, bool needFeatures,
                                        bool needWeights) {
  const Geometry<T> g = geometryOf<T>(query, support, neighbours, kernelPoints, sigma);
  const std::int64_t cin = features.size(1), cout = weights.size(2), width = g.K * cin;
  const Tensor w = weights.reshape({width, cout});
  Tensor dW, dX;
  if (needWeights) dW = torch::zeros({width, cout}, weights.options());
  const int threads = std::max(1, at::get_num_threads());
  Tensor buffers;  // one [Ns, Cin] accumulator per thread: no two threads write the same row
  if (needFeatures) buffers = torch::zeros({threads, g.ns, cin}, features.options());
  if (g.nq > 0 && (needFeatures || needWeights)) {
    const std::int64_t chunk = chunkRows(g.nq, width, sizeof(T));
    Tensor a = torch::empty({chunk, width}, features.options());
    for (std::int64_t row0 = 0; row0 < g.nq; row0 += chunk) {
      const std::int64_t rows = std::min(chunk, g.nq - row0);
      const Tensor dOut = gradOut.narrow(0, row0, rows);
      Tensor block = a.narrow(0, 0, rows);
      if (needWeights) {
        buildWeightedSums(g, features.data_ptr<T>(), cin, row0, rows, block.data_ptr<T>());
        dW.addmm_(block.t(), dOut);
      }
      if (needFeatures) {
        at::mm_out(block, dOut, w.t());  // dA = dOut · Wᵀ, reusing A's storage
        const T* dA = block.data_ptr<T>();
        T* base = buffers.data_ptr<T>();
        at::parallel_for(0, threads, 1, [&](std::int64_t t0, std::int64_t t1) {
          for (std::int64_t t = t0; t < t1; ++t)
            scatterGradients(g, dA, cin, row0, rows * t / threads, rows * (t + 1) / threads,
                             base + t * g.ns * cin);
        });
      }
    }
  }
  if (needFeatures) dX = threads == 1 ? buffers[0] : buffers.sum(0);
  if (needWeights) dW = dW.view(weights.sizes());
  return {dX, dW};
}

class KPConvFunction : public torch::autograd::Function<KPConvFunction> {
 public:
  static Tensor forward(AutogradContext* ctx, const Tensor& features, const Tensor& weights,
                        const Tensor& query, const Tensor& support, const Tensor& neighbours,
                        const Tensor& kernelPoints, double sigma) {
    ctx->save_for_backward({features, weights, query, support, neighbours, kernelPoints});
    ctx->saved_data["sigma"] = sigma;
    return AT_DISPATCH_FLOATING_TYPES(features.scalar_type(), "kpconv_forward", [&] {
      return fusedForward<scalar_t>(query, support, neighbours, features, weights, kernelPoints, sigma);
    });
  }

  static variable_list backward(AutogradContext* ctx, variable_list gradOutputs) {
    const variable_list s = ctx->get_saved_variables();
    const double sigma = ctx->saved_data["sigma"].toDouble();
    const Tensor gradOut = gradOutputs[0].contiguous();
    const bool needFeatures = ctx->needs_input_grad(0), needWeights = ctx->needs_input_grad(1);
    std::pair<Tensor, Tensor> grads = AT_DISPATCH_FLOATING_TYPES(s[0].scalar_type(), "kpconv_backward", [&] {
      return fusedBackward<scalar_t>(gradOut, s[2], s[3], s[4], s[0], s[1], s[5], sigma, needFeatures,
                                     needWeights);
    });
    return {grads.first, grads.second, Tensor(), Tensor(), Tensor(), Tensor(), Tensor()};
  }
};

}  // namespace

torch::Tensor kpconvFused(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                          const Tensor& features, const Tensor& weights, const Tensor& kernelPoints,
                          double sigma) {
  checkArguments(query, support, neighbours, features, weights, kernelPoints);
  require(features.device().is_cpu(), "the fused operator runs on CPU tensors only");
  const auto type = features.scalar_type();
  require(type == torch::kFloat || type == torch::kDouble, "features must be float or double");
  // Geometry in the features' precision, so float and double runs are each self-consistent.
  return KPConvFunction::apply(features.contiguous(), weights.contiguous(),
                               query.to(type).contiguous(), support.to(type).contiguous(),
                               neighbours.contiguous(), kernelPoints.to(type).contiguous(), sigma);
}

torch::Tensor kpconvReference(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                              const Tensor& features, const Tensor& weights, const Tensor& kernelPoints,
                              double sigma) {
  checkArguments(query, support, neighbours, features, weights, kernelPoints);
  const auto type = features.scalar_type();
  const std::int64_t nq = query.size(0), h = neighbours.size(1), cin = features.size(1);
  const std::int64_t k = weights.size(0), cout = weights.size(2);
  // The shadow point: far away (zero influence) with zero features.
  const Tensor supportPad = torch::cat({support.to(type), torch::full({1, 3}, 1e6, support.options().dtype(type))});
  const Tensor featuresPad = torch::cat({features, torch::zeros({1, cin}, features.options())});
  const Tensor index = neighbours.reshape({-1});
  const Tensor offsets = supportPad.index_select(0, index).view({nq, h, 3}) - query.to(type).unsqueeze(1);
  const Tensor diff = offsets.unsqueeze(2) - kernelPoints.to(type).view({1, 1, k, 3});  // [Nq, H, K, 3]
  const Tensor influence = torch::clamp_min(1 - diff.pow(2).sum(-1).sqrt() / sigma, 0);  // [Nq, H, K]
  const Tensor gathered = featuresPad.index_select(0, index).view({nq, h, cin});
  const Tensor weighted = torch::matmul(influence.transpose(1, 2), gathered);  // [Nq, K, Cin]
  return weighted.reshape({nq, k * cin}).mm(weights.reshape({k * cin, cout}));
}

torch::Tensor kpconv(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                     const Tensor& features, const Tensor& weights, const Tensor& kernelPoints,
                     double sigma, KPConvImpl impl) {
  const bool fused = impl == KPConvImpl::Fused || (impl == KPConvImpl::Auto && features.device().is_cpu());
  return fused ? kpconvFused(query, support, neighbours, features, weights, kernelPoints, sigma)
               : kpconvReference(query, support, neighbours, features, weights, kernelPoints, sigma);
}

torch::Tensor maxPoolNeighbours(const Tensor& features, const Tensor& neighbours) {
  const std::int64_t nq = neighbours.size(0), h = neighbours.size(1), c = features.size(1);
  const Tensor padded = torch::cat({features, torch::zeros({1, c}, features.options())});
  const Tensor gathered = padded.index_select(0, neighbours.reshape({-1})).view({nq, h, c});
  return std::get<0>(gathered.max(1));
}

torch::Tensor gatherRows(const Tensor& source, const Tensor& index) {
  return source.index_select(0, index);
}

}  // namespace dc3dcd::nn
