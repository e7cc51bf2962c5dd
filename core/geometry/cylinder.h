// Vertical cylinder pairs (reference-method.md §1.4, §1.5): the points of BOTH epochs whose
// planar (x, y) distance to one centre is ≤ r (unbounded in z), the joint-minimum normalisation
// of such a pair, and the two ways the reference generates cylinder centres — the regular grid
// (k-means pass, validation, test) and the pseudo-label-balanced random draw (training).
//
// Coordinates: centres and points are float offsets from the pair's shared origin (EpochPair,
// or two clouds rebased on one origin), never absolute coordinates. Grid keys are computed on
// absolute coordinates (origin + offset), as the reference does, so the voxel grids do not
// depend on the chosen origin.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cloud/epoch_pair.h"
#include "common/rng.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

// A cylinder centre in the shared offset frame; `label` is the voxel-majority (pseudo-)label of
// a training candidate, -1 for grid centres.
struct CylinderCentre {
  float x = 0, y = 0;
  std::int32_t label = -1;
};

// The point indices of each epoch inside one vertical cylinder (sorted ascending, so the order
// does not depend on the tree). A pair with an empty side cannot be normalised or fed to the
// network: callers check `empty()` and skip (the reference silently substitutes the next centre).
struct CylinderIndices {
  std::vector<std::uint32_t> epoch1, epoch2;
  bool empty() const { return epoch1.empty() || epoch2.empty(); }
};

// 2-D k-d trees on (x, y) of both epochs, built once, queried for every cylinder. Holds pointers
// to the clouds' positions: the clouds must outlive the sampler and must not be modified.
class CylinderSampler {
 public:
  // Both clouds must share one origin (throws Error otherwise).
  CylinderSampler(const PointCloud& epoch1, const PointCloud& epoch2);
  explicit CylinderSampler(const EpochPair& pair) : CylinderSampler(pair.epoch1(), pair.epoch2()) {}
  // Raw interleaved float xyz already in one shared frame.
  CylinderSampler(const float* xyz1, std::size_t n1, const float* xyz2, std::size_t n2);

  // Points with planar distance ≤ radius to (cx, cy), in both epochs.
  CylinderIndices extract(float cx, float cy, float radius) const;
  CylinderIndices extract(const CylinderCentre& c, float radius) const { return extract(c.x, c.y, radius); }

  // True when both epochs have at least one point in the cylinder (cheaper than extract()).
  bool hasBothEpochs(float cx, float cy, float radius) const;

  const KdTree& tree1() const { return tree1_; }
  const KdTree& tree2() const { return tree2_; }
  const float* points1() const { return tree1_.points(); }
  const float* points2() const { return tree2_.points(); }

 private:
  KdTree tree1_, tree2_;
};

// The two clouds of a pair, gathered as interleaved float xyz and translated by the per-axis
// minimum of their union (§1.5): no centring, no scaling, one shared shift so the epochs stay
// co-registered. `shift` is what was subtracted (in the input frame).
struct NormalisedCylinder {
  std::vector<float> xyz1, xyz2;
  Eigen::Vector3f shift = Eigen::Vector3f::Zero();
};

// Gathers xyz[3*i ...] for i in indices.
std::vector<float> gatherPositions(const float* xyz, const std::vector<std::uint32_t>& indices);

// Subtracts the per-axis minimum of the union of both clouds from both, in place; returns it.
// Throws Error when either cloud is empty (the reference fails there too, §1.4). Used after
// augmentation (rotation + jitter), which the training sampler applies to the gathered points.
Eigen::Vector3f subtractJointMinimum(std::vector<float>& xyz1, std::vector<float>& xyz2);

// gatherPositions + subtractJointMinimum for an extracted cylinder (no augmentation).
NormalisedCylinder normaliseCylinder(const CylinderSampler& sampler, const CylinderIndices& cylinder);

// ---- Centre generation -------------------------------------------------------------------------

