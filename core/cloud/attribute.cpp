#include "cloud/attribute.h"

#include <cmath>
#include <limits>

namespace dc3dcd {

std::size_t scalarSize(ScalarType type) {
  return visitScalarType(type, [](auto zero) { return sizeof zero; });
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
  return visitScalarType(info_.type, [&](auto zero) { return double(load<decltype(zero)>(data_.data(), i)); });
}

void AttributeChannel::setRaw(std::size_t i, double v) {
  visitScalarType(info_.type, [&](auto zero) { storeRounded<decltype(zero)>(data_.data(), i, v); });
}

AttributeChannel AttributeChannel::gather(const std::vector<std::uint32_t>& indices) const {
  AttributeChannel out(info_, indices.size());
  const std::size_t s = scalarSize(info_.type);
  for (std::size_t k = 0; k < indices.size(); ++k)
    std::memcpy(out.data_.data() + k * s, data_.data() + std::size_t(indices[k]) * s, s);
  return out;
}

}  // namespace dc3dcd
