// M3C2 — Multiscale Model to Model Cloud Comparison (Lague, Brodu & Leroux 2013), at core points:
//   1. normal N at each core point from the PCA of the epoch-1 points (or epoch 2, or both) within
//      `normalRadius`, oriented (default towards +z);
//   2. a cylinder of radius `cylinderRadius` and half-length `cylinderHalfLength` along N, centred
//      on the core point; per epoch, the points inside it are projected on the axis: mean (or
//      median) position i, spread σ (population standard deviation, or interquartile range in
//      median mode, both as CloudCompare's qM3C2), count n;
//   3. distance d = i2 − i1 along N; level of detection at 95 %
//      LoD = 1.96 · (sqrt(σ1²/n1 + σ2²/n2) + registrationError)   (Lague 2013 eq. 1, qM3C2);
//      significant change = |d| > LoD.
//
// ALL LENGTHS ARE RADII (and a half-length). CloudCompare's dialog asks for DIAMETERS: its
// "normal scale" D is 2 × normalRadius and its "projection scale" (cylinder diameter) d is
// 2 × cylinderRadius; its "max depth" already is the half-length. Mixing the two conventions made
// py4dgeo and CloudCompare disagree (py4dgeo#128).
//
// "No data" is NaN, and only there: the distance is NaN where a cylinder holds no point of one
// epoch (counted in emptyCylinderCount) or where no normal could be estimated (fewer than 3
// non-collinear points within normalRadius; counted in noNormalCount); the LoD is NaN, and the
// point not significant, where n1 or n2 < minPointsForLoD (counted in noLoDCount); std1/std2 are
// NaN where that epoch's cylinder is empty.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"

