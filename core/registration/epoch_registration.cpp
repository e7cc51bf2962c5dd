#include "registration/epoch_registration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "geometry/grid_subsampling.h"
#include "geometry/kd_tree.h"
#include "geometry/local_shape.h"
#include "registration/rigid_icp.h"

namespace dc3dcd {

RegistrationMethod registrationMethodNamed(const std::string& name, const std::string& what) {
  if (name == "vertical") return RegistrationMethod::Vertical;
  if (name == "icp") return RegistrationMethod::Icp;
  if (name == "gicp") return RegistrationMethod::Gicp;
  throw UsageError(what + ": expected vertical, icp or gicp, found '" + name + "'");
}

RegistrationMethod parseRegistrationMethod(const std::string& name, const std::string& what) {
  const RegistrationMethod m = registrationMethodNamed(name, what);
  if (m != RegistrationMethod::Vertical && !fullRegistrationAvailable())
    throw UsageError(what + " " + name + ": rigid ICP needs a build with PCL 1.13 (libpcl-dev); "
                     "this build offers vertical only");
  return m;
}

bool isRegisterMethodWord(const std::string& word) {
  if (word.empty() || word[0] == '-' || word.find_first_of("./") != std::string::npos) return false;
  std::error_code ec;
  return !std::filesystem::exists(word, ec);
}

const char* registrationMethodName(RegistrationMethod method) {
  switch (method) {
    case RegistrationMethod::Icp: return "icp";
    case RegistrationMethod::Gicp: return "gicp";
    default: return "vertical";
  }
}

bool fullRegistrationAvailable() {
#ifdef DC3DCD_HAVE_PCL
  return true;
#else
  return false;
#endif
}

RegistrationMethod defaultRegistrationMethod() {
  return fullRegistrationAvailable() ? RegistrationMethod::Gicp : RegistrationMethod::Vertical;
}

ResidualStats residualStats(std::vector<double> r) {
  ResidualStats s;
  s.count = r.size();
  if (r.empty()) return s;
  double sq = 0;
  for (double v : r) sq += v * v;
  s.rms = std::sqrt(sq / double(r.size()));
  auto median = [](std::vector<double>& v) {
    const std::size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + mid, v.end());
    double m = v[mid];
    if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
    return m;
  };
  s.median = median(r);
  for (double& v : r) v = std::abs(v - s.median);
  s.nmad = 1.4826 * median(r);
  return s;
}

Eigen::Vector3d RegistrationResult::rotationDegrees() const {
  const Eigen::Matrix3d R = transform.block<3, 3>(0, 0);
  const double toDeg = 180.0 / M_PI;
  return {std::atan2(R(2, 1), R(2, 2)) * toDeg, -std::asin(std::clamp(R(2, 0), -1.0, 1.0)) * toDeg,
          std::atan2(R(1, 0), R(0, 0)) * toDeg};
}

namespace {

nlohmann::json toJson(const ResidualStats& s) {
  return {{"count", s.count}, {"median_m", s.median}, {"nmad_m", s.nmad}, {"rms_m", s.rms}};
}

// The surfaces of one epoch that take part: ground, and stable = ground + planar non-ground.
struct StableSurfaces {
  std::vector<float> ground;  // interleaved xyz, offsets from the pair's origin
  std::vector<float> stable;
};

StableSurfaces stableSurfaces(const PointCloud& cloud, const RegistrationOptions& o, bool withPlanar,
                              Progress& progress) {
  const float* xyz = cloud.positions();
  const std::size_t n = cloud.size();
  SubProgress groundStep(progress, 0.0, 0.5), shapeStep(progress, 0.5, 1.0);
  const SmrfResult smrf = smrfGround(xyz, n, o.ground, groundStep);
  StableSurfaces s;
  std::vector<std::uint8_t> planar(n, 0);
  if (withPlanar && n > o.shapeNeighbours) {
    const KdTree tree(xyz, n, 3);
    const NeighbourTable nb = tree.knnBatch(xyz, n, o.shapeNeighbours);
    if (shapeStep.cancelRequested()) throw Cancelled();
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) {
      if (smrf.ground[i]) continue;
      const LocalShape shape = analyseNeighbourhood(xyz, nb.row(i), nb.cols, false);
      const Eigen::Vector3d& l = shape.eigenvalues;
      planar[i] = shape.valid && l[0] > 0 && (l[1] - l[2]) / l[0] >= o.planarityMin;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (smrf.ground[i]) s.ground.insert(s.ground.end(), xyz + 3 * i, xyz + 3 * i + 3);
    if (smrf.ground[i] || planar[i]) s.stable.insert(s.stable.end(), xyz + 3 * i, xyz + 3 * i + 3);
  }
  return s;
}

std::vector<float> transformed(const std::vector<float>& xyz, const Eigen::Matrix4d& T) {
  std::vector<float> out(xyz.size());
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  const Eigen::Vector3d t = T.block<3, 1>(0, 3);
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Eigen::Vector3d p = R * Eigen::Vector3d(xyz[i], xyz[i + 1], xyz[i + 2]) + t;
    for (int c = 0; c < 3; ++c) out[i + c] = float(p[c]);
  }
  return out;
}

