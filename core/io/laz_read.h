// Where the compressed chunks of a LAZ file lie: the laszip VLR, the chunk table (fixed or
// variable chunk sizes), or, when the table is missing or truncated, chunk after chunk.
#pragma once

#include <string>
#include <vector>

#include "io/las_format.h"
#include "io/laz_format.h"

namespace dc3dcd::laz {

struct Chunk {
  std::uint64_t offset = 0, bytes = 0;  // bytes = 0: unknown (sequential reading)
  std::uint64_t first = 0, points = 0;
};

struct ChunkPlan {
  LaszipVlr vlr;
  std::vector<Chunk> chunks;
  bool sequential = false;     // no usable chunk table: each chunk starts where the last ended
  std::uint64_t dataEnd = 0;   // the compressed points lie before this byte
};

// Parses the laszip VLR (removing it from h.source.vlrs: it describes this file's encoding, not
// the data) and the chunk table. Throws "<path>: ..." on a bad VLR or a lying chunk table; a
// missing or truncated table becomes a warning in h.warnings and a sequential plan.
ChunkPlan planChunks(const std::string& path, las::InputFile& file, las::Header& h);

// Upper bound of one chunk's compressed size, to size the read window in sequential mode.
std::uint64_t maxChunkBytes(std::uint64_t points, int recordLength);

}  // namespace dc3dcd::laz