namespace dc3dcd {

namespace attr {
inline constexpr const char* M3C2Distance = "m3c2_distance";
inline constexpr const char* M3C2Lod = "m3c2_lod";
inline constexpr const char* M3C2Significant = "m3c2_significant";
inline constexpr const char* M3C2N1 = "m3c2_n1";
inline constexpr const char* M3C2N2 = "m3c2_n2";
inline constexpr const char* M3C2Std1 = "m3c2_std1";
inline constexpr const char* M3C2Std2 = "m3c2_std2";
inline constexpr const char* M3C2Nx = "m3c2_nx";
inline constexpr const char* M3C2Ny = "m3c2_ny";
inline constexpr const char* M3C2Nz = "m3c2_nz";
}  // namespace attr

// Which points the normal is estimated from. Default Epoch1, as CloudCompare ("use cloud #1").
enum class M3C2NormalSource { Epoch1, Epoch2, Both };

enum class M3C2Orientation {
  PlusZ,        // flip N so that N·z >= 0 (default; CloudCompare's "preferred orientation +Z").
                // A perfectly vertical normal (walls) keeps the sign the eigen-solver gave:
                // use TowardsDirection / TowardsPoint where walls matter.
  TowardsDirection,  // N·orientationTarget >= 0 (target = a direction)
  TowardsPoint,      // N·(orientationTarget − core) >= 0 (target = an absolute point, e.g. sensor)
  Vertical,          // N = +z everywhere, no PCA (vertical M3C2 ≈ DEM of difference on points)
};

enum class M3C2Statistic { Mean, Median };

// Which definition to follow where M3C2 implementations differ (`distance m3c2 --convention`).
// Pdal reproduces PDAL's filters.m3c2 (PDAL/PDAL filters/M3C2Filter.cpp, read at commit 035edaa,
// 2025: normals from pdal/private/NormalUtils.hpp and MathUtils.cpp, neighbours from PointGrid):
//   - the normal: the epoch-1 points STRICTLY within normalRadius of the core (d² < r²), their
//     covariance (centred, each centred coordinate rounded to float, / (n − 1)), the eigenvector
//     of the smallest eigenvalue (Eigen's iterative SelfAdjointEigenSolver), flipped when its z
//     is negative ("up", the default orientation). Fewer than 3 points, or an all-zero
//     covariance (isZero: every entry <= 1e-12), give the ZERO vector, and PDAL goes on with it:
//     the cylinder test then keeps every point within cylinderRadius of the core (a sphere) and
//     projects each to 0, so the distance is 0 and the spread 0 (counted in
//     degenerateNormalCount, with the normal channel 0 0 0);
//   - the cylinder: the point's squared distance to the axis, computed as |d − (d·n) n|², at
//     most r², and |d·n| at most the half-length (both boundaries inclusive);
//   - the statistics: mean, and the one-pass population variance sum(t²)/n − mean² (a negative
//     rounding residue gives a NaN deviation and LoD, and no significance, as in PDAL);
//     LoD = 1.96 · (sqrt(var1/n1 + var2/n2) + reg_error), significant when |d| > LoD;
//   - min_points (minPointsForLoD, 1 by default) gates the whole result: with n1 or n2 below
//     it PDAL writes nothing for the core. That is "no data" here (distance NaN);
//   - its core points are a subset of the reference (epoch 1), ours of epoch 2 (the CLI follows);
//   - its dimension names: m3c2_uncertainty, m3c2_std_dev1/2, m3c2_count1/2 (no normals).
// Not reproduced: where PDAL writes nothing it leaves 0 in every field; here the distance, the
// LoD and the spreads are NaN (the counts are the same, 0 where a cylinder is empty). And when a
// core sits exactly on an epoch's first point, PDAL drops the first candidate of its grid search
// (meant to skip the core itself, it drops whichever point its 2-D grid lists first): that one
// point of at most one core per epoch is kept here.
enum class M3C2Convention { Dc3dcd, Pdal };

struct M3C2Options {
  double normalRadius = 0;        // RADIUS (m) of the normal sphere = CloudCompare's D / 2. > 0.
  double cylinderRadius = 0;      // RADIUS (m) of the projection cylinder = CloudCompare's d / 2.
  double cylinderHalfLength = 0;  // HALF-length (m) along N each side (CloudCompare "max depth").
  M3C2NormalSource normalSource = M3C2NormalSource::Epoch1;
  M3C2Orientation orientation = M3C2Orientation::PlusZ;
  Eigen::Vector3d orientationTarget = Eigen::Vector3d::UnitZ();  // direction, or absolute point
  M3C2Statistic statistic = M3C2Statistic::Mean;
  double registrationError = 0;   // m, added inside the 1.96 factor (Lague 2013 eq. 1)
  std::size_t minPointsForLoD = 3;  // qM3C2's "min points for statistics" default; PDAL's min_points
  M3C2Convention convention = M3C2Convention::Dc3dcd;  // set by applyM3C2Convention
};


// Sets the convention and the options it fixes (PDAL: minPointsForLoD = 1, its min_points
// default) and refuses the ones it has no equivalent for (PDAL: normals only from epoch 1, +z
// orientation, mean): UsageError.
void applyM3C2Convention(M3C2Options& options, M3C2Convention convention);

// One entry per core point.
struct M3C2Result {
  std::vector<float> distance;              // i2 − i1 along the normal (m); NaN = no data
  std::vector<float> lod;                   // LoD95 (m); NaN = no data
  std::vector<std::uint8_t> significant;    // 1 where |distance| > lod
  std::vector<std::uint32_t> n1, n2;        // points in each epoch's cylinder
  std::vector<float> std1, std2;            // spread along the normal (std dev or IQR), m
  std::vector<float> normal;                // interleaved nx ny nz (NaN where no normal)
  std::size_t emptyCylinderCount = 0;       // distance NaN: a cylinder without points
  std::size_t noNormalCount = 0;            // distance NaN: no normal
  std::size_t noLoDCount = 0;               // distance finite but LoD NaN (n < minPointsForLoD);
                                            // Pdal: both cylinders hold points but fewer than
                                            // min_points (no data: distance NaN too)
  std::size_t degenerateNormalCount = 0;    // Pdal only: PDAL's zero normal (see M3C2Convention)
  std::size_t significantCount = 0;
  std::size_t size() const { return distance.size(); }
};

// Core points given as a cloud (any origin: rebased onto the pair's in double precision).
M3C2Result computeM3C2(const EpochPair& pair, const PointCloud& corePoints,
                       const M3C2Options& options, Progress& progress = noProgress());
// Core points given as indices into epoch 2.
M3C2Result computeM3C2(const EpochPair& pair, const std::vector<std::uint32_t>& epoch2Indices,
                       const M3C2Options& options, Progress& progress = noProgress());
// Core points as interleaved float xyz in the pair's frame (offsets from pair.origin()).
M3C2Result computeM3C2(const EpochPair& pair, const float* coreXyz, std::size_t coreCount,
                       const M3C2Options& options, Progress& progress = noProgress());

// Core points = the grid subsampling of epoch 2 at `spacing` metres (geometry/grid_subsampling.h:
// voxel barycentres), e.g. spacing = cylinderRadius for one cylinder per patch.
PointCloud m3c2CorePointsBySubsampling(const EpochPair& pair, double spacing);

// Adds the m3c2_* channels to `cloud` (one point per core point: the core points cloud, or a
// copy of epoch 2 when every epoch-2 point was a core point). Throws Error on a size mismatch.
// With M3C2Convention::Pdal, PDAL's dimension names (m3c2_distance, m3c2_uncertainty,
// m3c2_significant, m3c2_std_dev1, m3c2_std_dev2, m3c2_count1, m3c2_count2).
void addM3C2Channels(PointCloud& cloud, const M3C2Result& result,
                     M3C2Convention convention = M3C2Convention::Dc3dcd);

// Validates options; throws UsageError naming the option and the convention (radii).
void checkM3C2Options(const M3C2Options& options);

}  // namespace dc3dcd
