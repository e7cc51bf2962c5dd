// The 10 hand-crafted per-point features of Tran et al. (2018) as the reference computes them
// (reference-method.md §5.1–5.3), stored as PLY/LAS fields f0..f9:
//
//   f0-f2 normal (Nx, Ny, Nz): eigenvector of the smallest eigenvalue of the covariance of N10(p),
//         the 10 nearest neighbours of p in its own cloud (p included), oriented Nz ≥ 0. PDAL's
//         optional MST re-orientation (`refine`) is NOT done: it is a no-op in some PDAL versions,
//         the version used is unknown, and the features are never rotated anyway.
//   f3 linearity (λ1 − λ2)/λ1 = 1 − λ2/λ1      f4 planarity (λ2 − λ3)/λ1
//   f5 omnivariance (λ1 λ2 λ3)^(1/3), raw eigenvalues in m² (not normalised by Σλ)
//         — λ1 ≥ λ2 ≥ λ3 from the sample covariance (n − 1) of N10(p) WITHOUT its first element
//         (the nearest, normally p itself): 9 points, exactly as the reference script does.
//   f6 vertical rank of z_p among the z of N10(p): 1 = lowest … 10 = highest. Ties (arbitrary in
//         the reference's argsort) rank p first among equals: 1 + #{neighbours strictly lower}.
//   f7 elevation range max z − min z over N10(p).
//   f8 normalised height z − DTM(x, y), DTM from SMRF ground of the same cloud (geometry/dtm.h).
//   f9 stability 100 · n3D / max(n2D, 0.1): n3D = points of the OTHER epoch in the ball of radius
//         r around p, n2D = points of the other epoch in the vertical cylinder of radius r.
//
// Defined values where the reference would produce NaN: fewer than 3 points for the normal, or a
// degenerate (all-coincident) neighbourhood → normal (0, 0, 1); fewer than 3 points in the 9-point
// set or λ1 = 0 → f3 = f4 = f5 = 0; n2D = 0 → f9 = 0. Clouds smaller than k use all their points.
//
// The reference runs this on the RAW full-resolution clouds (before the dl0 subsampling, whose
// voxels then average the features): pass the raw epochs here, subsample afterwards.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "geometry/dtm.h"

namespace dc3dcd {

inline constexpr int kHandCraftedFeatures = 10;

// "f0" … "f9" and their descriptions ("normal x", …, "stability").
const char* featureName(int f);
const char* featureDescription(int f);

struct FeatureOptions {
  std::size_t knn = 10;   // |N10|, p included
  float radius = 5.0f;    // stability ball / cylinder radius, m
  DtmOptions dtm;         // raster cell 1 m, SMRF with the reference's parameters
  // A DTM built beforehand (a campaign's, streamed: workflow/streamed_pair.h) serves f8 instead
  // of one built from these points; null: built from them.
  const DtmRaster* givenDtm = nullptr;
  bool keepReach = false;  // fill FeatureSet::reach
};

// Seconds spent per stage (for benchmarks and logs).
struct FeatureTimings {
  double treeBuild = 0, neighbourhood = 0, dtm = 0, stabilityIndex = 0, total = 0;
};

struct FeatureSet {
  std::size_t count = 0;
  std::vector<float> values;  // count × 10, row-major: values[10 * i + f]
  FeatureTimings timings;
  // With FeatureOptions::keepReach: per point, the distance to the farthest of its knn
  // neighbours (a part of the cloud gives its points the whole cloud's f0-f7 where the reach
  // stays inside it).
  std::vector<float> reach;
  float at(std::size_t i, int f) const { return values[kHandCraftedFeatures * i + std::size_t(f)]; }
  const float* row(std::size_t i) const { return values.data() + kHandCraftedFeatures * i; }
};

enum class WhichEpoch { Epoch1, Epoch2 };

// Features of one epoch of the pair, the other epoch serving for the stability f9.
FeatureSet computeHandCraftedFeatures(const EpochPair& pair, WhichEpoch which, const FeatureOptions& options = {},
                                      Progress& progress = noProgress());
// Same on two clouds sharing one origin (throws Error otherwise).
FeatureSet computeHandCraftedFeatures(const PointCloud& cloud, const PointCloud& other,
                                      const FeatureOptions& options = {}, Progress& progress = noProgress());
// Same on raw interleaved float xyz in one shared frame.
FeatureSet computeHandCraftedFeatures(const float* xyz, std::size_t count, const float* otherXyz,
                                      std::size_t otherCount, const FeatureOptions& options = {},
                                      Progress& progress = noProgress());

// f0-f7 (and the reach, with keepReach) of the points `which` of the cloud `xyz` that `features`
// were computed on, again, their k nearest neighbours sought in `wider`: a larger part of the same
// epoch on the same origin, holding each of those points. f8 and f9 stay. How a part of a cloud
// whose neighbourhoods pass its edge at a few points gets the wider cloud's f0-f7 there, without
// its other points computed again.
void recomputeNeighbourhoodFeatures(FeatureSet& features, const float* xyz, const std::vector<std::uint32_t>& which,
                                    const float* wider, std::size_t widerCount, const FeatureOptions& options);

// Writes float32 channels f0..f9 (with descriptions) so the LAS/PLY writers export them as extra
// dimensions. Throws Error when the sizes differ.
void addFeatureChannels(PointCloud& cloud, const FeatureSet& features);
// True when the cloud has all of f0..f9 (e.g. an Urb3DCD "...featuresRad5KNN10.ply" file).
bool hasFeatureChannels(const PointCloud& cloud);
// Reads f0..f9 from a cloud that already has them (any numeric type, physical values); throws
// Error naming `sourceName` and the first missing field.
FeatureSet featuresFromChannels(const PointCloud& cloud, const std::string& sourceName = "the cloud");

// ---- Building blocks (exposed for tests) --------------------------------------------------------

// f0..f7 of point `self` from its kNN list `knn[0..k)` (sorted by distance, first = nearest).
std::array<float, 8> neighbourhoodFeatures(const float* xyz, std::uint32_t self, const std::uint32_t* knn,
                                           std::size_t k);
// f9 from the two counts.
inline float stability(std::size_t inBall, std::size_t inCylinder) {
  return float(100.0 * double(inBall) / std::max(double(inCylinder), 0.1));
}

}  // namespace dc3dcd
