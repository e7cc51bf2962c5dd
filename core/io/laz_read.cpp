// Chunk planning of LAZ files (see laz_read.h).
#include "io/laz_read.h"

#include <algorithm>

#include "common/error.h"
#include "io/laz_coder.h"

namespace dc3dcd::laz {
namespace {

// The EVLRs of LAS 1.4 follow the point data (readHeader has validated them).
std::uint64_t dataEndOf(const las::Header& h, las::InputFile& file) {
  if (h.source.versionMinor < 4) return file.size();
  std::uint8_t b[12];
  file.readAt(las::at::EvlrStart, b, 12);
  const auto start = las::load<std::uint64_t>(b);
  const auto count = las::load<std::uint32_t>(b + 8);
  return count > 0 && start >= h.offsetToPoints && start <= file.size() ? start : file.size();
}

// Real LAZ compresses 5-15:1; more than 100:1 means a lying point count (checked before the
// cloud is allocated: a few lying bytes must not become a huge allocation).
void checkPlausible(const std::string& path, std::uint64_t points, int length, std::uint64_t bytes,
                    const std::string& who) {
  const double need = double(points) * double(length);
  if (need > 100.0 * double(bytes) + double(64 << 20))
    throwFileError(path, who + " lies: " + std::to_string(points) + " points of " +
                             std::to_string(length) + " bytes cannot come from " +
                             std::to_string(bytes) + " compressed bytes (more than 100:1)");
}

// Chunks of `size` points (the last one shorter), found one after another.
ChunkPlan sequentialPlan(ChunkPlan plan, std::uint64_t start, std::uint64_t count, std::uint64_t size) {
  plan.sequential = true;
  plan.chunks.clear();
  for (std::uint64_t first = 0; first < count; first += size)
    plan.chunks.push_back({first == 0 ? start : 0, 0, first, std::min(size, count - first)});
  return plan;
}

// COPC (copc.io 1.0): the "copc" info VLR points at the root page of the octree hierarchy, whose
// entries give every node's chunk (offset, bytes, points) or a child page: a variable chunk table
// in other words, and the one COPC readers use. Empty when the file has no info VLR.
std::vector<Chunk> copcChunks(const std::string& path, las::InputFile& file, const las::Header& h) {
  const auto info = std::find_if(h.source.vlrs.begin(), h.source.vlrs.end(), [](const Vlr& v) {
    return v.userId == "copc" && v.recordId == 1 && !v.extended && v.data.size() >= 56;
  });
  if (info == h.source.vlrs.end()) return {};
  const std::uint64_t fileSize = file.size();
  const auto lies = [&](const std::string& why) { throwFileError(path, "COPC hierarchy lies: " + why); };
  std::vector<std::pair<std::uint64_t, std::uint64_t>> pages{
      {las::load<std::uint64_t>(info->data.data() + 40), las::load<std::uint64_t>(info->data.data() + 48)}};
  std::vector<Chunk> chunks;
  std::uint64_t entriesRead = 0;
  for (std::size_t k = 0; k < pages.size(); ++k) {
    const auto [at, size] = pages[k];
    if (size % 32 != 0 || at > fileSize || size > fileSize - at)
      lies("page " + std::to_string(k) + " of " + std::to_string(size) + " bytes at byte " + std::to_string(at) +
           " (a page is whole 32-byte entries inside the file)");
    entriesRead += size / 32;
    if (entriesRead > fileSize / 32) lies("more entries than the file can hold (a page listed twice?)");
    std::vector<std::uint8_t> page(static_cast<std::size_t>(size));
    file.readAt(at, page.data(), page.size());
    for (std::size_t e = 0; e < page.size(); e += 32) {
      const std::uint64_t offset = las::load<std::uint64_t>(&page[e + 16]);
      const std::int32_t bytes = las::load<std::int32_t>(&page[e + 24]);
      const std::int32_t points = las::load<std::int32_t>(&page[e + 28]);
      if (points == -1) {
        pages.push_back({offset, std::uint64_t(std::uint32_t(bytes))});
      } else if (points > 0 && bytes > 0) {
        chunks.push_back({offset, std::uint64_t(bytes), 0, std::uint64_t(points)});
      } else if (points < 0 || bytes < 0) {
        lies("an entry of " + std::to_string(points) + " points in " + std::to_string(bytes) + " bytes");
      }
    }
  }
  std::sort(chunks.begin(), chunks.end(), [](const Chunk& a, const Chunk& b) { return a.offset < b.offset; });
  std::uint64_t first = 0;
  for (Chunk& c : chunks) {
    c.first = first;
    first += c.points;
  }
  if (first != h.pointCount)
    lies("its chunks hold " + std::to_string(first) + " points, the header says " + std::to_string(h.pointCount));
  return chunks;
}

}  // namespace

std::uint64_t maxChunkBytes(std::uint64_t points, int recordLength) {
  // Incompressible data costs at most a little over its raw size (models start uniform).
  return points * std::uint64_t(recordLength) * 2 + 4096;
}

ChunkPlan planChunks(const std::string& path, las::InputFile& file, las::Header& h) {
  ChunkPlan plan;
  auto& vlrs = h.source.vlrs;
  auto it = std::find_if(vlrs.begin(), vlrs.end(), [](const Vlr& v) {
    return v.userId == kVlrUserId && v.recordId == kVlrRecordId && !v.extended;
  });
  if (it == vlrs.end())
    throwFileError(path, "compressed point format bit set but no laszip VLR (\"laszip encoded\" "
                         "22204): not a LAZ file LASzip could write");
  try {
    plan.vlr = parseVlr(it->data);
    checkItems(plan.vlr, h.source.pointFormat, h.source.pointRecordLength);
    makeDecoder(plan.vlr, h.source.pointRecordLength);  // refuses what we cannot decode, up front
  } catch (const FormatError& e) {
    throwFileError(path, e.what());
  }
  vlrs.erase(it);

  const std::uint64_t n = h.pointCount, fileSize = file.size();
  plan.dataEnd = dataEndOf(h, file);
  const int length = h.source.pointRecordLength;
  const std::uint32_t chunkSize = plan.vlr.chunkSize;
  const bool variable = chunkSize == kVariableChunkSize;
  if (n == 0) return plan;
  if (plan.vlr.compressor == std::uint16_t(Compressor::Pointwise)) {  // one stream, no table
    checkPlausible(path, n, length, plan.dataEnd - h.offsetToPoints, "the header's point count");
    return sequentialPlan(plan, h.offsetToPoints, n, n);
  }
  // Chunks must tile the point data from `start` to the table (or to `end`): no gap, no overlap.
  const auto checkTiling = [&](const std::vector<Chunk>& chunks, std::uint64_t from, std::uint64_t end,
                               const std::string& who) {
    std::uint64_t offset = from;
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      const Chunk& c = chunks[i];
      if (c.offset != offset || c.bytes > end - std::min(end, offset))
        throwFileError(path, who + " lies about chunk " + std::to_string(i) + ": " + std::to_string(c.points) +
                                 " points in " + std::to_string(c.bytes) + " bytes from byte " +
                                 std::to_string(c.offset) + " (expected from byte " + std::to_string(offset) +
                                 ", the point data end at byte " + std::to_string(end) + ")");
      offset += c.bytes;
    }
  };
  const std::uint64_t start = h.offsetToPoints + 8;  // after the chunk table's offset
  // COPC writers that leave the chunk size 0 (or the table out) still list every chunk in the
  // COPC hierarchy, which is what COPC readers (copc.js with laz-perf, PDAL) go by.
  const auto fromCopc = [&](const std::string& why) -> bool {
    std::vector<Chunk> chunks = copcChunks(path, file, h);
    if (chunks.empty()) return false;
    checkTiling(chunks, start, plan.dataEnd, "COPC hierarchy");
    checkPlausible(path, n, length, plan.dataEnd - start, "the COPC hierarchy");
    h.warnings.push_back(why + "; the chunks are those of the COPC hierarchy");
    plan.chunks = std::move(chunks);
    return true;
  };
  if (chunkSize == 0) {
    if (fromCopc("laszip VLR: chunk size 0")) return plan;
    throwFileError(path, "laszip VLR: chunk size 0 (neither fixed nor variable, and no COPC hierarchy "
                         "lists the chunks)");
  }

