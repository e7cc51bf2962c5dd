#include "geometry/cylinder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "common/error.h"
#include "geometry/grid_subsampling.h"

namespace dc3dcd {

// ---- Extraction ----------------------------------------------------------------------------------

CylinderSampler::CylinderSampler(const float* xyz1, std::size_t n1, const float* xyz2, std::size_t n2)
    : tree1_(xyz1, n1, 2), tree2_(xyz2, n2, 2) {}

namespace {
const PointCloud& checkedSameOrigin(const PointCloud& a, const PointCloud& b) {
  if (a.origin() != b.origin())
    throw Error("cylinder sampler: the two epochs must share one origin (build an EpochPair)");
  return a;
}
}  // namespace

CylinderSampler::CylinderSampler(const PointCloud& epoch1, const PointCloud& epoch2)
    : CylinderSampler(checkedSameOrigin(epoch1, epoch2).positions(), epoch1.size(), epoch2.positions(),
                      epoch2.size()) {}

CylinderIndices CylinderSampler::extract(float cx, float cy, float radius) const {
  const float q[3] = {cx, cy, 0.0f};
  CylinderIndices c;
  tree1_.radius(q, radius, c.epoch1);
  tree2_.radius(q, radius, c.epoch2);
  // Sorted indices: the point order inside a cylinder (and so every downstream tie) does not
  // depend on the tree's internal layout.
  std::sort(c.epoch1.begin(), c.epoch1.end());
  std::sort(c.epoch2.begin(), c.epoch2.end());
  return c;
}

bool CylinderSampler::hasBothEpochs(float cx, float cy, float radius) const {
  const float q[3] = {cx, cy, 0.0f};
  // The nearest planar point decides: no need to collect the whole cylinder.
  float d1 = 0, d2 = 0;
  if (tree1_.nearest(q, &d1) == kNoNeighbour || tree2_.nearest(q, &d2) == kNoNeighbour) return false;
  const float r2 = radius * radius;
  return d1 <= r2 && d2 <= r2;
}

// ---- Normalisation -------------------------------------------------------------------------------

std::vector<float> gatherPositions(const float* xyz, const std::vector<std::uint32_t>& indices) {
  std::vector<float> out(3 * indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k)
    for (int d = 0; d < 3; ++d) out[3 * k + d] = xyz[3 * std::size_t(indices[k]) + d];
  return out;
}

Eigen::Vector3f subtractJointMinimum(std::vector<float>& xyz1, std::vector<float>& xyz2) {
  if (xyz1.empty() || xyz2.empty())
    throw Error(std::string("cylinder normalisation: the cylinder has no point in epoch ") +
                (xyz1.empty() ? "1" : "2") + " (skip empty cylinders before normalising)");
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  for (const auto* xyz : {&xyz1, &xyz2})
    for (std::size_t i = 0; i < xyz->size(); i += 3)
      for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], (*xyz)[i + d]);
  for (auto* xyz : {&xyz1, &xyz2})
    for (std::size_t i = 0; i < xyz->size(); i += 3)
      for (int d = 0; d < 3; ++d) (*xyz)[i + d] -= lo[d];
  return lo;
}

NormalisedCylinder normaliseCylinder(const CylinderSampler& sampler, const CylinderIndices& cylinder) {
  NormalisedCylinder out;
  out.xyz1 = gatherPositions(sampler.points1(), cylinder.epoch1);
  out.xyz2 = gatherPositions(sampler.points2(), cylinder.epoch2);
  out.shift = subtractJointMinimum(out.xyz1, out.xyz2);
  return out;
}

// ---- Centres -------------------------------------------------------------------------------------

namespace {
void checkRadius(float radius) {
  if (!(radius > 0) || !std::isfinite(radius)) throw Error("cylinder radius must be > 0");
}

std::vector<CylinderCentre> centresFromXyz(const std::vector<float>& xyz) {
  std::vector<CylinderCentre> out(xyz.size() / 3);
  for (std::size_t v = 0; v < out.size(); ++v) out[v] = {xyz[3 * v], xyz[3 * v + 1], -1};
  return out;
}

// One centre per occupied planar cell (key = round(p / cell) on absolute x, y), at the planar
// barycentre of the cell's points, ordered by (kx, ky).
std::vector<CylinderCentre> columnCentres(const float* xyz, std::size_t n, const Eigen::Vector3d& origin,
                                          double cell) {
  std::vector<std::array<std::int64_t, 2>> keys(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int d = 0; d < 2; ++d) keys[i][d] = std::llround((origin[d] + double(xyz[3 * i + d])) / cell);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
  std::vector<CylinderCentre> out;
  for (std::size_t a = 0; a < n;) {
    std::size_t b = a;
    double sx = 0, sy = 0;
    for (; b < n && keys[order[b]] == keys[order[a]]; ++b) {
      sx += xyz[3 * std::size_t(order[b])];
      sy += xyz[3 * std::size_t(order[b]) + 1];
    }
    out.push_back({float(sx / double(b - a)), float(sy / double(b - a)), -1});
    a = b;
  }
  return out;
}
}  // namespace

