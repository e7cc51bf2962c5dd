#include "cloud/attribute.h"

#include <cmath>
#include <limits>

namespace dc3dcd {

std::size_t scalarSize(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: case ScalarType::Int8: return 1;
    case ScalarType::UInt16: case ScalarType::Int16: return 2;
    case ScalarType::UInt32: case ScalarType::Int32: case ScalarType::Float32: return 4;
    case ScalarType::UInt64: case ScalarType::Int64: case ScalarType::Float64: return 8;
  }
  return 1;
}

const char* scalarTypeName(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return "uint8";
    case ScalarType::Int8: return "int8";
    case ScalarType::UInt16: return "uint16";
    case ScalarType::Int16: return "int16";
    case ScalarType::UInt32: return "uint32";
    case ScalarType::Int32: return "int32";
    case ScalarType::UInt64: return "uint64";
    case ScalarType::Int64: return "int64";
    case ScalarType::Float32: return "float32";
    case ScalarType::Float64: return "float64";
  }
  return "?";
}

bool isFloatingPoint(ScalarType type) {
  return type == ScalarType::Float32 || type == ScalarType::Float64;
}

bool isStandardLasField(const std::string& n) {
  static const char* names[] = {attr::Intensity, attr::ReturnNumber, attr::NumberOfReturns,
                                attr::Classification, attr::Synthetic, attr::KeyPoint,
                                attr::Withheld, attr::Overlap, attr::ScannerChannel,
                                attr::ScanDirection, attr::EdgeOfFlightLine, attr::ScanAngle,
                                attr::UserData, attr::PointSourceId, attr::GpsTime, attr::Red,
                                attr::Green, attr::Blue, attr::Nir};
  for (const char* s : names)
    if (n == s) return true;
  return false;
}

AttributeChannel::AttributeChannel(AttributeInfo info, std::size_t count)
    : info_(std::move(info)), data_(count * scalarSize(info_.type)) {}

void AttributeChannel::checkType(ScalarType t) const {
  if (t != info_.type)
    throw Error("attribute '" + info_.name + "' is " + scalarTypeName(info_.type) +
                ", accessed as " + scalarTypeName(t));
}

namespace {
template <class T>
T load(const std::byte* p, std::size_t i) {
  T v;
  std::memcpy(&v, p + i * sizeof(T), sizeof(T));
  return v;
}
template <class T>
void storeRounded(std::byte* p, std::size_t i, double v) {
  T out;
  if constexpr (std::is_floating_point_v<T>) {
    out = T(v);
  } else {
    if (!std::isfinite(v)) v = 0;
    v = std::round(v);
    const double lo = double(std::numeric_limits<T>::lowest());
    const double hi = double(std::numeric_limits<T>::max());
    out = v <= lo ? std::numeric_limits<T>::lowest() : v >= hi ? std::numeric_limits<T>::max() : T(v);
  }
  std::memcpy(p + i * sizeof(T), &out, sizeof(T));
}
}  // namespace

double AttributeChannel::raw(std::size_t i) const {
  const std::byte* p = data_.data();
  switch (info_.type) {
    case ScalarType::UInt8: return load<std::uint8_t>(p, i);
    case ScalarType::Int8: return load<std::int8_t>(p, i);
    case ScalarType::UInt16: return load<std::uint16_t>(p, i);
    case ScalarType::Int16: return load<std::int16_t>(p, i);
    case ScalarType::UInt32: return load<std::uint32_t>(p, i);
    case ScalarType::Int32: return load<std::int32_t>(p, i);
    case ScalarType::UInt64: return double(load<std::uint64_t>(p, i));
    case ScalarType::Int64: return double(load<std::int64_t>(p, i));
    case ScalarType::Float32: return load<float>(p, i);
    case ScalarType::Float64: return load<double>(p, i);
  }
  return 0;
}

void AttributeChannel::setRaw(std::size_t i, double v) {
  std::byte* p = data_.data();
  switch (info_.type) {
    case ScalarType::UInt8: storeRounded<std::uint8_t>(p, i, v); break;
    case ScalarType::Int8: storeRounded<std::int8_t>(p, i, v); break;
    case ScalarType::UInt16: storeRounded<std::uint16_t>(p, i, v); break;
    case ScalarType::Int16: storeRounded<std::int16_t>(p, i, v); break;
    case ScalarType::UInt32: storeRounded<std::uint32_t>(p, i, v); break;
    case ScalarType::Int32: storeRounded<std::int32_t>(p, i, v); break;
    case ScalarType::UInt64: storeRounded<std::uint64_t>(p, i, v); break;
    case ScalarType::Int64: storeRounded<std::int64_t>(p, i, v); break;
    case ScalarType::Float32: storeRounded<float>(p, i, v); break;
    case ScalarType::Float64: storeRounded<double>(p, i, v); break;
  }
}

AttributeChannel AttributeChannel::gather(const std::vector<std::uint32_t>& indices) const {
  AttributeChannel out(info_, indices.size());
  const std::size_t s = scalarSize(info_.type);
  for (std::size_t k = 0; k < indices.size(); ++k)
    std::memcpy(out.data_.data() + k * s, data_.data() + std::size_t(indices[k]) * s, s);
  return out;
}

}  // namespace dc3dcd
