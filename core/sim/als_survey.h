// The simulated airborne laser scanner: parallel flight lines over the tile (side-lap, cross
// strips), a jittered pulse pattern across track within +-maxScanAngle, multiple returns through
// vegetation (a turbid medium with a dead zone between returns), range noise along the ray,
// planimetric errors (per pulse and per flight line), and LAS-like attributes (intensity, return
// numbers, ASPRS class, scan angle, GPS time, flight line id).
#pragma once

#include <cstdint>
#include <limits>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "sim/scene.h"

namespace dc3dcd::sim {

struct SurveyParams {
  std::uint64_t seed = 0;
  double density = 5;            // pulses per m^2 on the mean ground plane (per strip)
  double rangeNoise = 0.03;      // 1 sigma, metres
  double flightHeight = 500;     // above the mean ground, metres
  double maxScanAngleDeg = 15;   // half field of view; with the height, the swath
  double sideLap = 0;            // share of a swath flown again by the next line (0: strips touch)
  double headingDeg = 0;         // direction of the lines, counter-clockwise from +x
  double crossHeadingDeg = std::numeric_limits<double>::quiet_NaN();  // a second set of lines, or NaN
  double lineOffset = 0.5;       // phase of the line pattern, fraction of a line spacing
  double jitter = 0;             // planimetric error of each pulse, 1 sigma per axis, metres
  double stripOffset = 0;        // planimetric shift of each flight line, metres
  double gpsStart = 0;           // GPS time of the first pulse, seconds
  double speed = 60;             // ground speed, m/s
  std::uint16_t firstLineId = 1; // point_source_id of the first line
};

struct SurveyResult {
  PointCloud cloud;
  int flightLines = 0;          // lines that contributed points
  std::uint16_t nextLineId = 0; // one past the last point_source_id the survey gave out
};

// Scans one epoch. With cross strips, the lines of the cross heading are flown after the others,
// each set at half the density (ids and GPS time go on from the first set). Every return inside the tile is kept, in acquisition order (GPS time never
// decreases along the cloud). Each surface location belongs to one flight line: the line whose
// strip contains the pulse's first return, so elevated roofs get neither gaps nor double cover
// where strips meet. Positions are offsets from `origin` (x, y of the tile corner).
SurveyResult scanEpoch(const Scene& scene, const CityModel& model, const SurveyParams& params,
                       const Eigen::Vector3d& origin, bool surfaceAttribute, Progress& progress);

// The pulses the survey sends over the square tile [0, size]^2 (on a flat ground, where first
// returns fall where they aim): density times the area each strip covers, overlaps counted twice.
double pulsesOverTile(const SurveyParams& params, double size);

}  // namespace dc3dcd::sim
