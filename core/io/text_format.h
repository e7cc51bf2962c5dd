// Internal to io/: how the writers spell numbers and choose coordinate precision (XYZ and ASCII
// PLY as text, the binary PLY coordinate type). std::to_chars: shortest round-trip digits, no
// locale.
#pragma once

#include <array>
#include <string>

#include "cloud/point_cloud.h"

namespace dc3dcd::textfmt {

// The precision of a cloud's absolute coordinates, decided once per cloud:
// - every absolute coordinate is exactly a float32 (float32 sources, simulated data at origin 0):
//   written as the shortest float digits — the exact values (a text reader that rebases them may
//   still round once: readXyz stays within one float32 step);
// - else, when the source had a LAS scale/offset: as many decimals as scale and offset need
//   (0.01 -> 2) — the file's own values;
// - else, with `shortestDoubles` (ASCII PLY, a machine format): the shortest digits of the double
//   — exact;
// - else (XYZ, read by people too): fixed decimals down to the float32 step of the largest offset
//   on that axis (4 decimals for offsets up to 1 km), trailing zeros dropped — "633994.12"
//   rather than "633994.11999998093"; within about one float32 step of the value, and exactly
//   the source's digits when it had no more decimals than that.
class CoordinateFormat {
 public:
  CoordinateFormat(const PointCloud& cloud, bool shortestDoubles);
  bool exactFloat32() const { return exactFloat_; }
  void append(std::string& out, double absolute, int axis) const;
  // The value as append() writes it, read back ("info" shows bounds with the cloud's precision).
  double asWritten(double absolute, int axis) const;

 private:
  bool exactFloat_ = true, scaled_ = false, shortestDoubles_;
  std::array<int, 3> decimals_{0, 0, 0};
};

void appendNumber(std::string& out, double v);        // shortest round-trip digits
void appendNumber(std::string& out, float v);
void appendInteger(std::string& out, std::int64_t v);
void appendUnsigned(std::string& out, std::uint64_t v);
void appendFixed(std::string& out, double v, int decimals);  // trailing zeros dropped
// A channel value: its raw value in its own type when the channel has no scale/offset, else the
// physical value (raw * scale + offset) as a double — a text file has no place for the scale.
void appendValue(std::string& out, const AttributeChannel& channel, std::size_t i);

// True when the channel's scale/offset are the identity (its raw values are its values).
inline bool isUnscaled(const AttributeChannel& c) { return c.info().scale == 1.0 && c.info().offset == 0.0; }
// A name safe as one header token: whitespace and separators replaced by '_'.
std::string tokenName(const std::string& name);

}  // namespace dc3dcd::textfmt
