// Helpers of the LAZ tests: the LAZ test set, and the raw point records of a LAZ file decoded
// chunk by chunk through the laz:: layer (compared byte for byte with the .las twins).
#pragma once

#include <string>
#include <vector>

#include "io/las_format.h"
#include "io/laz_read.h"
#include "test_las_util.h"

namespace laztest {

inline std::string lazDir() { return dc3dcd::test::sharedDir() + "/data/io/laz/"; }
inline std::string ttpLaz() { return dc3dcd::test::sharedDir() + "/data/real/toronto-ttp/fmt/TTP_2019.laz"; }

// The LAZ files of the test set and their .las twin where one exists ("" otherwise).
struct LazFile {
  std::string laz, twin;
};
inline std::vector<LazFile> lazFiles() {
  std::vector<LazFile> files;
  std::ifstream in(lazDir() + "MANIFEST.tsv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const std::string name = line.substr(0, line.find('\t'));
    if (name.size() < 4 || name.substr(name.size() - 4) != ".laz") continue;
    std::string twin = name.substr(0, name.size() - 4);
    if (twin.size() < 4 || twin.substr(twin.size() - 4) != ".las") twin += ".las";
    std::ifstream probe(lazDir() + twin);
    files.push_back({lazDir() + name, probe ? lazDir() + twin : ""});
  }
  return files;
}

// Every point record of a LAZ file, in file order, as uncompressed LAS bytes.
inline std::vector<std::uint8_t> lazRecords(const std::string& path) {
  dc3dcd::las::InputFile file(path);
  dc3dcd::las::Header h = dc3dcd::las::readHeader(path, file, true);
  const dc3dcd::laz::ChunkPlan plan = dc3dcd::laz::planChunks(path, file, h);
  const std::size_t stride = h.source.pointRecordLength;
  std::vector<std::uint8_t> records(std::size_t(h.pointCount) * stride);
  auto dec = dc3dcd::laz::makeDecoder(plan.vlr, int(stride));
  std::uint64_t offset = plan.chunks.empty() ? 0 : plan.chunks.front().offset;
  for (const dc3dcd::laz::Chunk& c : plan.chunks) {
    const std::uint64_t at = plan.sequential ? offset : c.offset;
    const std::uint64_t size = plan.sequential ? std::min(dc3dcd::laz::maxChunkBytes(c.points, int(stride)), file.size() - at) : c.bytes;
    std::vector<std::uint8_t> in(size);
    file.readAt(at, in.data(), in.size());
    offset = at + dec->decode(in.data(), in.size(), c.points, records.data() + c.first * stride);
  }
  return records;
}

// The point records of an uncompressed LAS file.
inline std::vector<std::uint8_t> lasRecords(const std::string& path) {
  const auto b = lastest::readBytes(path);
  const std::uint32_t offset = lastest::get<std::uint32_t>(b, 96);
  const std::uint16_t length = lastest::get<std::uint16_t>(b, 105);
  const std::uint64_t n = b[25] >= 4 ? lastest::get<std::uint64_t>(b, 247) : lastest::get<std::uint32_t>(b, 107);
  return std::vector<std::uint8_t>(b.begin() + offset, b.begin() + offset + std::ptrdiff_t(n * length));
}

}  // namespace laztest
