#include "features/hand_crafted.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <cmath>

#include "common/error.h"
#include "common/parallel_chunks.h"
#include "geometry/column_counter.h"
#include "geometry/kd_tree.h"
#include "geometry/local_shape.h"
#include "geometry/spatial_order.h"

namespace dc3dcd {

namespace {

const char* const kNames[kHandCraftedFeatures] = {"f0", "f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8", "f9"};
const char* const kDescriptions[kHandCraftedFeatures] = {
    "normal x",     "normal y",      "normal z",        "linearity",         "planarity",
    "omnivariance", "vertical rank", "elevation range", "normalised height", "stability"};

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

AttributeInfo featureInfo(int f) {
  AttributeInfo info;
  info.name = kNames[f];
  info.type = ScalarType::Float32;
  info.description = kDescriptions[f];
  return info;
}

}  // namespace

const char* featureName(int f) { return kNames[f]; }
const char* featureDescription(int f) { return kDescriptions[f]; }

std::array<float, 8> neighbourhoodFeatures(const float* xyz, std::uint32_t self, const std::uint32_t* knn,
                                           std::size_t k) {
  std::array<float, 8> f{};
  // Normal from all of N10 (PDAL filters.normal, knn 10 with the point itself), Nz >= 0.
  const LocalShape all = analyseNeighbourhood(xyz, knn, k);
  Eigen::Vector3d n = all.valid ? all.normal : Eigen::Vector3d::UnitZ();
  if (n.z() < 0) n = -n;
  f[0] = float(n.x());
  f[1] = float(n.y());
  f[2] = float(n.z());
  // Eigenvalues from N10 minus its first element (9 points), as the reference script.
  if (k > 1) {
    const LocalShape rest = analyseNeighbourhood(xyz, knn + 1, k - 1, /*withNormal=*/false);
    const double l1 = rest.eigenvalues[0], l2 = rest.eigenvalues[1], l3 = rest.eigenvalues[2];
    if (rest.valid && l1 > 0) {
      f[3] = float(1.0 - l2 / l1);
      f[4] = float((l2 - l3) / l1);
      f[5] = float(std::cbrt(l1 * l2 * l3));
    }
  }
  // Vertical rank (1 = lowest; p first among equal heights) and elevation range over N10.
  const float z = xyz[3 * std::size_t(self) + 2];
  float zMin = z, zMax = z;
  int lower = 0;
  for (std::size_t j = 0; j < k; ++j) {
    const float zj = xyz[3 * std::size_t(knn[j]) + 2];
    lower += zj < z;
    zMin = std::min(zMin, zj);
    zMax = std::max(zMax, zj);
  }
  f[6] = float(1 + lower);
  f[7] = zMax - zMin;
  return f;
}

FeatureSet computeHandCraftedFeatures(const float* xyz, std::size_t count, const float* otherXyz,
                                      std::size_t otherCount, const FeatureOptions& o, Progress& progress) {
  if (o.knn < 1 || o.knn > 64) throw Error("hand-crafted features: knn must be in 1..64");
  if (!(o.radius > 0) || !std::isfinite(o.radius)) throw Error("hand-crafted features: radius must be > 0");
  const auto start = std::chrono::steady_clock::now();
  FeatureSet out;
  out.count = count;
  out.values.assign(count * kHandCraftedFeatures, 0.0f);
  if (count == 0) return out;

  // The k-d tree build is serial (nanoflann): overlap it with the DTM and the stability index.
  std::unique_ptr<KdTree> tree;
  std::unique_ptr<ColumnCounter> other;
  std::exception_ptr failure;
#pragma omp parallel sections if (count > 20000)
  {
#pragma omp section
    {
      const auto t0 = std::chrono::steady_clock::now();
      tree = std::make_unique<KdTree>(xyz, count, 3);
      out.timings.treeBuild = seconds(t0);
    }
#pragma omp section
    {
      try {
        auto t0 = std::chrono::steady_clock::now();
        SubProgress dtmProgress(progress, 0.0, 0.2);
        const std::vector<float> h = o.givenDtm ? heightsAboveDtm(*o.givenDtm, xyz, count)
                                                : heightsAboveDtm(buildDtm(xyz, count, o.dtm, dtmProgress), xyz, count);
        for (std::size_t i = 0; i < count; ++i) out.values[kHandCraftedFeatures * i + 8] = h[i];
        out.timings.dtm = seconds(t0);
        t0 = std::chrono::steady_clock::now();
        other = std::make_unique<ColumnCounter>(otherXyz, otherCount, o.radius);
        out.timings.stabilityIndex = seconds(t0);
      } catch (...) {
        failure = std::current_exception();  // exceptions must not leave an OpenMP block
      }
    }
  }
  if (failure) std::rethrow_exception(failure);

  auto t = std::chrono::steady_clock::now();
  // Z-order: consecutive queries touch the same tree leaves and counter cells (cache locality).
  const std::vector<std::uint32_t> order = spatialOrder(xyz, count);
  struct Neighbours {
    std::vector<std::uint32_t> idx;
    std::vector<float> dist;
  };
  if (o.keepReach) out.reach.assign(count, 0.0f);
  SubProgress neighbourhoods(progress, 0.2, 1.0);
  parallelForIndices<Neighbours>(count, 4096, neighbourhoods, "hand-crafted features", order,
                                 [&](std::size_t i, Neighbours& nb) {
    nb.idx.resize(std::size_t(o.knn));
    nb.dist.resize(std::size_t(o.knn));
    const float* p = xyz + 3 * i;
    const std::size_t found = tree->knn(p, o.knn, nb.idx.data(), nb.dist.data());
    if (o.keepReach && found) out.reach[i] = std::sqrt(nb.dist[found - 1]);
    const std::array<float, 8> f = neighbourhoodFeatures(xyz, std::uint32_t(i), nb.idx.data(), found);
    float* row = out.values.data() + kHandCraftedFeatures * i;
    std::copy(f.begin(), f.end(), row);
    const ColumnCounter::Counts n = other->count(p, o.radius);
    row[9] = stability(n.ball, n.cylinder);
  });
  out.timings.neighbourhood = seconds(t);
  out.timings.total = seconds(start);
  progress.report(1.0, "hand-crafted features: done");
  return out;
}

FeatureSet computeHandCraftedFeatures(const PointCloud& cloud, const PointCloud& other, const FeatureOptions& o,
                                      Progress& progress) {
  if (cloud.origin() != other.origin())
    throw Error("hand-crafted features: the two epochs must share one origin (build an EpochPair)");
  return computeHandCraftedFeatures(cloud.positions(), cloud.size(), other.positions(), other.size(), o, progress);
}

FeatureSet computeHandCraftedFeatures(const EpochPair& pair, WhichEpoch which, const FeatureOptions& o,
                                      Progress& progress) {
  const bool first = which == WhichEpoch::Epoch1;
  return computeHandCraftedFeatures(first ? pair.epoch1() : pair.epoch2(), first ? pair.epoch2() : pair.epoch1(), o,
                                    progress);
}

void recomputeNeighbourhoodFeatures(FeatureSet& features, const float* xyz, const std::vector<std::uint32_t>& which,
                                    const float* wider, std::size_t widerCount, const FeatureOptions& o) {
  if (which.empty()) return;
  const KdTree tree(wider, widerCount, 3);
  std::vector<std::uint32_t> idx(std::size_t(o.knn));
  std::vector<float> dist(std::size_t(o.knn));
  for (const std::uint32_t i : which) {
    if (i >= features.count) throw Error("hand-crafted features: a point past the cloud (internal)");
    const float* p = xyz + 3 * std::size_t(i);
    const std::size_t found = tree.knn(p, std::size_t(o.knn), idx.data(), dist.data());
    // The point itself (or one at its place: the same z) comes first: neighbourhoodFeatures
    // reads its own z there.
    if (!found || dist[0] != 0.0f) throw Error("hand-crafted features: the wider cloud lacks a point of the part (internal)");
    const std::array<float, 8> f = neighbourhoodFeatures(wider, idx[0], idx.data(), found);
    std::copy(f.begin(), f.end(), features.values.data() + kHandCraftedFeatures * std::size_t(i));
    if (!features.reach.empty()) features.reach[i] = std::sqrt(dist[found - 1]);
  }
}

void addFeatureChannels(PointCloud& cloud, const FeatureSet& features) {
  if (features.count != cloud.size() || features.values.size() != features.count * kHandCraftedFeatures)
    throw Error("hand-crafted features: " + std::to_string(features.count) + " feature rows for a cloud of " +
                std::to_string(cloud.size()) + " points");
  for (int f = 0; f < kHandCraftedFeatures; ++f) {
    float* v = cloud.addAttribute(featureInfo(f)).data<float>();
    for (std::size_t i = 0; i < features.count; ++i) v[i] = features.values[kHandCraftedFeatures * i + std::size_t(f)];
  }
}

bool hasFeatureChannels(const PointCloud& cloud) {
  for (const char* n : kNames)
    if (!cloud.has(n)) return false;
  return true;
}

FeatureSet featuresFromChannels(const PointCloud& cloud, const std::string& sourceName) {
  FeatureSet out;
  out.count = cloud.size();
  out.values.resize(out.count * kHandCraftedFeatures);
  for (int f = 0; f < kHandCraftedFeatures; ++f) {
    const AttributeChannel* a = cloud.find(kNames[f]);
    if (!a)
      throwFileError(sourceName, std::string("no field '") + kNames[f] +
                                     "' (hand-crafted features f0..f9 expected, e.g. an Urb3DCD "
                                     "...featuresRad5KNN10.ply file)");
    const bool plainFloat = a->type() == ScalarType::Float32 && a->info().scale == 1.0 && a->info().offset == 0.0;
    const float* direct = plainFloat ? a->data<float>() : nullptr;
    for (std::size_t i = 0; i < out.count; ++i)
      out.values[kHandCraftedFeatures * i + std::size_t(f)] = direct ? direct[i] : float(a->value(i));
  }
  return out;
}

}  // namespace dc3dcd
