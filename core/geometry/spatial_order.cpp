#include "geometry/spatial_order.h"

#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__GLIBCXX__) && defined(_OPENMP)
#include <parallel/algorithm>
#endif

namespace dc3dcd {

namespace {

// The 10 low bits of x spread to every third bit.
std::uint64_t spreadBits(std::uint64_t x) {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x30000ff;
  x = (x | (x << 8)) & 0x300f00f;
  x = (x | (x << 4)) & 0x30c30c3;
  x = (x | (x << 2)) & 0x9249249;
  return x;
}

std::vector<float> gather(const float* xyz, const std::vector<std::uint32_t>& order) {
  std::vector<float> out(3 * order.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(order.size()); ++i)
    std::copy(xyz + 3 * std::size_t(order[i]), xyz + 3 * std::size_t(order[i]) + 3, out.data() + 3 * i);
  return out;
}

}  // namespace

std::vector<std::uint32_t> spatialOrder(const float* xyz, std::size_t count, MortonGrid grid) {
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<float>::infinity(), hi[k] = -lo[k];
  for (std::size_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k)
      if (std::isfinite(xyz[3 * i + k])) lo[k] = std::min(lo[k], xyz[3 * i + k]), hi[k] = std::max(hi[k], xyz[3 * i + k]);
  double scale[3];  // cells per metre
  for (int k = 0; k < 3; ++k) scale[k] = hi[k] > lo[k] ? 1023.999 / (double(hi[k]) - lo[k]) : 0.0;
  if (grid == MortonGrid::Cubic) {
    double extent = 0;
    for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[k] > lo[k] ? double(hi[k]) - lo[k] : 0.0);
    for (double& s : scale) s = extent > 0 ? 1023.999 / extent : 0.0;
  }
  // Key = 30-bit Morton code above the 32-bit index: one integer sort, stable by index.
  std::vector<std::uint64_t> keys(count);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(count); ++i) {
    std::uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
      const double c = (double(xyz[3 * i + k]) - lo[k]) * scale[k];
      if (!std::isfinite(xyz[3 * i + k])) {
        code = (std::uint64_t(1) << 30) - 1;  // after every finite point
        break;
      }
      code |= spreadBits(std::uint64_t(std::clamp(c, 0.0, 1023.0))) << k;
    }
    keys[i] = (code << 32) | std::uint64_t(i);
  }
#if defined(__GLIBCXX__) && defined(_OPENMP)
  __gnu_parallel::sort(keys.begin(), keys.end());
#else
  std::sort(keys.begin(), keys.end());
#endif
  std::vector<std::uint32_t> order(count);
  for (std::size_t i = 0; i < count; ++i) order[i] = std::uint32_t(keys[i] & 0xffffffffu);
  return order;
}

SortedKdTree::SortedKdTree(const float* xyz, std::size_t count, MortonGrid grid)
    : original_(spatialOrder(xyz, count, grid)), xyz_(gather(xyz, original_)), tree_(xyz_.data(), count) {}

}  // namespace dc3dcd
