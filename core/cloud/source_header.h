// What the file a cloud came from said about itself, kept so that writing the cloud back can
// reproduce it (LAS version, point format, scale/offset, VLRs with the CRS, PLY element name, ...).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dc3dcd {

// A LAS variable-length record (or extended VLR, stored after the points in LAS 1.3+).
struct Vlr {
  std::string userId;          // 16 bytes in the file, zero-padded
  std::uint16_t recordId = 0;
  std::string description;     // 32 bytes in the file
  std::vector<std::uint8_t> data;
  bool extended = false;       // EVLR (64-bit length, after the point records)
};

struct SourceHeader {
  std::string format;          // "LAS", "PLY", "XYZ"; empty for a cloud made in memory
  // LAS
  int versionMajor = 0, versionMinor = 0;
  int pointFormat = -1;
  int pointRecordLength = 0;
  std::array<double, 3> scale{0.01, 0.01, 0.01};
  std::array<double, 3> offset{0, 0, 0};
  bool hasScaleOffset = false;  // scale/offset above come from a file
  std::uint16_t fileSourceId = 0;
  std::uint16_t globalEncoding = 0;
  std::array<std::uint8_t, 16> projectGuid{};
  std::string systemIdentifier, generatingSoftware;
  std::uint16_t creationDayOfYear = 0, creationYear = 0;
  // VLRs and EVLRs other than the extra-bytes descriptor (which writers regenerate from the
  // attribute channels, so it is never duplicated or stale).
  std::vector<Vlr> vlrs;
  // The coordinate reference system, as the file gave it: WKT, or a summary of GeoTIFF keys
  // ("EPSG:26917"). Empty when the file says nothing.
  std::string crs;
  // PLY
  std::string plyElement;      // "vertex" or "params" (Urb3DCD)
  std::string plyStorage;      // "ascii", "binary_little_endian", "binary_big_endian"
};

}  // namespace dc3dcd
