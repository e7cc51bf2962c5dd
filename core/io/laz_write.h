// Writes point records as LASzip chunks (50,000 points each, like LASzip) to a stream positioned
// at the point data: the chunk table offset, the chunks, then the chunk table. Chunks are
// compressed in parallel a batch at a time; the output is the same whatever the thread count.
#pragma once

#include <cstdint>
#include <ostream>
#include <vector>

#include "io/laz_format.h"

namespace dc3dcd::laz {

class ChunkWriter {
 public:
  ChunkWriter(std::ostream& out, const LaszipVlr& vlr, int recordLength);
  // Appends `n` records (buffered until a batch of chunks is full).
  void write(const std::uint8_t* records, std::size_t n);
  // With variable chunk sizes (the VLR's chunk size kVariableChunkSize, as COPC writes them):
  // `n` records as one chunk of their own, after what is buffered.
  void writeChunk(const std::uint8_t* records, std::size_t n);
  // Writes what is buffered and the chunk table, patches the table's offset; the stream is left
  // at the end of the table (where LAS 1.4 EVLRs go).
  void finish();

 private:
  void flush();
  std::ostream& out_;
  LaszipVlr vlr_;
  std::size_t stride_, chunkPoints_, batchChunks_;
  std::streamoff tableOffsetAt_;
  std::vector<std::uint8_t> pending_;  // records of whole chunks not yet compressed
  ChunkTable table_;
};

// The laszip VLR's payload for records of `pointFormat` with `recordLength` bytes.
LaszipVlr writerVlr(int pointFormat, int recordLength);

}  // namespace dc3dcd::laz