// The local plane of the reference points at `indices` (k nearest), or nothing when it is too
// few points or too steep to give a height.
bool localPlane(const float* ref, const std::uint32_t* indices, std::size_t k, LocalShape& shape) {
  std::size_t real = 0;
  while (real < k && indices[real] != kNoNeighbour) ++real;
  if (real < 3) return false;
  shape = analyseNeighbourhood(ref, indices, real, true);
  return shape.valid;
}

// Signed dz of each query ground point above the plane of its nearest reference ground points
// in plan (within the search radius).
std::vector<double> groundDz(const KdTree& ground2d, const std::vector<float>& queries, const RegistrationOptions& o) {
  const std::size_t n = queries.size() / 3;
  const NeighbourTable nb = ground2d.knnBatch(queries.data(), n, o.groundNeighbours);
  const float r2 = float(o.groundSearchRadius * o.groundSearchRadius);
  std::vector<double> dz(n, std::nan(""));
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) {
    std::vector<std::uint32_t> near;
    for (std::size_t c = 0; c < nb.cols; ++c)
      if (nb.at(i, c) != kNoNeighbour && nb.sqDistance[i * nb.cols + c] <= r2) near.push_back(nb.at(i, c));
    near.push_back(kNoNeighbour);
    LocalShape plane;
    if (!localPlane(ground2d.points(), near.data(), near.size() - 1, plane) || std::abs(plane.normal.z()) < 0.5) continue;
    const Eigen::Vector3d q(queries[3 * i], queries[3 * i + 1], queries[3 * i + 2]);
    const Eigen::Vector3d d = q - plane.centroid;
    dz[i] = d.z() + (plane.normal.x() * d.x() + plane.normal.y() * d.y()) / plane.normal.z();
  }
  dz.erase(std::remove_if(dz.begin(), dz.end(), [](double v) { return std::isnan(v); }), dz.end());
  return dz;
}

// Point-to-plane distances of query points to the local planes of the reference's k nearest
// points, for the queries whose nearest reference point is within `maxDistance`.
std::vector<double> planeDistances(const KdTree& ref3d, const std::vector<float>& queries, double maxDistance) {
  const std::size_t n = queries.size() / 3, k = 8;
  const NeighbourTable nb = ref3d.knnBatch(queries.data(), n, k);
  std::vector<double> d(n, std::nan(""));
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) {
    LocalShape plane;
    if (nb.sqDistance[i * nb.cols] > maxDistance * maxDistance || !localPlane(ref3d.points(), nb.row(i), nb.cols, plane))
      continue;
    // Normals up (+z), so that the sign says above / below on ground and roofs.
    if (plane.normal.z() < 0) plane.normal = -plane.normal;
    d[i] = plane.normal.dot(Eigen::Vector3d(queries[3 * i], queries[3 * i + 1], queries[3 * i + 2]) - plane.centroid);
  }
  d.erase(std::remove_if(d.begin(), d.end(), [](double v) { return std::isnan(v); }), d.end());
  return d;
}

void requireGround(const StableSurfaces& s1, const StableSurfaces& s2, const EpochPair& pair) {
  const std::size_t n1 = s1.ground.size() / 3, n2 = s2.ground.size() / 3;
  if (n1 < 3 || n2 < 3)
    throw Error("registration: too little ground to compare (" + std::to_string(n1) + " ground points in " +
                pair.name1() + ", " + std::to_string(n2) + " in " + pair.name2() + ")");
}

ResidualStats requireOverlap(const std::vector<double>& dz, const EpochPair& pair) {
  if (dz.empty())
    throw Error("registration: no ground point of " + pair.name2() + " has ground of " + pair.name1() +
                " nearby: the epochs do not overlap on open ground");
  return residualStats(dz);
}

}  // namespace

