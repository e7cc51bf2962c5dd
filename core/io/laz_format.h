// The LASzip container: the "laszip encoded" VLR (compressor, chunk size, item list), the chunk
// table after the point data, and codecs that turn one chunk's bytes into point records of the
// uncompressed LAS layout and back. Knows nothing of files or channels (laz_read/las_read do).
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace dc3dcd::laz {

inline constexpr const char* kVlrUserId = "laszip encoded";
inline constexpr std::uint16_t kVlrRecordId = 22204;
inline constexpr std::uint32_t kVariableChunkSize = 0xFFFFFFFFu;
inline constexpr std::uint32_t kDefaultChunkSize = 50000;  // LASzip's

enum class Compressor : std::uint16_t { None = 0, Pointwise = 1, PointwiseChunked = 2, LayeredChunked = 3 };
enum ItemType : std::uint16_t {
  Byte = 0, Point10 = 6, GpsTime11 = 7, Rgb12 = 8, Wavepacket13 = 9, Point14 = 10, Rgb14 = 11,
  RgbNir14 = 12, Wavepacket14 = 13, Byte14 = 14
};

struct Item {
  std::uint16_t type = 0, size = 0, version = 0;
};

struct LaszipVlr {
  std::uint16_t compressor = 0, coder = 0;
  std::uint8_t versionMajor = 3, versionMinor = 4;
  std::uint16_t versionRevision = 3;
  std::uint32_t options = 0;
  std::uint32_t chunkSize = kDefaultChunkSize;
  std::int64_t specialEvlrCount = -1, specialEvlrOffset = -1;
  std::vector<Item> items;
};

// Problems with the VLR or the items; the caller adds the file name.
struct FormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

LaszipVlr parseVlr(const std::vector<std::uint8_t>& payload);
std::vector<std::uint8_t> serializeVlr(const LaszipVlr& v);
// The items LASzip writes for a point format with `extraBytes` surplus bytes per record
// (point10 v2 family for formats 0–3, layered point14 v3 for 6–8).
LaszipVlr vlrFor(int pointFormat, int extraBytes);
// Checks that the items are ones we decode and that they add up to the record length.
void checkItems(const LaszipVlr& v, int pointFormat, int recordLength);

// Decodes chunks of one file; one instance per thread (it holds the adaptive models).
class ChunkDecoder {
 public:
  virtual ~ChunkDecoder() = default;
  // `n` records of the file's length from the chunk's bytes; returns the bytes the chunk took
  // (the caller compares them with the chunk table's size). Throws CorruptData when the bytes
  // cannot hold those points (too short, or the arithmetic stream runs past its end).
  virtual std::size_t decode(const std::uint8_t* data, std::size_t size, std::size_t n,
                             std::uint8_t* out) = 0;
};
std::unique_ptr<ChunkDecoder> makeDecoder(const LaszipVlr& v, int recordLength);

class ChunkEncoder {
 public:
  virtual ~ChunkEncoder() = default;
  // Appends the compressed chunk of `n` records to `out`.
  virtual void encode(const std::uint8_t* records, std::size_t n, std::vector<std::uint8_t>& out) = 0;
};
std::unique_ptr<ChunkEncoder> makeEncoder(const LaszipVlr& v, int recordLength);

// Point and byte counts per chunk. The file stores the table after the chunks, arithmetic-coded:
// [u32 version 0][u32 chunk count][coded sizes]; point counts only when chunk size is variable.
struct ChunkTable {
  std::vector<std::uint64_t> points, bytes;
};
ChunkTable decodeChunkTable(const std::uint8_t* data, std::size_t size, std::uint32_t chunks,
                            bool variable, std::uint32_t chunkSize);
std::vector<std::uint8_t> encodeChunkTable(const ChunkTable& t, bool variable);

}  // namespace dc3dcd::laz
