// Aligning epoch 2 on epoch 1 before change detection. Two epochs of a real survey rarely share a
// datum exactly (the Toronto pair: epoch 2 lies 0.41 m below epoch 1 on open ground), and every
// distance-based step (C2C, M3C2, the stability feature, y_sim) would read that offset as change.
//
// Only surfaces that are unlikely to have changed take part: SMRF ground (geometry/smrf.h) and
// planar non-ground points (roofs, facades: planarity of the local PCA, geometry/local_shape.h).
//  1. Vertical: the median signed dz of the epoch-2 ground points above a plane fitted on the
//     nearest epoch-1 ground points in plan (a robust datum shift; no DTM raster, whose lookup is
//     offset by up to one cell and which is mostly interpolated on sparse ALS).
//  2. Rigid (icp / gicp, only when built with PCL): PCL's IterativeClosestPoint or
//     GeneralizedIterativeClosestPoint on the grid-subsampled stable points of both epochs,
//     started from the vertical shift, with a short correspondence distance so that real changes
//     (new buildings, grown trees) do not pull on the estimate.
// The transform acts on epoch-2 coordinates relative to the pair's shared origin
// (p' = R (p − o) + t + o), so its translation stays readable (absolute coordinates are ~10^6 m).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "geometry/smrf.h"

namespace dc3dcd {

enum class RegistrationMethod { Vertical, Icp, Gicp };

// The one check of a registration method's name, "vertical", "icp" or "gicp", wherever the word
// comes from (the command line's --register, `register --method`, the studio, a session file);
// `what` names that place in the message: UsageError "<what>: expected vertical, icp or gicp,
// found '<name>'".
RegistrationMethod registrationMethodNamed(const std::string& name, const std::string& what);
// The same, and UsageError for icp / gicp in a build without PCL.
RegistrationMethod parseRegistrationMethod(const std::string& name, const std::string& what = "--register");
// `--register [METHOD]` (the command line and the studio): whether the word after --register is
// its METHOD. It is unless it is an option ("-..."), looks like a path (holds '.' or '/') or names
// a file or folder that exists: `--register e1.las e2.las` takes the default method, and
// `--register ndt` is refused by name.
bool isRegisterMethodWord(const std::string& word);
const char* registrationMethodName(RegistrationMethod method);
// True when this build has PCL (rigid ICP / GICP, statistical outlier removal).
bool fullRegistrationAvailable();
// The best method this build offers: gicp with PCL, vertical without.
RegistrationMethod defaultRegistrationMethod();

struct RegistrationOptions {
  RegistrationMethod method = defaultRegistrationMethod();
  SmrfOptions ground;               // the ground filter (the reference's parameters)
  double groundSearchRadius = 5.0;  // epoch-1 ground neighbours in plan for the ground dz, m
  std::size_t groundNeighbours = 8;
  // Non-ground points at least this planar ((λ2 − λ3) / λ1) are stable. Low enough to keep roof
  // edges, which hold the horizontal position (0.9 leaves a 1.5 m x shift unseen on the
  // simulated city; 0.3-0.5 recover it within 1-3 cm), high enough to leave tree crowns out.
  double planarityMin = 0.4;
  std::size_t shapeNeighbours = 12; // k of the planarity / normal PCA
  double sampleSpacing = 1.0;       // grid subsampling of the stable points given to ICP, m
  double maxCorrespondence = 1.0;   // ICP pairs farther apart than this are ignored, m
  int maxIterations = 100;
};

// Statistics of a residual sample (metres): median, NMAD = 1.4826 · median |r − median|, RMS.
struct ResidualStats {
  std::size_t count = 0;
  double median = 0, nmad = 0, rms = 0;
};
ResidualStats residualStats(std::vector<double> residuals);

struct RegistrationResult {
  RegistrationMethod method = RegistrationMethod::Vertical;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  // on epoch-2 offsets from `origin`
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();          // the pair's shared origin
  ResidualStats groundDzBefore, groundDzAfter;  // epoch-2 ground − epoch-1 ground surface
  ResidualStats planeBefore, planeAfter;        // stable points to epoch-1 local planes
  std::size_t groundPoints1 = 0, groundPoints2 = 0, stablePoints1 = 0, stablePoints2 = 0;
  bool converged = true;                        // false when ICP did not converge
  double fitness = 0;                           // PCL's fitness score (mean squared distance)

  Eigen::Vector3d translation() const { return transform.block<3, 1>(0, 3); }
  // Rotation angles about x, y, z in degrees (R = Rz · Ry · Rx).
  Eigen::Vector3d rotationDegrees() const;
};
nlohmann::json toJson(const RegistrationResult& result);

// Estimates the transform that moves epoch 2 onto epoch 1. Throws Error when either epoch has
// too little ground to compare (names both epochs).
RegistrationResult estimateRegistration(const EpochPair& pair, const RegistrationOptions& options = {},
                                        Progress& progress = noProgress());
// Moves every epoch-2 point by the result's transform (in place).
void applyRegistration(EpochPair& pair, const RegistrationResult& result);
// The median ground dz of epoch 2 against epoch 1 (step 1 alone, nothing moved): the check that
// suggests --register when registration is off.
ResidualStats groundOffset(const EpochPair& pair, const RegistrationOptions& options = {},
                           Progress& progress = noProgress());

}  // namespace dc3dcd
