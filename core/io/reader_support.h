// Internal to io/: what the PLY and text readers share — the mapping of the column and property
// names other tools write (X, Intensity, scalar_Intensity, diffuse_red, R, GpsTime, ...) to the
// dc3dcd::attr names, the LAS integer type of the standard integer fields, and the choice of the
// cloud's origin from the coordinates read.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "cloud/point_cloud.h"

namespace dc3dcd::readers {

// 0, 1, 2 when `name` names the x, y or z coordinate (case-insensitive: x, X, //X), else -1.
int coordinateAxis(std::string_view name);
// The dc3dcd::attr name a field name stands for ("Intensity", "scalar_Intensity" -> "intensity",
// "diffuse_red", "R" -> "red", "GpsTime" -> "gps_time"), or "" when it is not a standard field.
std::string standardFieldName(std::string_view name);
// The LAS record type of a standard integer field (classification: uint8, intensity: uint16, ...),
// and of our own integer results (label_ch, change_class, cluster_id); nullopt for other names.
std::optional<ScalarType> integerFieldType(const std::string& attrName);

// An attribute without description or scale (what PLY properties and text columns are).
inline AttributeInfo plainAttribute(const std::string& name, ScalarType type) {
  AttributeInfo info;
  info.name = name;
  info.type = type;
  return info;
}

// True when v is an integer in the range of the integer type t (text values of integer fields).
bool fitsExactly(ScalarType t, double v);
// a * b as decimal text, without overflow (for "expected N bytes" messages on absurd counts).
std::string product(std::uint64_t a, std::uint64_t b);

// The origin the readers rebase on, per axis: the box corner nearest zero rounded toward zero to
// the metre (floor(min) for positive data — the LiDAR case —, ceil(max) for negative data, 0 when
// the data straddles zero). WHY not simply round(min): with the origin between zero and every
// coordinate, x - origin is exactly a float32 whenever x is, so float32 files (meshes, simulated
// data) round-trip bit-exactly, and UTM data still gets an origin at its corner.
Eigen::Vector3d originFor(const Box3d& box);

// Tracks the bounds of the absolute coordinates a reader stores and rebases the cloud on
// originFor(bounds) at the end. Coordinates are stored as offsets from a provisional origin
// chosen from the first point (0 for float32 sources: exact), so one pass over the file suffices.
class OriginTracker {
 public:
  explicit OriginTracker(bool float32Source) : float32Source_(float32Source) {}
  // The provisional origin; set from the first point the first time.
  const Eigen::Vector3d& origin(const Eigen::Vector3d& firstPoint) {
    if (!started_) {
      started_ = true;
      origin_ = float32Source_ ? Eigen::Vector3d::Zero() : originFor(pointBox(firstPoint));
    }
    return origin_;
  }
  void extend(const Eigen::Vector3d& p) { box_.extend(p); }
  void extend(const Box3d& b) { box_.extend(b); }
  // Sets the provisional origin on the cloud, then rebases it on originFor(bounds).
  void finish(PointCloud& cloud) const;

 private:
  static Box3d pointBox(const Eigen::Vector3d& p) {
    Box3d b;
    b.extend(p);
    return b;
  }
  bool float32Source_;
  bool started_ = false;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Box3d box_;
};

}  // namespace dc3dcd::readers