std::vector<CylinderCentre> gridCentres(const float* xyz2, std::size_t n2, const Eigen::Vector3d& origin,
                                        float radius, GridCentreMode mode, float spacing) {
  checkRadius(radius);
  if (!(spacing >= 0) || !std::isfinite(spacing)) throw Error("grid spacing must be >= 0");
  const double voxel = spacing > 0 ? double(spacing) : double(radius) / 2.0;
  if (mode == GridCentreMode::PerColumn2D) return columnCentres(xyz2, n2, origin, voxel);
  return centresFromXyz(gridSubsamplePositions(xyz2, n2, voxel, origin));
}

std::vector<CylinderCentre> gridCentres(const PointCloud& epoch2, float radius, GridCentreMode mode, float spacing) {
  return gridCentres(epoch2.positions(), epoch2.size(), epoch2.origin(), radius, mode, spacing);
}

std::vector<CylinderCentre> nonEmptyCentres(const CylinderSampler& sampler,
                                            const std::vector<CylinderCentre>& centres, float radius,
                                            std::size_t* skipped) {
  std::vector<char> keep(centres.size());
#pragma omp parallel for schedule(dynamic, 64) if (centres.size() > 256)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(centres.size()); ++i)
    keep[i] = sampler.hasBothEpochs(centres[i].x, centres[i].y, radius);
  std::vector<CylinderCentre> out;
  for (std::size_t i = 0; i < centres.size(); ++i)
    if (keep[i]) out.push_back(centres[i]);
  if (skipped) *skipped = centres.size() - out.size();
  return out;
}

std::vector<CylinderCentre> trainingCandidates(const float* xyz2, std::size_t n2,
                                               const Eigen::Vector3d& origin,
                                               const std::int32_t* labels2, float radius) {
  return labelledCandidates(candidateVoxels(xyz2, n2, origin, radius), labels2);
}

CandidateVoxels candidateVoxels(const float* xyz2, std::size_t n2, const Eigen::Vector3d& origin, float radius) {
  checkRadius(radius);
  CandidateVoxels out;
  out.centres = centresFromXyz(gridSubsamplePositions(xyz2, n2, double(radius) / 10.0, origin, &out.voxelOf));
  return out;
}

std::vector<CylinderCentre> labelledCandidates(const CandidateVoxels& voxels, const std::int32_t* labels2) {
  std::vector<CylinderCentre> out = voxels.centres;
  const std::vector<std::int32_t> majority = voxelMajority(voxels.voxelOf, out.size(), labels2);
  for (std::size_t v = 0; v < out.size(); ++v) out[v].label = majority[v];
  return out;
}

// ---- Balanced draw -------------------------------------------------------------------------------

BalancedCentreDraw::BalancedCentreDraw(std::vector<CylinderCentre> candidates, bool referenceIndexing)
    : candidates_(std::move(candidates)), referenceIndexing_(referenceIndexing) {
  if (candidates_.empty()) throw Error("balanced cylinder draw: no candidate centre");
  std::stable_sort(candidates_.begin(), candidates_.end(),
                   [](const CylinderCentre& a, const CylinderCentre& b) { return a.label < b.label; });
  for (std::size_t i = 0; i < candidates_.size(); ++i)
    if (i == 0 || candidates_[i].label != candidates_[i - 1].label) {
      labels_.push_back(candidates_[i].label);
      start_.push_back(i);
    }
  start_.push_back(candidates_.size());
  // p_k ∝ sqrt(mean(m) / m_k), over the labels present only.
  const double mean = double(candidates_.size()) / double(labels_.size());
  double sum = 0;
  for (std::size_t k = 0; k < labels_.size(); ++k) {
    probability_.push_back(std::sqrt(mean / double(candidatesOf(k))));
    sum += probability_.back();
  }
  double acc = 0;
  for (double& p : probability_) {
    p /= sum;
    acc += p;
    cumulative_.push_back(acc);
  }
  cumulative_.back() = 1.0;
}

const CylinderCentre& BalancedCentreDraw::draw(Rng& rng) const {
  const double u = uniform01(rng);
  const std::size_t k = std::size_t(std::upper_bound(cumulative_.begin(), cumulative_.end(), u) -
                                    cumulative_.begin());
  const std::size_t slot = std::min(k, labels_.size() - 1);
  const std::size_t n = candidatesOf(slot);
  std::size_t pick;
  if (referenceIndexing_)
    pick = std::size_t(std::floor(uniform01(rng) * double(n - 1)));
  else
    pick = std::size_t(uniformIndex(rng, n));
  return candidates_[start_[slot] + pick];
}

}  // namespace dc3dcd
