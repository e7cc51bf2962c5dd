#include "geometry/grid_subsampling.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "common/error.h"

namespace dc3dcd {

namespace {

// Sorted voxel runs: `order` lists input points grouped by voxel, `start[v]..start[v+1]` is voxel v.
struct VoxelRuns {
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> start;
};

VoxelRuns groupByVoxel(const float* xyz, std::size_t n, double voxel, const Eigen::Vector3d& origin) {
  if (!(voxel > 0) || !std::isfinite(voxel)) throw Error("grid subsampling: voxel size must be > 0");
  std::vector<std::array<std::int64_t, 3>> keys(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d)
      keys[i][d] = std::llround((origin[d] + double(xyz[3 * i + d])) / voxel);
  VoxelRuns runs;
  runs.order.resize(n);
  std::iota(runs.order.begin(), runs.order.end(), 0u);
  // Stable: points of one voxel keep input order, so ties and sums are reproducible.
  std::stable_sort(runs.order.begin(), runs.order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  for (std::size_t k = 0; k < n; ++k)
    if (k == 0 || keys[runs.order[k]] != keys[runs.order[k - 1]]) runs.start.push_back(std::uint32_t(k));
  runs.start.push_back(std::uint32_t(n));
  return runs;
}

std::vector<float> barycentres(const float* xyz, const VoxelRuns& runs) {
  const std::size_t voxels = runs.start.size() - 1;
  std::vector<float> out(3 * voxels);
  for (std::size_t v = 0; v < voxels; ++v) {
    double s[3] = {0, 0, 0};
    for (std::uint32_t k = runs.start[v]; k < runs.start[v + 1]; ++k)
      for (int d = 0; d < 3; ++d) s[d] += xyz[3 * std::size_t(runs.order[k]) + d];
    const double m = double(runs.start[v + 1] - runs.start[v]);
    for (int d = 0; d < 3; ++d) out[3 * v + d] = float(s[d] / m);
  }
  return out;
}

void reduceAttribute(const AttributeChannel& in, AttributeChannel& out, const VoxelRuns& runs) {
  const std::size_t voxels = runs.start.size() - 1;
  const bool mean = isRealValuedAttribute(in.info());
  std::vector<double> values;
  for (std::size_t v = 0; v < voxels; ++v) {
    values.clear();
    for (std::uint32_t k = runs.start[v]; k < runs.start[v + 1]; ++k) values.push_back(in.raw(runs.order[k]));
    if (mean) {
      out.setRaw(v, std::accumulate(values.begin(), values.end(), 0.0) / double(values.size()));
      continue;
    }
    // Majority, ties to the smallest value: after sorting, the first longest run wins.
    std::sort(values.begin(), values.end());
    double best = values[0];
    std::size_t bestCount = 0;
    for (std::size_t a = 0; a < values.size();) {
      std::size_t b = a;
      while (b < values.size() && values[b] == values[a]) ++b;
      if (b - a > bestCount) {
        bestCount = b - a;
        best = values[a];
      }
      a = b;
    }
    out.setRaw(v, best);
  }
}

// The runs of a subsampling rebuilt from its voxel map by a counting sort: input order inside a
// voxel, as groupByVoxel's stable sort leaves it, so that a reduction sees the same values in the
// same order (the same sums).
VoxelRuns runsOf(const std::vector<std::uint32_t>& voxelOf, std::size_t voxels) {
  VoxelRuns runs;
  runs.start.assign(voxels + 1, 0);
  for (const std::uint32_t v : voxelOf) {
    if (v >= voxels) throw Error("grid subsampling: a voxel index past the voxels (internal)");
    ++runs.start[v + 1];
  }
  for (std::size_t v = 0; v < voxels; ++v) runs.start[v + 1] += runs.start[v];
  std::vector<std::uint32_t> next(runs.start.begin(), runs.start.end() - 1);
  runs.order.resize(voxelOf.size());
  for (std::size_t i = 0; i < voxelOf.size(); ++i) runs.order[next[voxelOf[i]]++] = std::uint32_t(i);
  return runs;
}

// Input point -> its voxel (runsOf's inverse).
std::vector<std::uint32_t> voxelMap(const VoxelRuns& runs, std::size_t count) {
  std::vector<std::uint32_t> voxelOf(count);
  for (std::size_t v = 0; v + 1 < runs.start.size(); ++v)
    for (std::uint32_t k = runs.start[v]; k < runs.start[v + 1]; ++k) voxelOf[runs.order[k]] = std::uint32_t(v);
  return voxelOf;
}

GridSubsampling pointsOf(const PointCloud& cloud, const VoxelRuns& runs) {
  GridSubsampling result;
  result.cloud.setOrigin(cloud.origin());
  result.cloud.header() = cloud.header();
  result.cloud.positionVector() = barycentres(cloud.positions(), runs);
  result.voxelOf = voxelMap(runs, cloud.size());
  return result;
}

}  // namespace

bool isRealValuedAttribute(const AttributeInfo& info) {
  if (isFloatingPoint(info.type)) return true;
  static const char* averaged[] = {attr::Intensity, attr::Red, attr::Green, attr::Blue, attr::Nir,
                                   attr::ScanAngle};
  for (const char* n : averaged)
    if (info.name == n) return true;
  return false;
}

GridSubsampling gridSubsample(const PointCloud& cloud, double voxelSize) {
  const VoxelRuns runs = groupByVoxel(cloud.positions(), cloud.size(), voxelSize, cloud.origin());
  GridSubsampling result = pointsOf(cloud, runs);
  for (const auto& a : cloud.attributes()) reduceAttribute(a, result.cloud.addAttribute(a.info()), runs);
  return result;
}

GridSubsampling gridSubsamplePoints(const PointCloud& cloud, double voxelSize) {
  return pointsOf(cloud, groupByVoxel(cloud.positions(), cloud.size(), voxelSize, cloud.origin()));
}

void reduceChannelsOverVoxels(const PointCloud& cloud, const std::vector<std::uint32_t>& voxelOf, std::size_t voxels,
                              const std::vector<std::string>& names,
                              const std::function<void(std::size_t, const AttributeChannel*)>& take) {
  if (voxelOf.size() != cloud.size()) throw Error("grid subsampling: a voxel map of another cloud (internal)");
  const VoxelRuns runs = runsOf(voxelOf, voxels);
  for (std::size_t c = 0; c < names.size(); ++c) {
    const AttributeChannel* in = cloud.find(names[c]);
    if (!in) {
      take(c, nullptr);
      continue;
    }
    AttributeChannel out(in->info(), voxels);
    reduceAttribute(*in, out, runs);
    take(c, &out);
  }
}

std::vector<float> gridSubsamplePositions(const float* xyz, std::size_t count, double voxelSize,
                                          const Eigen::Vector3d& origin,
                                          std::vector<std::uint32_t>* voxelOf) {
  const VoxelRuns runs = groupByVoxel(xyz, count, voxelSize, origin);
  if (voxelOf) *voxelOf = voxelMap(runs, count);
  return barycentres(xyz, runs);
}

std::vector<std::int32_t> voxelMajority(const std::vector<std::uint32_t>& voxelOf, std::size_t voxels,
                                        const std::int32_t* labels) {
  // Sort (voxel, label) pairs once; the first longest label run of each voxel wins.
  std::vector<std::pair<std::uint32_t, std::int32_t>> pairs(voxelOf.size());
  for (std::size_t i = 0; i < voxelOf.size(); ++i) {
    if (voxelOf[i] >= voxels) throw Error("voxelMajority: voxel index out of range");
    pairs[i] = {voxelOf[i], labels[i]};
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::int32_t> out(voxels, -1);
  std::vector<std::size_t> bestCount(voxels, 0);
  for (std::size_t a = 0; a < pairs.size();) {
    std::size_t b = a;
    while (b < pairs.size() && pairs[b] == pairs[a]) ++b;
    const std::uint32_t v = pairs[a].first;
    if (b - a > bestCount[v]) {
      bestCount[v] = b - a;
      out[v] = pairs[a].second;
    }
    a = b;
  }
  return out;
}

}  // namespace dc3dcd
