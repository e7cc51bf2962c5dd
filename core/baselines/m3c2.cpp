#include "baselines/m3c2.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "common/parallel_chunks.h"
#include "geometry/spatial_order.h"
#include "common/error.h"
#include "geometry/grid_subsampling.h"
#include "geometry/kd_tree.h"
#include "geometry/local_shape.h"

namespace dc3dcd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

struct Scratch {
  std::vector<std::uint32_t> index;
  std::vector<double> axial;
  std::vector<Eigen::Vector3d> points;
};

// The cylinder is covered by `segments` consecutive slices along its axis, each queried with its
// own bounding sphere (radius sqrt(r² + s²), s = the slice's half-length <= r) rather than one
// sphere of radius sqrt(r² + h²): on airborne (2.5-D) data a long cylinder crosses the surface in
// one slice, so the small spheres visit far fewer points. Each point is kept by the one slice its
// axial coordinate falls in, so no point is counted twice.
int sliceCount(double radius, double halfLength) {
  return int(std::clamp(std::ceil(halfLength / radius), 1.0, 64.0));
}

// Axial coordinates (along `axis`, from `centre`) of the points of `tree` inside the cylinder.
// `pdalRadial`: the squared distance to the axis as PDAL computes it (Eigen's ParametrizedLine,
// |d − t·axis|²), which also holds for its zero axis (a sphere of `radius`, every t = 0).
void axialPositionsInCylinder(const KdTree& tree, const Eigen::Vector3d& centre,
                              const Eigen::Vector3d& axis, double radius, double halfLength,
                              bool pdalRadial, Scratch& scratch) {
  scratch.axial.clear();
  const int slices = sliceCount(radius, halfLength);
  const double sliceHalf = halfLength / slices;
  // A relative margin so that float rounding of the query never loses a point on the boundary.
  const float searchRadius = float(std::sqrt(radius * radius + sliceHalf * sliceHalf) * (1 + 1e-5));
  const double r2 = radius * radius;
  const float* xyz = tree.points();
  for (int j = 0; j < slices; ++j) {
    const double lo = -halfLength + 2 * sliceHalf * j;
    const double hi = j + 1 == slices ? halfLength : lo + 2 * sliceHalf;
    const Eigen::Vector3f q = (centre + (lo + sliceHalf) * axis).cast<float>();
    tree.radius(q.data(), searchRadius, scratch.index);
    for (std::uint32_t i : scratch.index) {
      const float* p = xyz + 3 * std::size_t(i);
      const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - centre;
      const double t = d.dot(axis);
      const bool inSlice = t >= lo && (t < hi || (j + 1 == slices && t <= hi));
      const double radial2 = pdalRadial ? (d - t * axis).squaredNorm() : d.squaredNorm() - t * t;
      if (inSlice && radial2 <= r2) scratch.axial.push_back(t);
    }
  }
}

// Median of the sorted values v[begin, begin + count) (mean of the two middle ones when even).
double sortedMedian(const std::vector<double>& v, std::size_t begin, std::size_t count) {
  const std::size_t mid = begin + count / 2;
  return count % 2 ? v[mid] : 0.5 * (v[mid - 1] + v[mid]);
}

struct CylinderStatistics {
  std::uint32_t count = 0;
  double centre = kNaN;    // mean or median axial position
  double spread = kNaN;    // population std dev, or interquartile range
  double variance = kNaN;  // Pdal only: its one-pass variance, from which its LoD is taken
};

CylinderStatistics statistics(std::vector<double>& axial, M3C2Statistic statistic) {
  CylinderStatistics s;
  s.count = std::uint32_t(axial.size());
  const std::size_t n = axial.size();
  if (n == 0) return s;
  if (statistic == M3C2Statistic::Median) {
    std::sort(axial.begin(), axial.end());
    s.centre = sortedMedian(axial, 0, n);
    // Quartiles as medians of the lower and upper halves (the median itself in both when n is
    // odd): MathWorld's definition, used by Brodu's original M3C2 code and by qM3C2.
    const std::size_t half = (n + 1) / 2;
    s.spread = n == 1 ? 0.0 : sortedMedian(axial, n / 2, half) - sortedMedian(axial, 0, half);
    return s;
  }
  double sum = 0;
  for (double t : axial) sum += t;
  s.centre = sum / double(n);
  double ss = 0;
  for (double t : axial) ss += (t - s.centre) * (t - s.centre);
  // Population (1/n) deviation, as qM3C2: its LoD is what users compare ours with.
  s.spread = std::sqrt(ss / double(n));
  return s;
}