nlohmann::json toJson(const RegistrationResult& r) {
  nlohmann::json matrix = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) matrix.push_back({r.transform(i, 0), r.transform(i, 1), r.transform(i, 2), r.transform(i, 3)});
  const Eigen::Vector3d t = r.translation(), a = r.rotationDegrees();
  return {{"method", registrationMethodName(r.method)},
          {"transform", matrix},
          {"about_origin", {r.origin.x(), r.origin.y(), r.origin.z()}},
          {"translation_m", {t.x(), t.y(), t.z()}},
          {"rotation_deg_xyz", {a.x(), a.y(), a.z()}},
          {"converged", r.converged},
          {"fitness_m2", r.fitness},
          {"ground_points", {r.groundPoints1, r.groundPoints2}},
          {"stable_points", {r.stablePoints1, r.stablePoints2}},
          {"ground_dz_before", toJson(r.groundDzBefore)},
          {"ground_dz_after", toJson(r.groundDzAfter)},
          {"point_to_plane_before", toJson(r.planeBefore)},
          {"point_to_plane_after", toJson(r.planeAfter)}};
}

ResidualStats groundOffset(const EpochPair& pair, const RegistrationOptions& options, Progress& progress) {
  SubProgress p1(progress, 0.0, 0.5), p2(progress, 0.5, 1.0);
  const StableSurfaces s1 = stableSurfaces(pair.epoch1(), options, false, p1);
  const StableSurfaces s2 = stableSurfaces(pair.epoch2(), options, false, p2);
  requireGround(s1, s2, pair);
  const KdTree ground1(s1.ground.data(), s1.ground.size() / 3, 2);
  return requireOverlap(groundDz(ground1, s2.ground, options), pair);
}

RegistrationResult estimateRegistration(const EpochPair& pair, const RegistrationOptions& o, Progress& progress) {
  const bool rigid = o.method != RegistrationMethod::Vertical;
  if (rigid && !fullRegistrationAvailable()) parseRegistrationMethod(registrationMethodName(o.method));  // throws
  SubProgress p1(progress, 0.0, 0.3), p2(progress, 0.3, 0.6), pIcp(progress, 0.6, 1.0);
  const StableSurfaces s1 = stableSurfaces(pair.epoch1(), o, true, p1);
  const StableSurfaces s2 = stableSurfaces(pair.epoch2(), o, true, p2);
  requireGround(s1, s2, pair);
  RegistrationResult r;
  r.method = o.method;
  r.origin = pair.origin();
  r.groundPoints1 = s1.ground.size() / 3;
  r.groundPoints2 = s2.ground.size() / 3;
  r.stablePoints1 = s1.stable.size() / 3;
  r.stablePoints2 = s2.stable.size() / 3;

  const KdTree ground1(s1.ground.data(), r.groundPoints1, 2);
  const KdTree stable1(s1.stable.data(), r.stablePoints1, 3);
  const std::vector<float> sample2 = gridSubsamplePositions(s2.stable.data(), r.stablePoints2, o.sampleSpacing);
  const double planeReach = 2.0 * std::max(1.0, o.maxCorrespondence);
  r.groundDzBefore = requireOverlap(groundDz(ground1, s2.ground, o), pair);
  r.planeBefore = residualStats(planeDistances(stable1, sample2, planeReach));

  r.transform(2, 3) = -r.groundDzBefore.median;
  if (rigid) {
    const std::vector<float> sample1 = gridSubsamplePositions(s1.stable.data(), r.stablePoints1, o.sampleSpacing);
    RigidIcpOptions icp;
    icp.generalized = o.method == RegistrationMethod::Gicp;
    icp.maxIterations = o.maxIterations;
    // Coarse to fine: a wide reach first (horizontal shifts of a few metres, facades and roof
    // edges find their partners), then the short one that leaves real changes out.
    for (const double reach : {4.0, 2.0, 1.0, 0.5}) {
      if (pIcp.cancelRequested()) throw Cancelled();
      icp.maxCorrespondence = reach * o.maxCorrespondence;
      const RigidIcpResult step = rigidIcp(sample2, sample1, r.transform, icp);
      r.transform = step.transform;
      r.converged = step.converged;
      r.fitness = step.fitness;
    }
  }
  r.groundDzAfter = requireOverlap(groundDz(ground1, transformed(s2.ground, r.transform), o), pair);
  r.planeAfter = residualStats(planeDistances(stable1, transformed(sample2, r.transform), planeReach));
  return r;
}

void applyRegistration(EpochPair& pair, const RegistrationResult& result) {
  PointCloud& e2 = pair.epoch2();
  std::vector<float>& xyz = e2.positionVector();
  xyz = transformed(xyz, result.transform);
}

}  // namespace dc3dcd
