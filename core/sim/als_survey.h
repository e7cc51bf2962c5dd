// The simulated airborne laser scanner: parallel flight lines over the tile, a jittered pulse
// pattern across track within +-maxScanAngle, multiple returns through vegetation (a turbid
// medium with a dead zone between returns), range noise along the ray, and LAS-like attributes
// (intensity, return numbers, ASPRS class, scan angle, GPS time, flight line id).
#pragma once

#include <cstdint>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "sim/scene.h"

namespace dc3dcd::sim {

struct SurveyParams {
  std::uint64_t seed = 0;
  double density = 5;            // pulses per m^2 on the mean ground plane
  double rangeNoise = 0.03;      // 1 sigma, metres
  double flightHeight = 500;     // above the mean ground, metres
  double maxScanAngleDeg = 15;   // half field of view; sets the line spacing (no side overlap)
  double headingDeg = 0;         // direction of the lines, counter-clockwise from +x
  double lineOffset = 0.5;       // phase of the line pattern, fraction of a line spacing
  double gpsStart = 0;           // GPS time of the first pulse, seconds
  double speed = 60;             // ground speed, m/s
  std::uint16_t firstLineId = 1; // point_source_id of the first line
};

struct SurveyResult {
  PointCloud cloud;
  int flightLines = 0;  // lines that contributed points
};

// Scans one epoch. Every return inside the tile is kept, in acquisition order (GPS time never
// decreases along the cloud). Each surface location belongs to one flight line: the line whose
// strip contains the pulse's first return, so elevated roofs get neither gaps nor double cover
// where strips meet. Positions are offsets from `origin` (x, y of the tile corner).
SurveyResult scanEpoch(const Scene& scene, const CityModel& model, const SurveyParams& params,
                       const Eigen::Vector3d& origin, bool surfaceAttribute, Progress& progress);

}  // namespace dc3dcd::sim