// PDAL's mean and one-pass population variance (M3C2Filter::calcStats), summed in our order.
CylinderStatistics pdalStatistics(const std::vector<double>& axial) {
  CylinderStatistics s;
  s.count = std::uint32_t(axial.size());
  if (axial.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double t : axial) {
    sum += t;
    sum2 += t * t;
  }
  const double n = double(axial.size());
  s.centre = sum / n;
  s.variance = sum2 / n - s.centre * s.centre;
  s.spread = std::sqrt(s.variance);  // NaN for a negative residue, as PDAL's
  return s;
}

// PDAL's normal at `core` (M3C2Convention): the zero vector where PDAL's is.
Eigen::Vector3d pdalNormal(const KdTree& tree, const Eigen::Vector3d& core, double radius, Scratch& s) {
  const Eigen::Vector3f q = core.cast<float>();
  // A margin for the float query; the strict test in double decides (PointGrid::findNeighbors3d).
  tree.radius(q.data(), float(radius * (1 + 1e-5)), s.index);
  const float* xyz = tree.points();
  s.points.clear();
  for (std::uint32_t i : s.index) {
    const float* p = xyz + 3 * std::size_t(i);
    const Eigen::Vector3d v(p[0], p[1], p[2]);
    if ((core - v).squaredNorm() < radius * radius) s.points.push_back(v);
  }
  if (s.points.size() < 3) return Eigen::Vector3d::Zero();
  // computeCentroid's running mean, computeCovariance's float-rounded centred coordinates.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double k = 0;
  for (const Eigen::Vector3d& v : s.points) centroid += (v - centroid) / ++k;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& v : s.points) {
    const Eigen::Vector3d d = (v - centroid).cast<float>().cast<double>();
    cov.noalias() += d * d.transpose();
  }
  cov /= double(s.points.size() - 1);
  if (cov.isZero()) return Eigen::Vector3d::Zero();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (normal.z() < 0) normal = -normal;  // orientation "up"
  return normal;
}

// Oriented unit normal at `core`, or false when the neighbourhood gives none.
bool coreNormal(const KdTree* normalTree, const Eigen::Vector3d& core, const Eigen::Vector3d& originOffset,
                const M3C2Options& o, Scratch& scratch, Eigen::Vector3d& normal) {
  if (o.orientation == M3C2Orientation::Vertical) {
    normal = Eigen::Vector3d::UnitZ();
    return true;
  }
  const Eigen::Vector3f q = core.cast<float>();
  normalTree->radius(q.data(), float(o.normalRadius), scratch.index);
  const LocalShape shape =
      analyseNeighbourhood(normalTree->points(), scratch.index.data(), scratch.index.size());
  // Collinear points (a single scan line, a wire) leave the normal undetermined.
  if (!shape.valid || !(shape.eigenvalues[1] > 0)) return false;
  normal = shape.normal;
  Eigen::Vector3d towards = Eigen::Vector3d::UnitZ();
  if (o.orientation == M3C2Orientation::TowardsDirection) towards = o.orientationTarget;
  if (o.orientation == M3C2Orientation::TowardsPoint)
    towards = o.orientationTarget - (originOffset + core);
  if (normal.dot(towards) < 0) normal = -normal;
  return true;
}

// The options a convention has no equivalent for.
void checkConventionOptions(const M3C2Options& o) {
  if (o.convention != M3C2Convention::Pdal) return;
  auto refuse = [](const std::string& what) {
    throw UsageError("M3C2 --convention pdal: PDAL's filters.m3c2 has no " + what);
  };
  if (o.normalSource != M3C2NormalSource::Epoch1) refuse("normals from epoch 2 (only the reference)");
  if (o.statistic != M3C2Statistic::Mean) refuse("median mode (the mean only)");
  if (o.orientation != M3C2Orientation::PlusZ) refuse("orientation but \"up\" (+z)");
}

}  // namespace

void checkM3C2Options(const M3C2Options& o) {
  checkConventionOptions(o);
  auto positive = [](double v, const char* name, const char* what) {
    if (!(v > 0) || !std::isfinite(v))
      throw UsageError(std::string("M3C2: ") + name + " must be a positive " + what + " in metres (got " +
                       std::to_string(v) + "); note CloudCompare's dialog asks for diameters");
  };
  if (o.orientation != M3C2Orientation::Vertical) positive(o.normalRadius, "normal radius", "radius");
  positive(o.cylinderRadius, "cylinder radius", "radius");
  positive(o.cylinderHalfLength, "cylinder half-length", "half-length");
  if (!(o.registrationError >= 0) || !std::isfinite(o.registrationError))
    throw UsageError("M3C2: registration error must be >= 0 m (got " +
                     std::to_string(o.registrationError) + ")");
  if (o.minPointsForLoD < 1) throw UsageError("M3C2: min points for the LoD must be >= 1");
  if (o.orientation == M3C2Orientation::TowardsDirection && !(o.orientationTarget.norm() > 0))
    throw UsageError("M3C2: the orientation direction must not be zero");
}

