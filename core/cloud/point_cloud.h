// The point cloud of one epoch. Positions are float32 offsets from one double-precision origin
// (LAS coordinates are 1e6..1e7 m: float32 alone would lose centimetres). Positions are stored
// interleaved (x0 y0 z0 x1 ...) because every spatial consumer — k-d tree, grid subsampling,
// KPConv tensors — wants a point's three coordinates together; attributes are a structure of
// arrays, one typed channel per named attribute.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "cloud/attribute.h"
#include "cloud/source_header.h"

namespace dc3dcd {

struct Box3d {
  Eigen::Vector3d min{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())};
  Eigen::Vector3d max{Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
  bool empty() const { return !(min.x() <= max.x()); }
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Box3d& b) {
    if (!b.empty()) { extend(b.min); extend(b.max); }
  }
  // Planar overlap of the open rectangles, this one widened by `margin` (boxes that only touch do
  // not overlap: tiles side by side).
  bool interiorsOverlapXY(const Box3d& o, double margin = 0) const {
    return min.x() - margin < o.max.x() && o.min.x() < max.x() + margin && min.y() - margin < o.max.y() &&
           o.min.y() < max.y() + margin;
  }
  // Planar (x, y) overlap: epochs of one area overlap in plan even if their heights differ.
  bool overlapsXY(const Box3d& o) const {
    return !empty() && !o.empty() && min.x() <= o.max.x() && o.min.x() <= max.x() &&
           min.y() <= o.max.y() && o.min.y() <= max.y();
  }
  std::string toString() const;  // "[xmin, xmax] x [ymin, ymax] x [zmin, zmax]"
};

// The integer X, Y, Z records of a LAS/LAZ source, kept beside the float positions only when the
// source's grid is finer than float32 offsets from the origin can hold (readLas decides; scale
// 1e-8 over metres, int32 extremes at scale 1): a LAS/LAZ writer at the same scale and offset
// writes each point whose float is still a float32 rounding of its record from the record, so
// such files come back bit-exact while moved points are written from their floats. Empty (no
// memory) for every other cloud; follows the points through resize, append and subset.
struct SourceGrid {
  std::array<double, 3> scale{1, 1, 1}, offset{0, 0, 0};
  std::vector<std::int32_t> xyz;  // interleaved like the positions; empty: none kept
  bool empty() const { return xyz.empty(); }
};

// True while `f`, a float32 offset from a cloud's origin, is still a float32 rounding of the grid
// value `record * scale + shift` (shift = grid offset - origin): within half the float spacing
// at f, so a point moved by a float step or more no longer is.
inline bool roundsFromRecord(float f, std::int32_t record, double scale, double shift) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  bits &= 0x7f800000u;  // 2^exponent of f (0 for denormals: then only equality holds)
  float power;
  std::memcpy(&power, &bits, 4);
  const double halfSpacing = double(power) * 0x1p-24;
  const double exact = double(record) * scale + shift;
  return std::abs(double(f) - exact) <= halfSpacing;
}

class PointCloud {
 public:
  PointCloud() = default;

  std::size_t size() const { return positions_.size() / 3; }
  bool empty() const { return positions_.empty(); }
  // Resizes positions and every attribute channel.
  void resize(std::size_t count);
  void reserve(std::size_t count);

  const Eigen::Vector3d& origin() const { return origin_; }
  // Sets the origin without moving points in space (offsets are recomputed in double; a point
  // still on its source grid record is rounded afresh from it, so it stays on it).
  void rebase(const Eigen::Vector3d& newOrigin);
  // Sets the origin as a plain value (for a cloud being filled: offsets are relative to it).
  void setOrigin(const Eigen::Vector3d& origin) { origin_ = origin; }

  float* positions() { return positions_.data(); }
  const float* positions() const { return positions_.data(); }
  std::vector<float>& positionVector() { return positions_; }
  const std::vector<float>& positionVector() const { return positions_; }
  Eigen::Map<const Eigen::Vector3f> offsetAt(std::size_t i) const {
    return Eigen::Map<const Eigen::Vector3f>(positions_.data() + 3 * i);
  }
  // Absolute position in double precision.
  Eigen::Vector3d position(std::size_t i) const {
    return origin_ + offsetAt(i).cast<double>();
  }
  void setPosition(std::size_t i, const Eigen::Vector3d& absolute);
  // Appends one point at an absolute position; attribute channels (and source grid records) are
  // extended with zeros.
  void appendPoint(const Eigen::Vector3d& absolute);

