#include "features/change_context.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "common/error.h"
#include "common/parallel_chunks.h"
#include "features/hand_crafted.h"
#include "geometry/kd_tree.h"
#include "geometry/planar_grid.h"
#include "geometry/spatial_order.h"

namespace dc3dcd {

namespace {

constexpr std::size_t kGrain = 4096;  // rows per piece of parallel work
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

// The searches of an epoch: a planar grid (the other epoch's cylinders, its planimetric nearest
// point, the own top) and a 3-D tree (the other epoch's cloud-to-cloud distance where its
// cylinder misses the nearest point, and its own stability ball). Built once per epoch, they
// serve both epochs' context.
struct EpochTrees {
  explicit EpochTrees(const PointCloud& cloud) : cloud_(&cloud) {
    // nanoflann builds a tree on one thread: the grid's counting sort beside it.
    std::exception_ptr failed[2];
#pragma omp parallel sections if (cloud.size() > 20000)
    {
#pragma omp section
      try {
        planar = std::make_unique<PlanarGrid>(cloud.positions(), cloud.size());
      } catch (...) {
        failed[0] = std::current_exception();  // exceptions must not leave an OpenMP block
      }
#pragma omp section
      try {
        spatial = std::make_unique<KdTree>(cloud, 3);
      } catch (...) {
        failed[1] = std::current_exception();
      }
    }
    for (const std::exception_ptr& f : failed)
      if (f) std::rethrow_exception(f);
  }
  // The vertical cylinders of a few metres go to a planar grid: a handful of cells per query
  // against a 2-D tree's descent, the same points and distances (PlanarGrid::radius); 35 → 18
  // CPU s in the 1 km² pair's cells (perf), and less again with the own top's topWithin.
  std::unique_ptr<PlanarGrid> planar;
  std::unique_ptr<KdTree> spatial;

  // The planar-nearest point by (distance, index) at any distance: the grid's cells a few out, a
  // 2-D tree beyond (built on first need: an epoch reaching past the other, or a grid too loaded).
  std::uint32_t nearestInPlan(const float* q, float* sq) const {
    if (!planar->usesTrees()) {
      const std::uint32_t j = planar->nearestInPlanByIndex(q, 8 * planar->cellSize(), sq);
      if (j != kNoNeighbour) return j;
    }
    std::call_once(farBuilt_, [&] { far_ = std::make_unique<KdTree>(*cloud_, 2); });
    std::uint32_t j = kNoNeighbour;
    far_->knnByIndex(q, 1, &j, sq);
    return j;
  }

