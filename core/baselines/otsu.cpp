#include "baselines/otsu.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"

namespace dc3dcd {

std::size_t otsuBin(const std::vector<double>& histogram) {
  double total = 0, totalMoment = 0;
  for (std::size_t k = 0; k < histogram.size(); ++k) {
    if (!(histogram[k] >= 0)) throw Error("Otsu: histogram bin " + std::to_string(k) + " is negative");
    total += histogram[k];
    totalMoment += double(k) * histogram[k];
  }
  if (!(total > 0)) throw Error("Otsu: the histogram is empty");
  std::size_t best = histogram.size() - 1;
  double bestVariance = -1;
  double w0 = 0, m0 = 0;
  for (std::size_t k = 0; k + 1 < histogram.size(); ++k) {
    w0 += histogram[k];
    m0 += double(k) * histogram[k];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double mu0 = m0 / w0, mu1 = (totalMoment - m0) / w1;
    const double between = w0 * w1 * (mu0 - mu1) * (mu0 - mu1);
    if (between > bestVariance) {  // strict: the first maximum wins, as numpy.argmax
      bestVariance = between;
      best = k;
    }
  }
  return best;
}

double otsuThreshold(const std::vector<float>& values, std::size_t bins) {
  if (bins < 2) throw Error("Otsu: need at least 2 histogram bins (got " + std::to_string(bins) + ")");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (float v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
    }
  if (!(lo <= hi)) throw Error("Otsu: no finite value among " + std::to_string(values.size()) + " distances");
  if (lo == hi) return lo;
  const double width = (hi - lo) / double(bins);
  std::vector<double> histogram(bins, 0.0);
  for (float v : values)
    if (std::isfinite(v))
      histogram[std::min(bins - 1, std::size_t((double(v) - lo) / width))] += 1;  // max → last bin
  return lo + (double(otsuBin(histogram)) + 0.5) * width;
}

std::vector<std::uint8_t> changedAbove(const std::vector<float>& values, double threshold) {
  std::vector<std::uint8_t> changed(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) changed[i] = double(values[i]) > threshold ? 1 : 0;
  return changed;
}

void addOtsuChangedChannel(PointCloud& cloud, const std::vector<std::uint8_t>& changed) {
  if (cloud.size() != changed.size())
    throw Error("Otsu channel: the cloud has " + std::to_string(cloud.size()) + " points but there are " +
                std::to_string(changed.size()) + " flags");
  std::uint8_t* out = cloud.add<std::uint8_t>(attr::C2COtsuChanged, "C2C > Otsu threshold");
  std::copy(changed.begin(), changed.end(), out);
}

}  // namespace dc3dcd
