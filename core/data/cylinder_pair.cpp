#include "data/cylinder_pair.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace dc3dcd {

void rotateAboutVertical(std::vector<float>& xyz, float cx, float cy, double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const double x = double(xyz[i]) - cx, y = double(xyz[i + 1]) - cy;
    xyz[i] = float(cx + c * x - s * y);
    xyz[i + 1] = float(cy + s * x + c * y);
  }
}

void jitter(std::vector<float>& xyz, float sigma, float clip, Rng& rng) {
  for (float& v : xyz) v += float(std::clamp(double(sigma) * standardNormal(rng), -double(clip), double(clip)));
}

namespace {

void thin(std::vector<std::uint32_t>& points, float minKeep, Rng& rng) {
  const double keep = double(minKeep) + (1.0 - double(minKeep)) * uniform01(rng);
  std::size_t kept = 0;
  for (std::uint32_t p : points)
    if (uniform01(rng) < keep) points[kept++] = p;
  points.resize(std::max<std::size_t>(kept, std::min<std::size_t>(points.size(), 1)));  // never empty
}

}  // namespace

void thinCylinder(CylinderIndices& cylinder, const AugmentOptions& augmentation, Rng& rng) {
  if (!(augmentation.minKeep < 1.0f)) return;
  thin(cylinder.epoch1, augmentation.minKeep, rng);
  thin(cylinder.epoch2, augmentation.minKeep, rng);
}

void normalisedPositions(const CylinderSampler& sampler, const CylinderIndices& cylinder,
                         const CylinderCentre& centre, const AugmentOptions* augmentation, Rng* rng,
                         std::vector<float>& xyz1, std::vector<float>& xyz2) {
  if (!augmentation) {
    NormalisedCylinder n = normaliseCylinder(sampler, cylinder);
    xyz1 = std::move(n.xyz1);
    xyz2 = std::move(n.xyz2);
    return;
  }
  if (!rng) throw Error("cylinder augmentation needs a random generator");
  xyz1 = gatherPositions(sampler.points1(), cylinder.epoch1);
  xyz2 = gatherPositions(sampler.points2(), cylinder.epoch2);
  // Rotating about the centre (not the world origin as the reference) is the same after the
  // joint-minimum shift, and keeps float offsets small.
  const double theta = (uniform01(*rng) - 0.5) * 2.0 * M_PI;
  if (augmentation->rotate) {
    rotateAboutVertical(xyz1, centre.x, centre.y, theta);
    rotateAboutVertical(xyz2, centre.x, centre.y, theta);
  }
  if (augmentation->jitterSigma > 0) {
    jitter(xyz1, augmentation->jitterSigma, augmentation->jitterClip, *rng);
    jitter(xyz2, augmentation->jitterSigma, augmentation->jitterClip, *rng);
  }
  subtractJointMinimum(xyz1, xyz2);
}

std::vector<float> inputFeatures(const std::vector<std::uint32_t>& indices,
                                 const std::vector<float>& handCrafted, int handCraftedChannels) {
  const std::size_t channels = 1 + std::size_t(handCraftedChannels);
  std::vector<float> out(indices.size() * channels, 1.0f);
  if (handCraftedChannels == 0) return out;
  for (std::size_t k = 0; k < indices.size(); ++k)
    std::copy_n(handCrafted.data() + std::size_t(indices[k]) * handCraftedChannels, handCraftedChannels,
                out.data() + k * channels + 1);
  return out;
}

}  // namespace dc3dcd
