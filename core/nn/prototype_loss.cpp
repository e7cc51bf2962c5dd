#include "nn/prototype_loss.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <vector>

namespace dc3dcd::nn {
namespace {

using torch::Tensor;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

constexpr std::int64_t kTile = 256;

// For every tile of rows: logits = F_t · Pᵀ, then `visit(first row, logits block)`, optionally
// followed by dF_t = G_t · P when `gradOut` is given (G_t = the block after the visit). Threads
// own contiguous row ranges; one parallel region (ATen's ops inside it run on the calling thread).
template <class Visit>
void forEachTile(const Tensor& f, const Tensor& p, Tensor* gradOut, Visit&& visit) {
  const std::int64_t n = f.size(0), k = p.size(0);
  const int threads = int(std::max<std::int64_t>(1, std::min<std::int64_t>(at::get_num_threads(), (n + kTile - 1) / kTile)));
  at::parallel_for(0, threads, 1, [&](std::int64_t t0, std::int64_t t1) {
    torch::NoGradGuard noGrad;
    Tensor logits = torch::empty({kTile, k}, f.options());
    for (std::int64_t t = t0; t < t1; ++t) {
      const std::int64_t begin = n * t / threads, end = n * (t + 1) / threads;
      for (std::int64_t r0 = begin; r0 < end; r0 += kTile) {
        const std::int64_t rows = std::min(kTile, end - r0);
        Tensor block = logits.narrow(0, 0, rows);
        at::mm_out(block, f.narrow(0, r0, rows), p.t());
        visit(r0, block);
        if (gradOut) {
          Tensor dst = gradOut->narrow(0, r0, rows);
          at::mm_out(dst, block, p);
        }
      }
    }
  });
}

// The exponentials go through ATen's vectorised kernels (logsumexp, softmax: the CPU's widest
// SIMD, chosen at run time): n × K of them per pass, three passes a step, were ~10 % of a
// training step's samples as scalar double exp.
class PrototypeNll : public torch::autograd::Function<PrototypeNll> {
 public:
  static Tensor forward(AutogradContext* ctx, const Tensor& features, const Tensor& prototypes,
                        const Tensor& labels, const Tensor& classWeights) {
    ctx->save_for_backward({features, prototypes, labels, classWeights});
    const std::int64_t* y = labels.data_ptr<std::int64_t>();
    const float* w = classWeights.data_ptr<float>();
    std::vector<double> perRow(std::size_t(features.size(0)));
    forEachTile(features, prototypes, nullptr, [&](std::int64_t r0, const Tensor& block) {
      const Tensor lse = at::logsumexp(block, 1);
      const float* l = block.data_ptr<float>();
      const float* s = lse.data_ptr<float>();
      const std::int64_t k = block.size(1);
      for (std::int64_t r = 0; r < block.size(0); ++r) {
        const std::int64_t i = r0 + r;
        perRow[std::size_t(i)] = double(w[y[i]]) * (double(s[r]) - double(l[r * k + y[i]]));
      }
    });
    double num = 0, den = 0;
    for (std::size_t i = 0; i < perRow.size(); ++i) {
      num += perRow[i];
      den += w[y[i]];
    }
    ctx->saved_data["den"] = den;
    return torch::tensor(num / den, features.options());
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list s = ctx->get_saved_variables();
    const Tensor &f = s[0], &p = s[1], &labels = s[2], &classWeights = s[3];
    const double scale = grads[0].item<double>() / ctx->saved_data["den"].toDouble();
    const std::int64_t* y = labels.data_ptr<std::int64_t>();
    const float* w = classWeights.data_ptr<float>();
    Tensor df = torch::empty_like(f);
    // d/dl_ik = W_{y_i}/ΣW · (softmax_ik − [k = y_i]).
    forEachTile(f, p, &df, [&](std::int64_t r0, Tensor& block) {
      const std::int64_t rows = block.size(0), k = block.size(1);
      Tensor rowScale = torch::empty({rows, 1}, block.options());
      float* c = rowScale.data_ptr<float>();
      for (std::int64_t r = 0; r < rows; ++r) c[r] = float(scale * w[y[r0 + r]]);
      at::_softmax_out(block, block.clone(), 1, false);
      block.mul_(rowScale);
      float* l = block.data_ptr<float>();
      for (std::int64_t r = 0; r < rows; ++r) l[r * k + y[r0 + r]] -= c[r];
    });
    return {df, Tensor(), Tensor(), Tensor()};
  }
};

}  // namespace

torch::Tensor prototypeWeightedNll(const Tensor& features, const Tensor& prototypes, const Tensor& labels,
                                   const Tensor& classWeights) {
  return PrototypeNll::apply(features.contiguous(), prototypes.detach().contiguous(), labels.contiguous(),
                             classWeights.contiguous());
}

}  // namespace dc3dcd::nn
