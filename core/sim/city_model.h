// The symbolic city behind the simulator: terrain and streets, buildings, trees and hedges, cars,
// each with its state in epoch 1 and epoch 2. It is the ground truth both scans are taken from
// and where every epoch-2 change label comes from. Coordinates: x, y in metres from the tile's
// lower-left corner, z absolute elevation (metres).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/city_simulator.h"

namespace dc3dcd::sim {

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
  double area() const { return width() > 0 && height() > 0 ? width() * height() : 0.0; }
  double cx() const { return 0.5 * (x0 + x1); }
  double cy() const { return 0.5 * (y0 + y1); }
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
  bool within(const Rect& o) const { return x0 >= o.x0 && x1 <= o.x1 && y0 >= o.y0 && y1 <= o.y1; }
  bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  Rect expanded(double m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
  Rect clippedTo(const Rect& o) const;  // may be empty (area() == 0)
};

// A street strip: |x - center| <= halfWidth (axis 0, running south-north) or |y - center| <=
// halfWidth (axis 1, running west-east). The carriageway (|.| <= carriageHalfWidth) lies a curb
// lower than the sidewalks.
struct Street {
  int axis = 0;
  double center = 0, halfWidth = 0, carriageHalfWidth = 0;
};

// Smooth relief (a raster of a few low-frequency bumps, bilinear) with carriageways lowered.
class Terrain {
 public:
  static constexpr double kCurb = 0.15;
  Terrain() = default;
  Terrain(const Rect& extent, double cell, std::vector<double> relief, const std::vector<Street>& streets);
  double height(double x, double y) const;
  bool onCarriageway(double x, double y) const;
  double minHeight() const { return min_; }
  double maxHeight() const { return max_; }

 private:
  Rect extent_;
  double cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<double> relief_;
  std::vector<std::pair<double, double>> carriageX_, carriageY_;  // [lo, hi] intervals per axis
  double min_ = 0, max_ = 0;
};

enum class RoofShape : std::uint8_t { Flat, Gable, Hip };

// A convex block of a building: a rectangle from baseZ (below ground) to the eaves, with its roof.
struct BuildingPart {
  Rect footprint;
  double groundZ = 0, baseZ = 0, eaveZ = 0;
  RoofShape roof = RoofShape::Flat;
  double slope = 0;   // roof pitch as tan(angle)
  int ridgeAxis = 0;  // 0: ridge parallel to x
  double topZ() const;
};

struct Building {
  std::vector<BuildingPart> parts;  // one rectangle, or two for an L-shape
  double reflectance = 0.3;
  bool present[2] = {true, true};
};

enum class VolumeShape : std::uint8_t { Ellipsoid, Cone, Box };

// A vegetation volume inscribed in an axis-aligned box: an ellipsoid, an upright cone (apex at
// the top, base disc at the bottom), or the box itself (a hedge).
struct VegetationVolume {
  VolumeShape shape = VolumeShape::Ellipsoid;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p) const;
  Rect footprint() const { return {lo.x(), lo.y(), hi.x(), hi.y()}; }
  // Whether the plan position (x, y) lies under the volume (disc for crowns, rectangle for boxes).
  bool covers(double x, double y) const;
};

// A tree (crown + trunk) or a hedge (a box of vegetation, no trunk).
struct Plant {
  bool hedge = false;
  VegetationVolume crown[2];  // per epoch: they differ for a grown tree
  double trunkRadius = 0;
  double groundZ = 0;
  bool present[2] = {true, true};
  bool grown = false;
};

// A car: a body box and a cabin box on top of it (the cabin is empty for vans).
struct Car {
  Rect body, cabin;
  double groundZ = 0, bodyHeight = 0, cabinHeight = 0;
  double reflectance = 0.3;
  bool present[2] = {true, true};
};

struct CityModel {
  Rect tile;    // [0, size]^2
  Rect extent;  // the tile and a margin: objects outside the tile still occlude it
  Terrain terrain;
  std::vector<Street> streets;
  std::vector<Building> buildings;
  std::vector<Plant> plants;
  std::vector<Car> cars;
  double foliage[2] = {1, 1};  // per epoch: the broad-leaved crowns' foliage (1 leaf-on)
  CitySimSummary summary;  // object and change counts (flight lines are filled by the survey)
};

// Lays out the city of epoch 1 and applies the changes of epoch 2 (deterministic in options.seed).
CityModel buildCityModel(const CitySimOptions& options);

}  // namespace dc3dcd::sim