M3C2Result computeM3C2(const EpochPair& pair, const float* coreXyz, std::size_t coreCount,
                       const M3C2Options& o, Progress& progress) {
  checkM3C2Options(o);
  progress.report(0.0, "M3C2: k-d trees");
  const PointCloud& e1 = pair.epoch1();
  const PointCloud& e2 = pair.epoch2();
  // Trees over Z-ordered copies (spatial_order.h; PerAxis, the order their ties were pinned on):
  // only positions are read from them here.
  const SortedKdTree sorted1(e1.positions(), e1.size(), MortonGrid::PerAxis),
      sorted2(e2.positions(), e2.size(), MortonGrid::PerAxis);
  const KdTree& tree1 = sorted1.tree();
  const KdTree& tree2 = sorted2.tree();
  std::unique_ptr<SortedKdTree> sortedBoth;
  const KdTree* normalTree = &tree1;
  if (o.normalSource == M3C2NormalSource::Epoch2) normalTree = &tree2;
  if (o.normalSource == M3C2NormalSource::Both && o.orientation != M3C2Orientation::Vertical) {
    std::vector<float> both = e1.positionVector();
    both.insert(both.end(), e2.positionVector().begin(), e2.positionVector().end());
    sortedBoth = std::make_unique<SortedKdTree>(both.data(), both.size() / 3, MortonGrid::PerAxis);
    normalTree = &sortedBoth->tree();
  }
  progress.checkCancel();

  M3C2Result r;
  r.distance.assign(coreCount, kNaNf);
  r.lod.assign(coreCount, kNaNf);
  r.significant.assign(coreCount, 0);
  r.n1.assign(coreCount, 0);
  r.n2.assign(coreCount, 0);
  r.std1.assign(coreCount, kNaNf);
  r.std2.assign(coreCount, kNaNf);
  r.normal.assign(3 * coreCount, kNaNf);
  enum Outcome : std::uint8_t { Ok, NoNormal, EmptyCylinder, NoLoD };
  std::vector<std::uint8_t> outcome(coreCount, Ok), degenerate(coreCount, 0);
  const bool pdal = o.convention == M3C2Convention::Pdal;
  const Eigen::Vector3d origin = pair.origin();

  SubProgress cores(progress, 0.15, 1.0);
  const std::vector<std::uint32_t> order = spatialOrder(coreXyz, coreCount, MortonGrid::PerAxis);
  parallelForIndices<Scratch>(coreCount, 64, cores, "M3C2 core points", order, [&](std::size_t i, Scratch& s) {
    const Eigen::Vector3d core(coreXyz[3 * i], coreXyz[3 * i + 1], coreXyz[3 * i + 2]);
    Eigen::Vector3d n;
    if (pdal) {
      n = pdalNormal(*normalTree, core, o.normalRadius, s);
      degenerate[i] = n.isZero(0);
    } else if (!coreNormal(normalTree, core, origin, o, s, n)) {
      outcome[i] = NoNormal;
      return;
    }
    for (int k = 0; k < 3; ++k) r.normal[3 * i + k] = float(n[k]);
    axialPositionsInCylinder(tree1, core, n, o.cylinderRadius, o.cylinderHalfLength, pdal, s);
    const CylinderStatistics s1 = pdal ? pdalStatistics(s.axial) : statistics(s.axial, o.statistic);
    axialPositionsInCylinder(tree2, core, n, o.cylinderRadius, o.cylinderHalfLength, pdal, s);
    const CylinderStatistics s2 = pdal ? pdalStatistics(s.axial) : statistics(s.axial, o.statistic);
    r.n1[i] = s1.count;
    r.n2[i] = s2.count;
    r.std1[i] = float(s1.spread);
    r.std2[i] = float(s2.spread);
    if (s1.count == 0 || s2.count == 0) {
      outcome[i] = EmptyCylinder;
      return;
    }
    const bool fewPoints = s1.count < o.minPointsForLoD || s2.count < o.minPointsForLoD;
    if (pdal && fewPoints) {  // PDAL's min_points: no result at all
      outcome[i] = NoLoD;
      return;
    }
    const double d = s2.centre - s1.centre;
    r.distance[i] = float(d);
    if (fewPoints) {
      outcome[i] = NoLoD;
      return;
    }
    const double lodVariance = pdal ? s1.variance / s1.count + s2.variance / s2.count
                                    : s1.spread * s1.spread / s1.count + s2.spread * s2.spread / s2.count;
    const double lod = 1.96 * (std::sqrt(lodVariance) + o.registrationError);
    r.lod[i] = float(lod);
    r.significant[i] = std::fabs(d) > lod ? 1 : 0;
  });
  for (std::size_t i = 0; i < coreCount; ++i) {
    r.noNormalCount += outcome[i] == NoNormal;
    r.emptyCylinderCount += outcome[i] == EmptyCylinder;
    r.noLoDCount += outcome[i] == NoLoD;
    r.degenerateNormalCount += degenerate[i];
    r.significantCount += r.significant[i];
  }
  return r;
}

