#include "registration/coverage.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

std::vector<std::uint8_t> epoch2Coverage(const EpochPair& pair, float radius) {
  const PointCloud& e1 = pair.epoch1();
  const PointCloud& e2 = pair.epoch2();
  const KdTree plan1(e1.positions(), e1.size(), 2);
  std::vector<float> sq;
  plan1.nearestBatch(e2.positions(), e2.size(), &sq);
  std::vector<std::uint8_t> covered(e2.size());
  const float r2 = radius * radius;
  for (std::size_t i = 0; i < covered.size(); ++i) covered[i] = sq[i] <= r2;
  return covered;
}

std::size_t uncoveredCount(const std::vector<std::uint8_t>& coverage) {
  return std::size_t(std::count(coverage.begin(), coverage.end(), std::uint8_t(0)));
}

std::vector<float> coveredOnly(const std::vector<float>& values, const std::vector<std::uint8_t>& coverage) {
  if (values.size() != coverage.size())
    throw Error("coverage: " + std::to_string(coverage.size()) + " flags for " + std::to_string(values.size()) + " values");
  std::vector<float> out(values);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (!coverage[i]) out[i] = std::nanf("");
  return out;
}

void addCoverageChannel(PointCloud& cloud, const std::vector<std::uint8_t>& coverage) {
  cloud.add<std::uint8_t>(attr::Coverage, coverage, "1: epoch 1 has data within the feature radius in plan");
}

}  // namespace dc3dcd
