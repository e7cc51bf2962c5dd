#include "io/text_format.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <type_traits>

namespace dc3dcd::textfmt {

namespace {

// Decimals (at most 9) that make v a whole number of units, e.g. 0.01 -> 2, 0.005 -> 3.
int decimalsOf(double v) {
  double p = 1;
  for (int d = 0; d < 9; ++d, p *= 10) {
    const double s = std::fabs(v) * p;
    if (std::fabs(s - std::round(s)) < 1e-6 * std::max(1.0, s)) return d;
  }
  return 9;
}

// The finest decimal not below the float32 step at `maxAbs`: digits past it would be float noise.
int decimalsForFloatStep(double maxAbs) {
  if (!(maxAbs > 0) || !std::isfinite(maxAbs)) return 0;  // inf: log10(1 / inf) is -inf, no int
  const double step = std::ldexp(1.0, std::ilogb(maxAbs) - 23);
  return std::clamp(int(std::floor(std::log10(1.0 / step))), 0, 9);
}

}  // namespace

CoordinateFormat::CoordinateFormat(const PointCloud& cloud, bool shortestDoubles)
    : shortestDoubles_(shortestDoubles) {
  const Eigen::Vector3d& o = cloud.origin();
  std::array<double, 3> maxAbs{0, 0, 0};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.positions() + 3 * i;
    for (int d = 0; d < 3; ++d) {
      const double a = o[d] + double(p[d]);
      if (double(float(a)) != a) exactFloat_ = false;
      maxAbs[std::size_t(d)] = std::max(maxAbs[std::size_t(d)], std::fabs(double(p[d])));
    }
  }
  const SourceHeader& h = cloud.header();
  for (int d = 0; d < 3; ++d) {
    int dec = decimalsForFloatStep(maxAbs[std::size_t(d)]);
    if (o[d] != std::floor(o[d])) dec = std::max(dec, decimalsOf(o[d]));
    if (h.hasScaleOffset && h.scale[std::size_t(d)] > 0) {
      dec = std::max(decimalsOf(h.scale[std::size_t(d)]), decimalsOf(h.offset[std::size_t(d)]));
      scaled_ = true;
    }
    decimals_[std::size_t(d)] = dec;
  }
}

void CoordinateFormat::append(std::string& out, double absolute, int axis) const {
  if (exactFloat_) appendNumber(out, float(absolute));
  else if (shortestDoubles_ && !scaled_) appendNumber(out, absolute);
  else appendFixed(out, absolute, decimals_[std::size_t(axis)]);
}

double CoordinateFormat::asWritten(double absolute, int axis) const {
  std::string s;
  append(s, absolute, axis);
  double v = absolute;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

void appendNumber(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void appendNumber(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void appendInteger(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void appendUnsigned(std::string& out, std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void appendFixed(std::string& out, double v, int decimals) {
  if (!std::isfinite(v) || std::fabs(v) >= 1e15) return appendNumber(out, v);
  char buf[48];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  const char* end = r.ptr;
  if (decimals > 0) {
    while (end[-1] == '0') --end;
    if (end[-1] == '.') --end;
  }
  std::string_view s(buf, std::size_t(end - buf));
  if (s == "-0") s = "0";
  out.append(s);
}

void appendValue(std::string& out, const AttributeChannel& c, std::size_t i) {
  if (!isUnscaled(c)) return appendNumber(out, c.value(i));
  visitScalarType(c.type(), [&](auto v) {  // the raw value in its own type: exact digits
    std::memcpy(&v, c.bytes() + sizeof v * i, sizeof v);
    if constexpr (std::is_floating_point_v<decltype(v)>) appendNumber(out, v);
    else if constexpr (std::is_same_v<decltype(v), std::uint64_t>) appendUnsigned(out, v);
    else appendInteger(out, std::int64_t(v));
  });
}

std::string tokenName(const std::string& name) {
  std::string s = name.empty() ? std::string("unnamed") : name;
  for (char& c : s)
    if (c == ' ' || c == '\t' || c == ',' || c == ';' || c == '\r' || c == '\n') c = '_';
  return s;
}

}  // namespace dc3dcd::textfmt