  if (start > plan.dataEnd)
    throwFileError(path, "LAZ point data truncated: no room for the chunk table offset at byte " +
                             std::to_string(h.offsetToPoints));
  std::int64_t tableAt = 0;
  file.readAt(h.offsetToPoints, &tableAt, 8);
  if ((tableAt == -1 || tableAt == 0) && fileSize >= start + 8)  // a writer that could not seek back puts it last
    file.readAt(fileSize - 8, &tableAt, 8);
  const auto fallBack = [&](const std::string& why) {
    if (variable && fromCopc("LAZ chunk table " + why)) return plan;
    if (variable)
      throwFileError(path, "LAZ chunk table " + why + ", and with variable chunk sizes the chunks "
                           "cannot be found without it");
    h.warnings.push_back("LAZ chunk table " + why + "; reading the chunks one after another");
    const std::uint64_t room = plan.dataEnd - start;
    checkPlausible(path, n, length, room, "the header's point count");
    if ((n + chunkSize - 1) / chunkSize > room / std::uint64_t(length) + 1)
      throwFileError(path, "laszip VLR: chunk size " + std::to_string(chunkSize) + " gives more "
                           "chunks than the " + std::to_string(room) + " bytes of point data hold");
    return sequentialPlan(plan, start, n, chunkSize);
  };
  if (tableAt < std::int64_t(start) || std::uint64_t(tableAt) + 8 > fileSize)
    return fallBack("missing (its offset " + std::to_string(tableAt) + " lies outside the file)");
  std::uint32_t head[2];
  file.readAt(std::uint64_t(tableAt), head, 8);
  if (head[0] != 0)
    return fallBack("unreadable (version " + std::to_string(head[0]) + ", expected 0)");
  const std::uint64_t chunks = head[1];
  const std::uint64_t room = std::uint64_t(tableAt) - start;
  // Every chunk holds at least one raw point: a count beyond that is a lie, caught before any
  // allocation of its size.
  if (chunks > room / std::uint64_t(length) || chunks > n || chunks == 0)
    throwFileError(path, "LAZ chunk table lies: " + std::to_string(chunks) + " chunks for " +
                             std::to_string(n) + " points in " + std::to_string(room) + " bytes");
  if (!variable && chunks != (n + chunkSize - 1) / chunkSize)
    throwFileError(path, "LAZ chunk table lies: " + std::to_string(chunks) + " chunks of " +
                             std::to_string(chunkSize) + " points for the header's " +
                             std::to_string(n) + " points");
  std::vector<std::uint8_t> table(std::size_t(std::min<std::uint64_t>(fileSize - std::uint64_t(tableAt) - 8, chunks * 16 + 64)));
  file.readAt(std::uint64_t(tableAt) + 8, table.data(), table.size());
  ChunkTable t;
  try {
    t = decodeChunkTable(table.data(), table.size(), std::uint32_t(chunks), variable, chunkSize);
  } catch (const CorruptData& e) {
    return fallBack(std::string("truncated (") + e.what() + ")");
  }
  std::uint64_t offset = start, first = 0;
  for (std::uint64_t i = 0; i < chunks; ++i) {
    const std::uint64_t points = variable ? t.points[i] : std::min<std::uint64_t>(chunkSize, n - first);
    const std::uint64_t bytes = t.bytes[i];
    if (offset + bytes > std::uint64_t(tableAt) || points == 0 || first + points > n)
      throwFileError(path, "LAZ chunk table lies about chunk " + std::to_string(i) + ": " +
                               std::to_string(points) + " points in " + std::to_string(bytes) +
                               " bytes from byte " + std::to_string(offset) +
                               " (the chunk table starts at byte " + std::to_string(tableAt) +
                               ", " + std::to_string(n - first) + " points remain)");
    plan.chunks.push_back({offset, bytes, first, points});
    offset += bytes;
    first += points;
  }
  if (first != n)
    throwFileError(path, "LAZ chunk table lies: its " + std::to_string(chunks) + " chunks hold " +
                             std::to_string(first) + " points, the header says " + std::to_string(n));
  checkPlausible(path, n, length, std::uint64_t(tableAt) - start, "the LAZ chunk table");
  return plan;
}

}  // namespace dc3dcd::laz