 private:
  const PointCloud* cloud_;
  mutable std::once_flag farBuilt_;
  mutable std::unique_ptr<KdTree> far_;
};

// The context of `self`'s points (self's 3-D tree given, and its planar one for c4') against
// `other` (its trees given).
std::vector<float> contextOf(const PointCloud& self, const KdTree& selfSpatial, const PlanarGrid* selfPlanar,
                             const PointCloud& other, const EpochTrees& otherTrees, const ChangeContextOptions& options,
                             const std::string& selfName, const std::string& otherName, Progress& progress) {
  const float radius = options.radius, ownTop = options.ownTopRadius;
  if (ownTop > 0 && !selfPlanar) throw Error("change context: no planar tree for the own epoch's top (internal)");
  if (other.size() == 0 || self.size() == 0) throw Error("change context features: an epoch is empty");
  const std::vector<float> otherHeight = featureColumn(other, kHeightFeature, otherName),
                           stability = featureColumn(self, kStabilityFeature, selfName);
  const std::size_t n = self.size(), c = kChangeContextFeatures;
  const float *pOther = other.positions(), *pSelf = self.positions();
  const float r2 = radius * radius;  // KdTree::radius's own bound: the cylinder holds every point with d² <= r2
  std::vector<float> out(n * c, 0.0f);
  // Every value is independent of the searches' visiting order, so that a streamed window (a
  // subset in the same index order) gives the whole pair's bits: max and min over the whole
  // cylinder, a distance, the nearest point by (distance, index), and a sum in index order. The
  // cylinder's squared planar distances are a 2-D tree's own (the grid computes them alike), so
  // the nearest planar point and the nearest 3-D one read off it are the ones the trees' own
  // queries would find, to the bit.
  struct Scratch {
    std::vector<std::uint32_t> near;
    std::vector<float> nearD2;
  };
  // Rows are independent: any thread, in Z-order so that consecutive queries share tree leaves.
  parallelForIndices<Scratch>(n, kGrain, progress, "change context", spatialOrder(pSelf, n), [&](std::size_t i, Scratch& scratch) {
    std::vector<std::uint32_t>& near = scratch.near;
    const float* q = pSelf + 3 * i;
    float* o = out.data() + i * c;
    otherTrees.planar->radius(q, radius, near, &scratch.nearD2);
    float top = -std::numeric_limits<float>::infinity(), bottom = std::numeric_limits<float>::infinity();
    float nearest3d = std::numeric_limits<float>::infinity(), planarBest = std::numeric_limits<float>::infinity();
    std::uint32_t planarNearest = kNoNeighbour;
    for (std::size_t k = 0; k < near.size(); ++k) {
      const std::uint32_t j = near[k];
      const float z = pOther[3 * std::size_t(j) + 2], d2 = scratch.nearD2[k];
      top = std::max(top, z), bottom = std::min(bottom, z);
      const float dz = q[2] - z;
      nearest3d = std::min(nearest3d, d2 + dz * dz);  // nanoflann's metric: (dx² + dy²) + dz²
      if (d2 < planarBest || (d2 == planarBest && j < planarNearest)) planarBest = d2, planarNearest = j;
    }
    if (!near.empty()) o[0] = top - q[2], o[1] = q[2] - bottom;
    // A point within r in 3-D lies in the cylinder; beyond r the nearest may lie outside it.
    if (!(nearest3d <= r2)) otherTrees.spatial->nearest(q, &nearest3d);
    o[2] = std::sqrt(nearest3d);
    if (planarNearest == kNoNeighbour) planarNearest = otherTrees.nearestInPlan(q, &planarBest);
    o[3] = otherHeight[planarNearest];
    if (ownTop > 0) {
      o[4] = selfPlanar->topWithin(q, ownTop, q[2]) - q[2];  // p itself among them: 0 where nothing is above it
      return;
    }
    selfSpatial.radius(q, radius, near);  // p itself among them
    std::sort(near.begin(), near.end());
    double sum = 0;
    for (std::uint32_t k : near) sum += stability[k];
    o[4] = near.empty() ? stability[i] : float(sum / double(near.size()));
  });
  return out;
}

}  // namespace

std::vector<float> changeContextFeatures(const EpochPair& pair, const ChangeContextOptions& options, Progress& progress) {
  return changeContextFeatures(pair.epoch2(), pair.epoch1(), options, pair.name2(), pair.name1(), progress);
}

std::vector<float> changeContextFeatures(const PointCloud& self, const PointCloud& other, const ChangeContextOptions& options,
                                         const std::string& selfName, const std::string& otherName, Progress& progress) {
  const EpochTrees otherTrees(other);
  const KdTree selfSpatial(self, 3);  // one epoch's context (the forest's): three trees, not four
  std::optional<PlanarGrid> selfPlanar;
  if (options.ownTopRadius > 0) selfPlanar.emplace(self.positions(), self.size());
  return contextOf(self, selfSpatial, selfPlanar ? &*selfPlanar : nullptr, other, otherTrees, options, selfName,
                   otherName, progress);
}

namespace {

// The channels' names; c4 has two, the mean stability's and the own epoch's top's (c4').
constexpr const char* kContextNames[kChangeContextFeatures] = {"ctx_above", "ctx_below", "ctx_c2c", "ctx_height",
                                                                "ctx_stability"};
constexpr const char* kOwnTopName = "ctx_own_top";

}  // namespace

const char* changeContextName(int c, const ChangeContextOptions& options) {
  return c == 4 && options.ownTopRadius > 0 ? kOwnTopName : kContextNames[c];
}

namespace {

// What each channel measures with these options, radii included: a cloud's channels of other
// options are not this context.
std::string changeContextDescription(int c, const ChangeContextOptions& o) {
  const auto within = [](float r) {
    char s[32];
    std::snprintf(s, sizeof s, " within %g m", double(r));
    return std::string(s);
  };
  switch (c) {
    case 0: return "other epoch's top above" + within(o.radius) + ", m";
    case 1: return "other epoch's bottom below" + within(o.radius) + ", m";
    case 2: return "cloud-to-cloud distance, m";
    case 3: return "other epoch's height there, m";
    default: return o.ownTopRadius > 0 ? "own epoch's top above" + within(o.ownTopRadius) + ", m"
                                       : "mean stability" + within(o.radius);
  }
}

}  // namespace

void removeChangeContextChannels(PointCloud& cloud) {
  for (const char* name : kContextNames) cloud.removeAttribute(name);
  cloud.removeAttribute(kOwnTopName);
}

bool hasChangeContextChannels(const PointCloud& cloud, const ChangeContextOptions& options) {
  for (int c = 0; c < kChangeContextFeatures; ++c) {
    const AttributeChannel* channel = cloud.find(changeContextName(c, options));
    if (!channel || channel->info().description != changeContextDescription(c, options)) return false;
  }
  return true;
}

bool ensureChangeContextChannels(EpochPair& pair, const ChangeContextOptions& options, Progress& progress) {
  return ensureChangeContextChannels(pair.epoch1(), pair.epoch2(), options, pair.name1(), pair.name2(), progress);
}

bool ensureChangeContextChannels(PointCloud& epoch1, PointCloud& epoch2, const ChangeContextOptions& options,
                                 const std::string& name1, const std::string& name2, Progress& progress) {
  PointCloud* epochs[2] = {&epoch1, &epoch2};
  const std::string* names[2] = {&name1, &name2};
  const bool needed[2] = {!hasChangeContextChannels(epoch1, options), !hasChangeContextChannels(epoch2, options)};
  if (!needed[0] && !needed[1]) return false;
  const EpochTrees trees[2] = {EpochTrees(epoch1), EpochTrees(epoch2)};
  std::vector<float> values[2];
  for (int e = 0; e < 2; ++e) {
    if (!needed[e]) continue;
    SubProgress step(progress, 0.5 * e, 0.5 * (e + 1));
    values[e] = contextOf(*epochs[e], *trees[e].spatial, trees[e].planar.get(), *epochs[1 - e], trees[1 - e], options,
                          *names[e], *names[1 - e], step);
  }
  bool computed = false;
  for (int e = 0; e < 2; ++e) {
    if (values[e].empty()) continue;
    PointCloud& cloud = *epochs[e];
    removeChangeContextChannels(cloud);  // of other options, if any
    for (int c = 0; c < kChangeContextFeatures; ++c) {
      AttributeInfo info{changeContextName(c, options), ScalarType::Float32, changeContextDescription(c, options), 1.0, 0.0,
                         std::nullopt};
      float* out = cloud.addAttribute(info).data<float>();
      for (std::size_t i = 0; i < cloud.size(); ++i) out[i] = values[e][i * kChangeContextFeatures + std::size_t(c)];
    }
    computed = true;
  }
  return computed;
}

}  // namespace dc3dcd