M3C2Result computeM3C2(const EpochPair& pair, const PointCloud& corePoints, const M3C2Options& o,
                       Progress& progress) {
  if (corePoints.origin() == pair.origin())
    return computeM3C2(pair, corePoints.positions(), corePoints.size(), o, progress);
  std::vector<float> xyz(3 * corePoints.size());
  for (std::size_t i = 0; i < corePoints.size(); ++i) {
    const Eigen::Vector3f p = (corePoints.position(i) - pair.origin()).cast<float>();
    std::copy(p.data(), p.data() + 3, xyz.data() + 3 * i);
  }
  return computeM3C2(pair, xyz.data(), corePoints.size(), o, progress);
}

M3C2Result computeM3C2(const EpochPair& pair, const std::vector<std::uint32_t>& epoch2Indices,
                       const M3C2Options& o, Progress& progress) {
  const PointCloud& e2 = pair.epoch2();
  std::vector<float> xyz(3 * epoch2Indices.size());
  for (std::size_t k = 0; k < epoch2Indices.size(); ++k) {
    const std::uint32_t i = epoch2Indices[k];
    if (i >= e2.size())
      throw Error("M3C2 core point " + std::to_string(k) + ": index " + std::to_string(i) +
                  " is past the end of " + pair.name2() + " (" + std::to_string(e2.size()) + " points)");
    std::copy(e2.positions() + 3 * std::size_t(i), e2.positions() + 3 * std::size_t(i) + 3, xyz.data() + 3 * k);
  }
  return computeM3C2(pair, xyz.data(), epoch2Indices.size(), o, progress);
}

PointCloud m3c2CorePointsBySubsampling(const EpochPair& pair, double spacing) {
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw UsageError("M3C2 core points: the subsampling spacing must be > 0 m (got " +
                     std::to_string(spacing) + ")");
  return gridSubsample(pair.epoch2(), spacing).cloud;
}

void applyM3C2Convention(M3C2Options& o, M3C2Convention convention) {
  o.convention = convention;
  if (convention == M3C2Convention::Dc3dcd) return;
  o.minPointsForLoD = 1;  // its min_points default
  checkConventionOptions(o);
}

void addM3C2Channels(PointCloud& cloud, const M3C2Result& r, M3C2Convention convention) {
  if (cloud.size() != r.size())
    throw Error("M3C2 channels: the cloud has " + std::to_string(cloud.size()) + " points but there are " +
                std::to_string(r.size()) + " core points");
  if (convention == M3C2Convention::Pdal) {
    cloud.add("m3c2_distance", r.distance, "M3C2 distance (m), NaN: no data");
    cloud.add("m3c2_uncertainty", r.lod, "M3C2 LoD95 (m), NaN: no data");
    cloud.add("m3c2_significant", r.significant, "M3C2 |distance| > LoD95");
    cloud.add("m3c2_std_dev1", r.std1, "M3C2 epoch-1 standard deviation (m)");
    cloud.add("m3c2_std_dev2", r.std2, "M3C2 epoch-2 standard deviation (m)");
    cloud.add("m3c2_count1", r.n1, "M3C2 epoch-1 cylinder points");
    cloud.add("m3c2_count2", r.n2, "M3C2 epoch-2 cylinder points");
    return;
  }
  cloud.add(attr::M3C2Distance, r.distance, "M3C2 distance (m), NaN: no data");
  cloud.add(attr::M3C2Lod, r.lod, "M3C2 LoD95 (m), NaN: no data");
  cloud.add(attr::M3C2Significant, r.significant, "M3C2 |distance| > LoD95");
  cloud.add(attr::M3C2N1, r.n1, "M3C2 epoch-1 cylinder points");
  cloud.add(attr::M3C2N2, r.n2, "M3C2 epoch-2 cylinder points");
  cloud.add(attr::M3C2Std1, r.std1, "M3C2 epoch-1 spread (m)");
  cloud.add(attr::M3C2Std2, r.std2, "M3C2 epoch-2 spread (m)");
  const char* names[3] = {attr::M3C2Nx, attr::M3C2Ny, attr::M3C2Nz};
  const char* descriptions[3] = {"M3C2 normal x", "M3C2 normal y", "M3C2 normal z"};
  for (int k = 0; k < 3; ++k) {
    float* out = cloud.add<float>(names[k], descriptions[k]);
    for (std::size_t i = 0; i < r.size(); ++i) out[i] = r.normal[3 * i + k];
  }
}

}  // namespace dc3dcd
