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
  // Kernel points as three coordinate arrays, so the distance loop over k vectorises.
  std::vector<T> kx, ky, kz;
  int K;
  T sigma;
};

template <class T>
Geometry<T> geometryOf(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                       const Tensor& kernelPoints, double sigma) {
  Geometry<T> g{query.data_ptr<T>(), support.data_ptr<T>(), neighbours.data_ptr<std::int64_t>(),
                query.size(0), support.size(0), neighbours.size(1), {}, {}, {},
                int(kernelPoints.size(0)), T(sigma)};
  const T* kp = kernelPoints.data_ptr<T>();
  for (int k = 0; k < g.K; ++k) {
    g.kx.push_back(kp[3 * k]);
    g.ky.push_back(kp[3 * k + 1]);
    g.kz.push_back(kp[3 * k + 2]);
  }
  return g;
}

// Per-thread scratch of one query: squared distances to the kernel points, then the compacted
// non-zero influences (kernel index, h).
template <class T>
struct InfluenceScratch {
  explicit InfluenceScratch(int k) : d2(k), ks(k), hs(k) {}
  std::vector<T> d2;
  std::vector<int> ks;
  std::vector<T> hs;
};

// The non-zero influences of support point n on query i; returns their count. The same
// arithmetic, in the same order, as kpconvReference.
#if defined(__GNUC__)
#define DC3DCD_INLINE inline __attribute__((always_inline))
#else
#define DC3DCD_INLINE inline
#endif
// The row kernels are compiled for several instruction sets and picked at load time (GCC
// function multi-versioning): the distance and axpy loops gain 2–4× from AVX2/AVX-512 while the
// binary still runs on any x86-64.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define DC3DCD_MULTIVERSION __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define DC3DCD_MULTIVERSION
#endif

template <class T>
DC3DCD_INLINE int influences(const Geometry<T>& g, std::int64_t i, std::int64_t n, InfluenceScratch<T>& s) {
  const T* q = g.query + 3 * i;
  const T* p = g.support + 3 * n;
  const T dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
  const T* kx = g.kx.data();
  const T* ky = g.ky.data();
  const T* kz = g.kz.data();
  T* d2 = s.d2.data();
  for (int k = 0; k < g.K; ++k) {
    const T ex = dx - kx[k], ey = dy - ky[k], ez = dz - kz[k];
    d2[k] = ex * ex + ey * ey + ez * ez;
  }
  const T sigma2 = g.sigma * g.sigma;
  int count = 0;
  for (int k = 0; k < g.K; ++k) {
    if (d2[k] < sigma2) {
      s.ks[count] = k;
      s.hs[count] = T(1) - std::sqrt(d2[k]) / g.sigma;
      ++count;
    }
  }
  return count;
}

// Visits every (kernel point k, influence h, support point n) of query i.
template <class T, class Visit>
DC3DCD_INLINE void forEachInfluence(const Geometry<T>& g, std::int64_t i, InfluenceScratch<T>& s, Visit&& visit) {
  const std::int64_t* row = g.neighbours + i * g.H;
  for (std::int64_t j = 0; j < g.H; ++j) {
    const std::int64_t n = row[j];
    if (n < 0 || n >= g.ns) continue;  // padded slot: the shadow point has zero features
    const int count = influences(g, i, n, s);
    for (int t = 0; t < count; ++t) visit(s.ks[t], s.hs[t], n);
  }
}

template <class T>
DC3DCD_INLINE void axpy(T* dst, T h, const T* src, std::int64_t n) {
  for (std::int64_t c = 0; c < n; ++c) dst[c] += h * src[c];
}

// Row i of A: Σ_n h(n, k) f_n per kernel point k.
template <class T>
DC3DCD_INLINE void weightedSumsRowImpl(const Geometry<T>& g, std::int64_t i, const T* x, std::int64_t cin,
                                       T* ar, InfluenceScratch<T>& s) {
  std::fill(ar, ar + g.K * cin, T(0));
  forEachInfluence(g, i, s, [&](int k, T h, std::int64_t n) { axpy(ar + k * cin, h, x + n * cin, cin); });
}