  // Absolute bounding box of the points (empty for an empty cloud).
  Box3d bounds() const;

  // Attribute channels.
  bool has(const std::string& name) const { return find(name) != nullptr; }
  AttributeChannel* find(const std::string& name);
  const AttributeChannel* find(const std::string& name) const;
  // Throws Error when absent.
  AttributeChannel& attribute(const std::string& name);
  const AttributeChannel& attribute(const std::string& name) const;
  // Adds a zero-filled channel; if one of that name exists with the same type it is returned,
  // with another type it is replaced.
  AttributeChannel& addAttribute(const AttributeInfo& info);
  // addAttribute for each, in order, in linear time: a LAS record may carry up to 65 k
  // undocumented extra bytes, one channel each (a quadratic name search took minutes).
  void addAttributes(const std::vector<AttributeInfo>& infos);
  template <class T>
  T* add(const std::string& name, const std::string& description = {}) {
    AttributeInfo info;
    info.name = name;
    info.type = scalarTypeOf<T>();
    info.description = description;
    return addAttribute(info).template data<T>();
  }
  // Adds (or replaces) a channel of T holding `values`, one per point; throws Error on a size
  // mismatch. How per-point results (distances, counts, simulated columns) become attributes.
  template <class T>
  T* add(const std::string& name, const std::vector<T>& values, const std::string& description = {}) {
    if (values.size() != size())
      throw Error("attribute '" + name + "': " + std::to_string(values.size()) + " values for " +
                  std::to_string(size()) + " points");
    T* out = add<T>(name, description);
    std::copy(values.begin(), values.end(), out);
    return out;
  }
  void removeAttribute(const std::string& name);
  // Drops every channel not named in `names` (names the cloud lacks are ignored).
  void retainAttributes(const std::vector<std::string>& names);
  std::vector<AttributeChannel>& attributes() { return attributes_; }
  const std::vector<AttributeChannel>& attributes() const { return attributes_; }

  SourceHeader& header() { return header_; }
  const SourceHeader& header() const { return header_; }

  // The source's integer records (see SourceGrid), empty unless a reader kept them.
  const SourceGrid& sourceGrid() const { return grid_; }
  // Records kept, one triple per point (not after positionVector() was resized directly).
  bool hasSourceGrid() const { return !grid_.xyz.empty() && grid_.xyz.size() == positions_.size(); }
  // Keeps records on this grid: zero-filled, one triple per point; returns them for the reader.
  std::int32_t* keepSourceGrid(const std::array<double, 3>& scale, const std::array<double, 3>& offset);
  void dropSourceGrid();
  // True when point i's coordinate d is still a float32 rounding of its kept record (only
  // where hasSourceGrid()).
  bool onSourceGrid(std::size_t i, int d) const {
    return roundsFromRecord(positions_[3 * i + d], grid_.xyz[3 * i + d], grid_.scale[d], grid_.offset[d] - origin_[d]);
  }

  // The points at `indices` (positions, attributes, source grid records, origin and header kept).
  PointCloud subset(const std::vector<std::uint32_t>& indices) const;
  // Appends the points of `other` at `indices` (a windowed read gathering blocks). `other` has
  // the same origin and the same channels in the same order, and neither keeps source grid
  // records; throws Error otherwise.
  void append(const PointCloud& other, const std::vector<std::uint32_t>& indices);
  // Point at[k] of this cloud becomes point k of `other` (a part of a cloud put in its place):
  // same origin and channels, no source grid, at[k] < size(); Error (internal) otherwise.
  void place(const PointCloud& other, const std::vector<std::uint32_t>& at);

  // Throws Error naming `sourceName` if any coordinate is NaN or infinite.
  void checkFinite(const std::string& sourceName) const;

 private:
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<float> positions_;
  std::vector<AttributeChannel> attributes_;
  SourceHeader header_;
  SourceGrid grid_;
};

}  // namespace dc3dcd
