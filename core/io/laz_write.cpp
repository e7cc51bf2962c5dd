// LAZ chunk writer (see laz_write.h).
#include "io/laz_write.h"

#include <omp.h>

#include <algorithm>
#include <memory>

#include "io/las_format.h"

namespace dc3dcd::laz {

LaszipVlr writerVlr(int pointFormat, int recordLength) {
  return vlrFor(pointFormat, recordLength - las::layoutOf(pointFormat).size);
}

ChunkWriter::ChunkWriter(std::ostream& out, const LaszipVlr& vlr, int recordLength)
    : out_(out),
      vlr_(vlr),
      stride_(std::size_t(recordLength)),
      chunkPoints_(vlr.chunkSize),
      batchChunks_(std::size_t(2 * std::max(1, omp_get_max_threads()))) {
  tableOffsetAt_ = out_.tellp();
  const std::int64_t placeholder = -1;  // patched in finish()
  out_.write(reinterpret_cast<const char*>(&placeholder), 8);
}

void ChunkWriter::write(const std::uint8_t* records, std::size_t n) {
  const std::size_t batchBytes = batchChunks_ * chunkPoints_ * stride_;
  while (n > 0) {
    const std::size_t take = std::min(n, (batchBytes - pending_.size()) / stride_);
    pending_.insert(pending_.end(), records, records + take * stride_);
    records += take * stride_;
    n -= take;
    if (pending_.size() == batchBytes) flush();
  }
}

void ChunkWriter::flush() {
  const std::size_t points = pending_.size() / stride_;
  const std::size_t chunks = (points + chunkPoints_ - 1) / chunkPoints_;
  std::vector<std::vector<std::uint8_t>> compressed(chunks);
#pragma omp parallel
  {
    std::unique_ptr<ChunkEncoder> enc = makeEncoder(vlr_, int(stride_));
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t first = c * chunkPoints_, m = std::min(chunkPoints_, points - first);
      enc->encode(pending_.data() + first * stride_, m, compressed[c]);
    }
  }
  for (std::size_t c = 0; c < chunks; ++c) {
    out_.write(reinterpret_cast<const char*>(compressed[c].data()), std::streamsize(compressed[c].size()));
    table_.points.push_back(std::min(chunkPoints_, points - c * chunkPoints_));
    table_.bytes.push_back(compressed[c].size());
  }
  pending_.clear();
}

void ChunkWriter::writeChunk(const std::uint8_t* records, std::size_t n) {
  if (!pending_.empty()) flush();
  if (n == 0) return;
  std::vector<std::uint8_t> compressed;
  makeEncoder(vlr_, int(stride_))->encode(records, n, compressed);
  out_.write(reinterpret_cast<const char*>(compressed.data()), std::streamsize(compressed.size()));
  table_.points.push_back(n);
  table_.bytes.push_back(compressed.size());
}

void ChunkWriter::finish() {
  if (!pending_.empty()) flush();
  const std::streamoff tableAt = out_.tellp();
  const std::vector<std::uint8_t> t = encodeChunkTable(table_, vlr_.chunkSize == kVariableChunkSize);
  out_.write(reinterpret_cast<const char*>(t.data()), std::streamsize(t.size()));
  const std::streamoff end = out_.tellp();
  const std::int64_t offset = tableAt;
  out_.seekp(tableOffsetAt_);
  out_.write(reinterpret_cast<const char*>(&offset), 8);
  out_.seekp(end);
}

}  // namespace dc3dcd::laz