// Backward of row i: rebuilds A's row (if `ar`) and scatters dA's row into dx (if `dar`).
template <class T>
DC3DCD_INLINE void backwardRowImpl(const Geometry<T>& g, std::int64_t i, const T* x, std::int64_t cin, T* ar,
                                   const T* dar, T* dx, InfluenceScratch<T>& s) {
  if (ar) std::fill(ar, ar + g.K * cin, T(0));
  forEachInfluence(g, i, s, [&](int k, T h, std::int64_t n) {
    if (ar) axpy(ar + k * cin, h, x + n * cin, cin);
    if (dar) axpy(dx + n * cin, h, dar + k * cin, cin);
  });
}

DC3DCD_MULTIVERSION void weightedSumsRow(const Geometry<float>& g, std::int64_t i, const float* x,
                                         std::int64_t cin, float* ar, InfluenceScratch<float>& s) {
  weightedSumsRowImpl(g, i, x, cin, ar, s);
}
DC3DCD_MULTIVERSION void weightedSumsRow(const Geometry<double>& g, std::int64_t i, const double* x,
                                         std::int64_t cin, double* ar, InfluenceScratch<double>& s) {
  weightedSumsRowImpl(g, i, x, cin, ar, s);
}
DC3DCD_MULTIVERSION void backwardRow(const Geometry<float>& g, std::int64_t i, const float* x, std::int64_t cin,
                                     float* ar, const float* dar, float* dx, InfluenceScratch<float>& s) {
  backwardRowImpl(g, i, x, cin, ar, dar, dx, s);
}
DC3DCD_MULTIVERSION void backwardRow(const Geometry<double>& g, std::int64_t i, const double* x, std::int64_t cin,
                                     double* ar, const double* dar, double* dx, InfluenceScratch<double>& s) {
  backwardRowImpl(g, i, x, cin, ar, dar, dx, s);
}

// Query rows per tile: A of one tile stays around 1 MB (it lives in cache between being built
// and being multiplied) but has at least 64 rows, so the per-tile GEMM stays efficient.
std::int64_t tileRows(std::int64_t width, std::size_t elementSize) {
  const std::int64_t budget = std::int64_t(1) << 20;
  return std::clamp<std::int64_t>(budget / std::max<std::int64_t>(1, width * std::int64_t(elementSize)), 64, 512);
}

// A [rows, width] scratch matrix reused across calls on this thread: fresh allocations per layer
// call cost page faults comparable to the arithmetic.
template <class T>
Tensor scratchMatrix(std::int64_t rows, std::int64_t width, int slot) {
  thread_local std::vector<T> buffers[2];
  std::vector<T>& b = buffers[slot];
  if (b.size() < std::size_t(rows * width)) b.resize(std::size_t(rows * width));
  return torch::from_blob(b.data(), {rows, width}, c10::CppTypeToScalarType<T>::value);
}

// Runs body(thread, firstRow, endRow) on `threads` static, contiguous row ranges in ONE parallel
// region (few regions: each costs a barrier, and a descheduled team member stalls the others).
template <class Body>
void forEachThreadRange(std::int64_t rows, int threads, Body&& body) {
  at::parallel_for(0, threads, 1, [&](std::int64_t t0, std::int64_t t1) {
    // Grad mode is thread-local: the worker threads must not record the GEMMs either.
    torch::NoGradGuard noGrad;
    for (std::int64_t t = t0; t < t1; ++t) body(t, rows * t / threads, rows * (t + 1) / threads);
  });
}

int threadsFor(std::int64_t rows, std::int64_t tile) {
  return int(std::max<std::int64_t>(1, std::min<std::int64_t>(at::get_num_threads(), (rows + tile - 1) / tile)));
}

