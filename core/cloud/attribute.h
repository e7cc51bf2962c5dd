// A named, typed per-point attribute channel of a PointCloud (structure of arrays). Standard LAS
// fields use the names in dc3dcd::attr; any other name is an extra dimension (LAS extra bytes, PLY
// property). Values are stored raw in their declared type; `scale`/`offset` (LAS extra bytes)
// turn a raw value into its physical value: physical = raw * scale + offset.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "common/error.h"

namespace dc3dcd {

enum class ScalarType : std::uint8_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, UInt64, Int64, Float32, Float64 };

std::size_t scalarSize(ScalarType type);
const char* scalarTypeName(ScalarType type);  // "uint8", "int16", "float32", ...
bool isFloatingPoint(ScalarType type);

template <class T>
constexpr ScalarType scalarTypeOf() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return ScalarType::UInt8;
  else if constexpr (std::is_same_v<T, std::int8_t>) return ScalarType::Int8;
  else if constexpr (std::is_same_v<T, std::uint16_t>) return ScalarType::UInt16;
  else if constexpr (std::is_same_v<T, std::int16_t>) return ScalarType::Int16;
  else if constexpr (std::is_same_v<T, std::uint32_t>) return ScalarType::UInt32;
  else if constexpr (std::is_same_v<T, std::int32_t>) return ScalarType::Int32;
  else if constexpr (std::is_same_v<T, std::uint64_t>) return ScalarType::UInt64;
  else if constexpr (std::is_same_v<T, std::int64_t>) return ScalarType::Int64;
  else if constexpr (std::is_same_v<T, float>) return ScalarType::Float32;
  else {
    static_assert(std::is_same_v<T, double>, "unsupported attribute type");
    return ScalarType::Float64;
  }
}

// The one switch from a run-time ScalarType to its C++ type: returns f(T{}) for the type T that
// `type` names (f takes `auto` and reads the type as decltype of its argument).
template <class F>
decltype(auto) visitScalarType(ScalarType type, F&& f) {
  switch (type) {
    case ScalarType::UInt8: return f(std::uint8_t{});
    case ScalarType::Int8: return f(std::int8_t{});
    case ScalarType::UInt16: return f(std::uint16_t{});
    case ScalarType::Int16: return f(std::int16_t{});
    case ScalarType::UInt32: return f(std::uint32_t{});
    case ScalarType::Int32: return f(std::int32_t{});
    case ScalarType::UInt64: return f(std::uint64_t{});
    case ScalarType::Int64: return f(std::int64_t{});
    case ScalarType::Float32: return f(float{});
    case ScalarType::Float64: break;
  }
  return f(double{});
}

// Names of the standard channels (LAS point record fields). Readers and writers map to these.
namespace attr {
inline constexpr const char* Intensity = "intensity";
inline constexpr const char* ReturnNumber = "return_number";
inline constexpr const char* NumberOfReturns = "number_of_returns";
inline constexpr const char* Classification = "classification";
inline constexpr const char* Synthetic = "synthetic";          // flag bits, uint8 0/1
inline constexpr const char* KeyPoint = "key_point";
inline constexpr const char* Withheld = "withheld";
inline constexpr const char* Overlap = "overlap";
inline constexpr const char* ScannerChannel = "scanner_channel";
inline constexpr const char* ScanDirection = "scan_direction";
inline constexpr const char* EdgeOfFlightLine = "edge_of_flight_line";
inline constexpr const char* ScanAngle = "scan_angle";  // PF 0-5: int8 degrees (rank); PF 6+: int16 in 0.006 deg
inline constexpr const char* UserData = "user_data";
inline constexpr const char* PointSourceId = "point_source_id";
inline constexpr const char* GpsTime = "gps_time";
inline constexpr const char* Red = "red";
inline constexpr const char* Green = "green";
inline constexpr const char* Blue = "blue";
inline constexpr const char* Nir = "nir";
// Per-point results of the method (written as extra dimensions).
inline constexpr const char* ChangeLabel = "label_ch";  // Urb3DCD ground-truth change class
inline constexpr const char* ClusterId = "cluster_id";
inline constexpr const char* ChangeClass = "change_class";
}  // namespace attr

// True for the names above that are LAS point-record fields (not extra bytes).
bool isStandardLasField(const std::string& name);

struct AttributeInfo {
  std::string name;
  ScalarType type = ScalarType::Float32;
  std::string description;
  double scale = 1.0;
  double offset = 0.0;
  std::optional<double> noData;
};

class AttributeChannel {
 public:
  AttributeChannel(AttributeInfo info, std::size_t count);

  const AttributeInfo& info() const { return info_; }
  AttributeInfo& info() { return info_; }
  const std::string& name() const { return info_.name; }
  ScalarType type() const { return info_.type; }
  std::size_t size() const { return data_.size() / scalarSize(info_.type); }
  void resize(std::size_t count) { data_.resize(count * scalarSize(info_.type)); }
  // Capacity without touching memory (readers reserve, advise huge pages, then resize).
  void reserve(std::size_t count) { data_.reserve(count * scalarSize(info_.type)); }

  // Typed access; throws Error if T is not the channel's type.
  template <class T>
  T* data() {
    checkType(scalarTypeOf<T>());
    return reinterpret_cast<T*>(data_.data());
  }
  template <class T>
  const T* data() const {
    checkType(scalarTypeOf<T>());
    return reinterpret_cast<const T*>(data_.data());
  }
  std::byte* bytes() { return data_.data(); }
  const std::byte* bytes() const { return data_.data(); }

  double raw(std::size_t i) const;                   // stored value, as double
  void setRaw(std::size_t i, double value);          // rounds for integer types, clamps to range
  double value(std::size_t i) const { return raw(i) * info_.scale + info_.offset; }  // physical
  void setValue(std::size_t i, double v) { setRaw(i, (v - info_.offset) / info_.scale); }

  // A new channel with the points at `indices`, same info.
  AttributeChannel gather(const std::vector<std::uint32_t>& indices) const;

 private:
  void checkType(ScalarType t) const;
  AttributeInfo info_;
  std::vector<std::byte> data_;
};

}  // namespace dc3dcd
