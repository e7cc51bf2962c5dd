#include "features/change_context.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "common/parallel_chunks.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"

namespace dc3dcd {

namespace {

constexpr std::size_t kChunk = 1 << 13;
constexpr int kHeightFeature = 8, kStabilityFeature = 9;  // f8, f9

// One feature channel of `cloud` as floats (the two this needs, not all ten: a 1 km² pair's
// epochs hold 11 M points).
std::vector<float> featureColumn(const PointCloud& cloud, int f, const std::string& name) {
  const AttributeChannel* channel = cloud.find(featureName(f));
  if (!channel) throwFileError(name, std::string("no field '") + featureName(f) + "' (compute the hand-crafted features first)");
  std::vector<float> column(cloud.size());
  for (std::size_t i = 0; i < column.size(); ++i) column[i] = float(channel->value(i));
  return column;
}

}  // namespace

std::vector<float> changeContextFeatures(const EpochPair& pair, float radius, Progress& progress) {
  return changeContextFeatures(pair.epoch2(), pair.epoch1(), radius, pair.name2(), pair.name1(), progress);
}

std::vector<float> changeContextFeatures(const PointCloud& e2, const PointCloud& e1, float radius, const std::string& name2,
                                         const std::string& name1, Progress& progress) {
  if (e1.size() == 0 || e2.size() == 0) throw Error("change context features: an epoch is empty");
  const std::vector<float> height1 = featureColumn(e1, kHeightFeature, name1),
                           stability2 = featureColumn(e2, kStabilityFeature, name2);
  const KdTree planar1(e1, 2), tree1(e1, 3), tree2(e2, 3);
  const std::size_t n = e2.size(), c = kChangeContextFeatures;
  const float *z1 = e1.positions(), *p2 = e2.positions();
  std::vector<float> out(n * c, 0.0f);
  // Every value is independent of the trees' visiting order, so that a streamed window (a subset
  // in the same index order) gives the whole pair's bits: max and min over the whole cylinder,
  // a distance, the nearest point by (distance, index), and a sum in index order.
  struct Scratch {
    std::vector<std::uint32_t> near;
  };
  parallelForChunks<Scratch>((n + kChunk - 1) / kChunk, progress, [&](std::size_t chunk, Scratch& scratch) {
    const std::size_t begin = chunk * kChunk, rows = std::min(kChunk, n - begin);
    std::vector<std::uint32_t>& near = scratch.near;
    for (std::size_t r = 0; r < rows; ++r) {
      const float* q = p2 + 3 * (begin + r);
      float* o = out.data() + (begin + r) * c;
      planar1.radius(q, radius, near);
      if (!near.empty()) {
        float top = -std::numeric_limits<float>::infinity(), bottom = std::numeric_limits<float>::infinity();
        for (std::uint32_t k : near) top = std::max(top, z1[3 * std::size_t(k) + 2]), bottom = std::min(bottom, z1[3 * std::size_t(k) + 2]);
        o[0] = top - q[2], o[1] = q[2] - bottom;
      }
      float d2 = 0;
      tree1.nearest(q, &d2);
      o[2] = std::sqrt(d2);
      std::uint32_t nearest2 = 0;
      float planarD2 = 0;
      planar1.knnByIndex(q, 1, &nearest2, &planarD2);
      o[3] = height1[nearest2];
      tree2.radius(q, radius, near);  // p itself among them
      std::sort(near.begin(), near.end());
      double stability = 0;
      for (std::uint32_t k : near) stability += stability2[k];
      o[4] = near.empty() ? stability2[begin + r] : float(stability / double(near.size()));
    }
  }, 1);
  return out;
}

const char* changeContextName(int c) {
  static const char* const names[kChangeContextFeatures] = {"ctx_above", "ctx_below", "ctx_c2c", "ctx_height", "ctx_stability"};
  return names[c];
}

void removeChangeContextChannels(PointCloud& cloud) {
  for (int c = 0; c < kChangeContextFeatures; ++c) cloud.removeAttribute(changeContextName(c));
}

bool hasChangeContextChannels(const PointCloud& cloud) {
  for (int c = 0; c < kChangeContextFeatures; ++c)
    if (!cloud.find(changeContextName(c))) return false;
  return true;
}

bool ensureChangeContextChannels(EpochPair& pair, float radius, Progress& progress) {
  return ensureChangeContextChannels(pair.epoch1(), pair.epoch2(), radius, pair.name1(), pair.name2(), progress);
}

bool ensureChangeContextChannels(PointCloud& epoch1, PointCloud& epoch2, float radius, const std::string& name1,
                                 const std::string& name2, Progress& progress) {
  PointCloud* epochs[2] = {&epoch1, &epoch2};
  const std::string* names[2] = {&name1, &name2};
  static const char* const descriptions[kChangeContextFeatures] = {
      "other epoch's top above, m", "other epoch's bottom below, m", "cloud-to-cloud distance, m",
      "other epoch's height there, m", "mean stability around"};
  std::vector<float> values[2];
  for (int e = 0; e < 2; ++e) {
    if (hasChangeContextChannels(*epochs[e])) continue;
    SubProgress step(progress, 0.5 * e, 0.5 * (e + 1));
    values[e] = changeContextFeatures(*epochs[e], *epochs[1 - e], radius, *names[e], *names[1 - e], step);
  }
  bool computed = false;
  for (int e = 0; e < 2; ++e) {
    if (values[e].empty()) continue;
    PointCloud& cloud = *epochs[e];
    for (int c = 0; c < kChangeContextFeatures; ++c) {
      AttributeInfo info{changeContextName(c), ScalarType::Float32, descriptions[c], 1.0, 0.0, std::nullopt};
      float* out = cloud.addAttribute(info).data<float>();
      for (std::size_t i = 0; i < cloud.size(); ++i) out[i] = values[e][i * kChangeContextFeatures + std::size_t(c)];
    }
    computed = true;
  }
  return computed;
}

}  // namespace dc3dcd