enum class GridCentreMode {
  // The reference (§1.4 mode 2): barycentre of every occupied 3-D voxel of size r/2. Columns
  // with several occupied vertical voxels give several almost identical centres (duplicates in
  // plan); every planar location is covered by ~π r²/(r/2)² ≈ 12.6 columns × the layers.
  PerVoxel3D,
  // De-duplicated: one centre per occupied planar (x, y) cell of size r/2, at the planar
  // barycentre of the cell's points. Same coverage, fewer redundant cylinders (≈ 12.6 per place).
  PerColumn2D,
};

// Regular-grid centres over epoch 2 (`xyz2`, offsets from `origin`; the grid is aligned on
// absolute coordinates, key = round(p / spacing), spacing 0 = the reference's r/2). Centres are
// in the offset frame, ordered by voxel key, label -1.
std::vector<CylinderCentre> gridCentres(const float* xyz2, std::size_t n2, const Eigen::Vector3d& origin,
                                        float radius, GridCentreMode mode = GridCentreMode::PerVoxel3D,
                                        float spacing = 0);
std::vector<CylinderCentre> gridCentres(const PointCloud& epoch2, float radius,
                                        GridCentreMode mode = GridCentreMode::PerVoxel3D, float spacing = 0);

// The centres whose cylinder has points of both epochs, in order; `skipped` (if given) receives
// how many were dropped. Grid mode of the reference substitutes the next centre instead; here
// the empty ones are simply not used (and reported).
std::vector<CylinderCentre> nonEmptyCentres(const CylinderSampler& sampler,
                                            const std::vector<CylinderCentre>& centres, float radius,
                                            std::size_t* skipped = nullptr);

// Training candidates (§1.4 mode 1): epoch 2 grid-subsampled in 3-D with voxel r/10 (rounded keys
// on absolute coordinates), one candidate per voxel at its barycentre, carrying the voxel's
// majority label (ties to the smallest id). `labels2` has one (pseudo-)label per epoch-2 point.
std::vector<CylinderCentre> trainingCandidates(const float* xyz2, std::size_t n2,
                                               const Eigen::Vector3d& origin,
                                               const std::int32_t* labels2, float radius);
// The same in two steps, so that the voxels are found once and only the labels change (a
// streamed dataset keeps the voxels of a tile whose points it has released): the r/10 voxels
// (label −1) and each point's voxel, then the voxels' majority labels.
struct CandidateVoxels {
  std::vector<CylinderCentre> centres;
  std::vector<std::uint32_t> voxelOf;  // per epoch-2 point
};
CandidateVoxels candidateVoxels(const float* xyz2, std::size_t n2, const Eigen::Vector3d& origin, float radius);
std::vector<CylinderCentre> labelledCandidates(const CandidateVoxels& voxels, const std::int32_t* labels2);

// The label-balanced random draw of training centres (§1.4 mode 1, §4.6): label k (among the
// labels present in the candidates) with p_k ∝ sqrt(mean_j(m_j) / m_k), m_k = number of
// candidates of label k, normalised to sum 1; then a candidate of that label uniformly.
// Rebuild it whenever the pseudo-labels change (after every clustering step).
class BalancedCentreDraw {
 public:
  // `referenceIndexing`: pick the candidate as floor(u · (n_k − 1)) like the reference, so the
  // last candidate of a label is never drawn unless n_k = 1. Off by default (uniform over all
  // n_k, which is what the reference intends). Throws Error for no candidates.
  explicit BalancedCentreDraw(std::vector<CylinderCentre> candidates, bool referenceIndexing = false);

  const CylinderCentre& draw(Rng& rng) const;

  const std::vector<std::int32_t>& labels() const { return labels_; }         // ascending
  const std::vector<double>& probabilities() const { return probability_; }   // p_k per labels()[k]
  const std::vector<CylinderCentre>& candidates() const { return candidates_; }  // grouped by label
  std::size_t candidatesOf(std::size_t labelSlot) const { return start_[labelSlot + 1] - start_[labelSlot]; }

 private:
  std::vector<CylinderCentre> candidates_;  // sorted by label (stable)
  std::vector<std::int32_t> labels_;
  std::vector<std::size_t> start_;          // labels_.size() + 1 run starts into candidates_
  std::vector<double> probability_, cumulative_;
  bool referenceIndexing_ = false;
};

}  // namespace dc3dcd
