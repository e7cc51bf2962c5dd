// One cylinder pair as the network sees it before the pyramid: the dl0 points of both epochs in
// one vertical cylinder, translated by their joint per-axis minimum (§1.5), optionally augmented
// (§1.7), with the input features of both epochs (§1.6) and, for epoch 2, where every point came
// from and its (pseudo-)label. Extraction itself is geometry/cylinder.h; this file owns the
// augmentation and the feature layout.
#pragma once

#include <cstdint>
#include <vector>

#include "common/rng.h"
#include "geometry/cylinder.h"

namespace dc3dcd {

struct CylinderPair {
  std::uint32_t tile = 0;
  CylinderCentre centre;                  // shared offset frame of the tile
  std::vector<float> xyz1, xyz2;          // interleaved, normalised (joint minimum = 0 per axis)
  std::vector<float> features1, features2;  // [n, featureChannels]
  int featureChannels = 1;
  std::vector<std::uint32_t> sourceIndex2;  // index of each epoch-2 point in its dl0 cloud
  std::vector<std::int32_t> labels2;        // per epoch-2 point; empty when there are no labels
};

// Training augmentation (§1.7): rotation about the vertical axis through the cylinder centre by
// θ uniform in [−π, π), the same for both epochs; then independent Gaussian jitter of σ on every
// coordinate, each draw clipped to ±clip. No scaling, no flip, features not rotated.
// Not in the reference: `minKeep` < 1 thins each epoch of a training cylinder on its own, every
// dl0 point kept with a probability drawn uniformly in [minKeep, 1] per epoch and cylinder. The
// network must then predict a point's pseudo-label whatever the density of either epoch around it
// (the invariance DeepCluster learns is the one its augmentations teach), since real epochs differ
// in density by factors of 0.5-2 where nothing changed.
struct AugmentOptions {
  bool rotate = true;
  float jitterSigma = 0.01f;
  float jitterClip = 0.05f;
  float minKeep = 1.0f;
};

// The density augmentation: drops points of both epochs as `augmentation.minKeep` says (draws, in
// order: epoch 1's keep ratio, its points, epoch 2's ratio, its points). Every epoch keeps at least
// one point. No draw at all when minKeep >= 1.
void thinCylinder(CylinderIndices& cylinder, const AugmentOptions& augmentation, Rng& rng);

// Gathers both epochs of `cylinder` from the sampler's clouds; with `augmentation` (and `rng`)
// rotates about (centre.x, centre.y) and jitters before the joint-minimum shift, otherwise only
// shifts (normaliseCylinder). The random draws are, in order: θ, then the jitter of epoch 1's
// points (x, y, z per point), then epoch 2's.
void normalisedPositions(const CylinderSampler& sampler, const CylinderIndices& cylinder,
                         const CylinderCentre& centre, const AugmentOptions* augmentation, Rng* rng,
                         std::vector<float>& xyz1, std::vector<float>& xyz2);

// Rotation about the z axis through (cx, cy) by `theta`, in place.
void rotateAboutVertical(std::vector<float>& xyz, float cx, float cy, double theta);

// Clipped Gaussian jitter on every coordinate, in place.
void jitter(std::vector<float>& xyz, float sigma, float clip, Rng& rng);

// Input features (§1.6): per point [1, f0..f(F−1)], F = handCrafted.size() / n_cloud (0 or 10).
// `handCrafted` is the dl0 cloud's [n_cloud, F] table (raw values, never standardised).
std::vector<float> inputFeatures(const std::vector<std::uint32_t>& indices,
                                 const std::vector<float>& handCrafted, int handCraftedChannels);

}  // namespace dc3dcd
