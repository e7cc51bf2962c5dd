// Small simulated cylinder pairs for the nn tests: a gently undulating ground sampled at the dl0
// spacing in a disk, one building in both epochs and a new one in epoch 2, with input features
// [1] or [1, 10 random values], turned into a NetworkBatch by the data pipeline's builder.
#pragma once

#include <cmath>
#include <numeric>
#include <vector>

#include "common/rng.h"
#include "data/pyramid.h"

namespace dc3dcd::test {

inline void addBox(std::vector<float>& xyz, float cx, float cy, float half, float height, float spacing) {
  for (float x = cx - half; x <= cx + half; x += spacing)
    for (float y = cy - half; y <= cy + half; y += spacing) xyz.insert(xyz.end(), {x, y, height});
  for (float z = spacing; z < height; z += spacing)
    for (float t = -half; t <= half; t += spacing) {
      xyz.insert(xyz.end(), {cx + t, cy - half, z});
      xyz.insert(xyz.end(), {cx + t, cy + half, z});
      xyz.insert(xyz.end(), {cx - half, cy + t, z});
      xyz.insert(xyz.end(), {cx + half, cy + t, z});
    }
}

inline std::vector<float> syntheticEpoch(Rng& rng, float radius, float spacing, bool newBuilding) {
  std::vector<float> xyz;
  for (float x = -radius; x <= radius; x += spacing)
    for (float y = -radius; y <= radius; y += spacing) {
      if (x * x + y * y > radius * radius) continue;
      const float jx = float(0.2 * (uniform01(rng) - 0.5)), jy = float(0.2 * (uniform01(rng) - 0.5));
      xyz.insert(xyz.end(), {x + jx, y + jy, float(0.3 * std::sin(x / 4.0) + 0.05 * standardNormal(rng))});
    }
  addBox(xyz, -radius / 3, -radius / 4, 2.5f * spacing, 6 * spacing, spacing);
  if (newBuilding) addBox(xyz, radius / 3, radius / 4, 2 * spacing, 4 * spacing, spacing);
  return xyz;
}

// Joint-minimum normalisation (§1.5) in place.
inline void normaliseJointly(std::vector<float>& a, std::vector<float>& b) {
  for (int axis = 0; axis < 3; ++axis) {
    float lo = 1e30f;
    for (std::size_t i = axis; i < a.size(); i += 3) lo = std::min(lo, a[i]);
    for (std::size_t i = axis; i < b.size(); i += 3) lo = std::min(lo, b[i]);
    for (std::size_t i = axis; i < a.size(); i += 3) a[i] -= lo;
    for (std::size_t i = axis; i < b.size(); i += 3) b[i] -= lo;
  }
}

inline std::vector<float> inputFeatures(std::size_t n, int channels, Rng& rng) {
  std::vector<float> f(n * channels);
  for (std::size_t i = 0; i < n; ++i) {
    f[i * channels] = 1.0f;
    for (int c = 1; c < channels; ++c) f[i * channels + c] = float(standardNormal(rng));
  }
  return f;
}

// `cylinders` pairs of radius `radius` (spacing = dl0) concatenated into one batch; labels2 are
// random in [0, clusters).
inline NetworkBatch syntheticBatch(std::uint64_t seed, int cylinders, float radius, const PyramidSpec& spec,
                                   int channels, int clusters) {
  std::vector<NetworkBatch> parts;
  for (int c = 0; c < cylinders; ++c) {
    Rng rng(deriveSeed(seed, c));
    CylinderPair pair;
    pair.xyz1 = syntheticEpoch(rng, radius, spec.firstGridSize, false);
    pair.xyz2 = syntheticEpoch(rng, radius, spec.firstGridSize, true);
    normaliseJointly(pair.xyz1, pair.xyz2);
    const std::size_t n1 = pair.xyz1.size() / 3, n2 = pair.xyz2.size() / 3;
    pair.featureChannels = channels;
    pair.features1 = inputFeatures(n1, channels, rng);
    pair.features2 = inputFeatures(n2, channels, rng);
    pair.sourceIndex2.resize(n2);
    std::iota(pair.sourceIndex2.begin(), pair.sourceIndex2.end(), 0u);
    for (std::size_t i = 0; i < n2; ++i) pair.labels2.push_back(std::int32_t(uniformIndex(rng, clusters)));
    parts.push_back(buildCylinderBatch(std::move(pair), spec));
  }
  return parts.size() == 1 ? std::move(parts[0]) : concatenateBatches(std::move(parts));
}

}  // namespace dc3dcd::test
