// Internals of the LAS reader and writer (core/io/las_*.cpp), not part of the io API: the byte
// layout of the public header, VLRs and point records (ASPRS LAS 1.0–1.4 R15), little-endian
// access, the error format, and the parsed, validated header that readLas and inspectLas share.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"

namespace dc3dcd::las {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the LAS code reads and writes records with memcpy: little-endian hosts only");

inline constexpr std::uint64_t kVlrHeaderSize = 54;
inline constexpr std::uint64_t kEvlrHeaderSize = 60;
inline constexpr std::uint64_t kEbDescriptorSize = 192;
inline constexpr const char* kSpecUserId = "LASF_Spec";
inline constexpr const char* kProjectionUserId = "LASF_Projection";
inline constexpr std::uint16_t kExtraBytesRecordId = 4;
inline constexpr std::uint16_t kWaveformDataRecordId = 65535;
inline constexpr std::uint16_t kWktRecordId = 2112;
inline constexpr std::uint16_t kGeoKeyDirectoryRecordId = 34735;
inline constexpr std::uint16_t kGlobalEncodingWaveformInternal = 0x2;
inline constexpr std::uint16_t kGlobalEncodingWaveformExternal = 0x4;
inline constexpr std::uint16_t kGlobalEncodingWkt = 0x10;

// Byte offsets of the public header fields.
namespace at {
inline constexpr int Signature = 0, FileSourceId = 4, GlobalEncoding = 6, Guid = 8,
                     VersionMajor = 24, VersionMinor = 25, SystemId = 26, Software = 58,
                     CreationDay = 90, CreationYear = 92, HeaderSize = 94, OffsetToPoints = 96,
                     NumVlrs = 100, PointFormat = 104, RecordLength = 105, LegacyCount = 107,
                     LegacyByReturn = 111, Scale = 131, Offset = 155,
                     Bounds = 179,  // max x, min x, max y, min y, max z, min z
                     WaveformStart = 227, EvlrStart = 235, NumEvlrs = 243, Count = 247,
                     CountByReturn = 255;
}  // namespace at

int minHeaderSize(int minor);  // 227 (1.0–1.2), 235 (1.3), 375 (1.4)

// Where the standard fields of one point data record format lie.
struct FormatLayout {
  int size = 0;            // minimum record length; surplus bytes are extra bytes
  bool extended = false;   // PF 6–10: 4-bit returns, flag byte, full class byte, int16 angle
  bool gps = false, rgb = false, nir = false, waveform = false;
  int gpsAt = 0, rgbAt = 0, nirAt = 0;
};
bool isKnownPointFormat(int pf);  // 0..10
FormatLayout layoutOf(int pf);
// The standard channels (names from dc3dcd::attr) a record of this layout carries, in order.
std::vector<AttributeInfo> standardAttributes(const FormatLayout& l);

template <class T>
inline T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <class T>
inline void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}
// A zero-padded fixed-size text field, cut at the first NUL.
std::string loadText(const std::uint8_t* p, std::size_t size);
void storeText(std::uint8_t* p, std::size_t size, const std::string& s);

// "<path>: <problem> (field '<field>' at byte <offset>: expected <expected>, found <found>)".
[[noreturn]] void throwFieldError(const std::string& path, const std::string& problem,
                                  const std::string& field, std::uint64_t offset,
                                  const std::string& expected, const std::string& found);
std::string formatDouble(double v);

// EB descriptor data types 1..10 <-> ScalarType (0 = undocumented bytes, 11..30 deprecated arrays).
ScalarType scalarTypeOfEbType(int ebType);
int ebTypeOf(ScalarType t);

// One extra-bytes value per point: an attribute channel stored at `byteOffset` in the record.
struct ExtraField {
  AttributeInfo info;
  int byteOffset = 0;
};

// Owns a FILE* opened for binary reading; reads at absolute offsets.
class InputFile {
 public:
  explicit InputFile(const std::string& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  std::uint64_t size() const { return size_; }
  // Reads exactly `n` bytes at `offset` (the caller has checked they lie inside the file).
  void readAt(std::uint64_t offset, void* out, std::size_t n);
  // Reads `n` bytes from where the last read ended.
  void readNext(void* out, std::size_t n);

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::uint64_t size_ = 0;
};

// The public header, VLRs and EVLRs of one file, validated against the file size and each other.
struct Header {
  SourceHeader source;  // everything a writer needs to reproduce the file (EB VLR excluded)
  int headerSize = 0;
  std::uint64_t offsetToPoints = 0;
  std::uint64_t pointCount = 0;
  bool compressed = false;  // LAZ: only inspectLas gets this far
  Box3d bounds;             // as the header states them
  std::vector<ExtraField> extras;  // documented (EB VLR) and undocumented surplus bytes
  bool extraBytesVlr = false;      // the file had a valid EB VLR (dropped from source.vlrs)
  std::vector<std::string> warnings;
};

// Parses and validates. `allowCompressed`: LAZ headers are accepted (for `info`) instead of
// throwing the "not readable yet" error; their point data is then not checked.
Header readHeader(const std::string& path, InputFile& file, bool allowCompressed);

// "EPSG:<code>" from a GeoKeyDirectory (34735) payload; empty when it names no EPSG code.
std::string crsFromGeoKeys(const std::vector<std::uint8_t>& data);

}  // namespace dc3dcd::las