// Each thread builds A tile by tile and multiplies it in place (out_tile = A_tile · W): the GEMMs
// run on LibTorch's threads with a single-threaded BLAS (see compute/compute_threads.h), not on a second
// thread pool competing for the same cores.
template <class T>
Tensor fusedForward(const Tensor& query, const Tensor& support, const Tensor& neighbours,
                    const Tensor& features, const Tensor& weights, const Tensor& kernelPoints,
                    double sigma) {
  const Geometry<T> g = geometryOf<T>(query, support, neighbours, kernelPoints, sigma);
  const std::int64_t cin = features.size(1), cout = weights.size(2), width = g.K * cin;
  const Tensor w = weights.detach().reshape({width, cout});
  Tensor out = torch::empty({g.nq, cout}, features.options());
  if (g.nq == 0) return out;
  const std::int64_t tile = tileRows(width, sizeof(T));
  const T* x = features.data_ptr<T>();
  forEachThreadRange(g.nq, threadsFor(g.nq, tile), [&](std::int64_t, std::int64_t begin, std::int64_t end) {
    const Tensor a = scratchMatrix<T>(tile, width, 0);
    InfluenceScratch<T> s(g.K);
    for (std::int64_t row0 = begin; row0 < end; row0 += tile) {
      const std::int64_t rows = std::min(tile, end - row0);
      T* base = a.data_ptr<T>();
      for (std::int64_t r = 0; r < rows; ++r) weightedSumsRow(g, row0 + r, x, cin, base + r * width, s);
      Tensor dst = out.narrow(0, row0, rows);
      at::mm_out(dst, a.narrow(0, 0, rows), w);
    }
  });
  return out;
}

// Per thread and tile: dA = dOut·Wᵀ (GEMM), one pass that computes the influences once per
// neighbour to rebuild A's rows (for dW) and scatter dA into the thread's own dFeatures buffer,
// then dW_thread += Aᵀ·dOut (GEMM). Threads own disjoint query rows and separate accumulators
// (summed at the end), so nothing is written concurrently and no atomics are needed. A is
// recomputed rather than kept from the forward pass: keeping it would cost K·Cin floats per
// query point per layer (as much as the reference's [N, K, Cin] intermediate).
template <class T>
std::pair<Tensor, Tensor> fusedBackward(const Tensor& gradOut, const Tensor& query,
                                        const Tensor& support, const Tensor& neighbours,
                                        const Tensor& features, const Tensor& weights,
                                        const Tensor& kernelPoints, double sigma, bool needFeatures,
                                        bool needWeights) {
  const Geometry<T> g = geometryOf<T>(query, support, neighbours, kernelPoints, sigma);
  const std::int64_t cin = features.size(1), cout = weights.size(2), width = g.K * cin;
  const Tensor w = weights.detach().reshape({width, cout});
  const std::int64_t tile = tileRows(width, sizeof(T));
  const int threads = threadsFor(g.nq, tile);
  Tensor dWs, dXs;
  if (needWeights) dWs = torch::zeros({threads, width, cout}, weights.options());
  if (needFeatures) dXs = torch::zeros({threads, g.ns, cin}, features.options());
  if (g.nq > 0 && (needFeatures || needWeights)) {
    const T* x = features.data_ptr<T>();
    forEachThreadRange(g.nq, threads, [&](std::int64_t t, std::int64_t begin, std::int64_t end) {
      const Tensor a = scratchMatrix<T>(tile, width, 0);
      const Tensor da = needFeatures ? scratchMatrix<T>(tile, width, 1) : Tensor();
      Tensor dW = needWeights ? dWs[t] : Tensor();
      T* dx = needFeatures ? dXs[t].data_ptr<T>() : nullptr;
      InfluenceScratch<T> s(g.K);
      for (std::int64_t row0 = begin; row0 < end; row0 += tile) {
        const std::int64_t rows = std::min(tile, end - row0);
        const Tensor dOut = gradOut.narrow(0, row0, rows);
        if (needFeatures) {
          Tensor dst = da.narrow(0, 0, rows);
          at::mm_out(dst, dOut, w.t());
        }
        T* aBase = a.data_ptr<T>();
        const T* daBase = needFeatures ? da.data_ptr<T>() : nullptr;
        for (std::int64_t r = 0; r < rows; ++r)
          backwardRow(g, row0 + r, x, cin, needWeights ? aBase + r * width : nullptr,
                      needFeatures ? daBase + r * width : nullptr, dx, s);
        if (needWeights) dW.addmm_(a.narrow(0, 0, rows).t(), dOut);
      }
    });
  }
  Tensor dX, dW;
  if (needFeatures) dX = threads == 1 ? dXs[0] : dXs.sum(0);
  if (needWeights) dW = (threads == 1 ? dWs[0] : dWs.sum(0)).view(weights.sizes());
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
