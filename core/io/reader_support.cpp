#include "io/reader_support.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dc3dcd::readers {

namespace {

// Lower case without '_', '-', ' ', '.', and without CloudCompare's "scalar_" prefix.
std::string normalized(std::string_view name) {
  if (name.size() > 7 && (name.substr(0, 7) == "scalar_" || name.substr(0, 7) == "Scalar_" ||
                          name.substr(0, 7) == "SCALAR_"))
    name.remove_prefix(7);
  std::string s;
  for (char c : name)
    if (c != '_' && c != '-' && c != ' ' && c != '.') s += char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct Alias {
  const char* normalizedName;
  const char* attrName;
};

const Alias kAliases[] = {
    {"intensity", attr::Intensity},
    {"returnnumber", attr::ReturnNumber}, {"return", attr::ReturnNumber},
    {"numberofreturns", attr::NumberOfReturns}, {"numreturns", attr::NumberOfReturns},
    {"classification", attr::Classification}, {"class", attr::Classification},
    {"synthetic", attr::Synthetic}, {"keypoint", attr::KeyPoint}, {"withheld", attr::Withheld},
    {"overlap", attr::Overlap}, {"scannerchannel", attr::ScannerChannel},
    {"scandirection", attr::ScanDirection}, {"scandirectionflag", attr::ScanDirection},
    {"edgeofflightline", attr::EdgeOfFlightLine},
    {"scanangle", attr::ScanAngle}, {"scananglerank", attr::ScanAngle},
    {"userdata", attr::UserData}, {"pointsourceid", attr::PointSourceId},
    {"gpstime", attr::GpsTime},
    {"red", attr::Red}, {"r", attr::Red}, {"diffusered", attr::Red},
    {"green", attr::Green}, {"g", attr::Green}, {"diffusegreen", attr::Green},
    {"blue", attr::Blue}, {"b", attr::Blue}, {"diffuseblue", attr::Blue},
    {"nir", attr::Nir}, {"infrared", attr::Nir},
    {"labelch", attr::ChangeLabel}, {"clusterid", attr::ClusterId},
    {"changeclass", attr::ChangeClass},
};

}  // namespace

int coordinateAxis(std::string_view name) {
  while (!name.empty() && (name.front() == '/' || name.front() == '#')) name.remove_prefix(1);
  if (name.size() != 1) return -1;
  switch (std::tolower(static_cast<unsigned char>(name[0]))) {
    case 'x': return 0;
    case 'y': return 1;
    case 'z': return 2;
    default: return -1;
  }
}

std::string standardFieldName(std::string_view name) {
  const std::string n = normalized(name);
  for (const Alias& a : kAliases)
    if (n == a.normalizedName) return a.attrName;
  return {};
}

std::optional<ScalarType> integerFieldType(const std::string& n) {
  using T = ScalarType;
  if (n == attr::Intensity || n == attr::PointSourceId || n == attr::Red || n == attr::Green ||
      n == attr::Blue || n == attr::Nir)
    return T::UInt16;
  if (n == attr::ReturnNumber || n == attr::NumberOfReturns || n == attr::Classification ||
      n == attr::Synthetic || n == attr::KeyPoint || n == attr::Withheld || n == attr::Overlap ||
      n == attr::ScannerChannel || n == attr::ScanDirection || n == attr::EdgeOfFlightLine ||
      n == attr::UserData || n == attr::ChangeLabel || n == attr::ChangeClass)
    return T::UInt8;
  if (n == attr::ScanAngle) return T::Int8;  // degrees, as the LAS scan angle rank
  if (n == attr::ClusterId) return T::Int32;
  return std::nullopt;
}

bool fitsExactly(ScalarType t, double v) {
  if (isFloatingPoint(t)) return true;
  if (v != std::floor(v)) return false;
  switch (t) {
    case ScalarType::UInt8: return v >= 0 && v <= 255;
    case ScalarType::Int8: return v >= -128 && v <= 127;
    case ScalarType::UInt16: return v >= 0 && v <= 65535;
    case ScalarType::Int16: return v >= -32768 && v <= 32767;
    case ScalarType::UInt32: return v >= 0 && v <= 4294967295.0;
    case ScalarType::Int32: return v >= -2147483648.0 && v <= 2147483647.0;
    case ScalarType::UInt64: return v >= 0 && v < 18446744073709551616.0;
    case ScalarType::Int64: return v >= -9223372036854775808.0 && v < 9223372036854775808.0;
    default: return true;
  }
}

std::string product(std::uint64_t a, std::uint64_t b) {
  if (b == 0 || a <= std::numeric_limits<std::uint64_t>::max() / b) return std::to_string(a * b);
  const long double p = static_cast<long double>(a) * static_cast<long double>(b);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0Lf", p);
  return buf;
}

Eigen::Vector3d originFor(const Box3d& box) {
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  if (box.empty()) return o;
  for (int d = 0; d < 3; ++d) {
    if (box.min[d] > 0) o[d] = std::floor(box.min[d]);
    else if (box.max[d] < 0) o[d] = std::ceil(box.max[d]);
  }
  return o;
}

void OriginTracker::finish(PointCloud& cloud) const {
  cloud.setOrigin(origin_);
  const Eigen::Vector3d target = originFor(box_);
  if (target != origin_) cloud.rebase(target);
}

}  // namespace dc3dcd::readers
