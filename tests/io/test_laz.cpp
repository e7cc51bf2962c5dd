// LAZ reading: every LAZ file of the test set decodes to the exact record bytes of its .las twin
// (laz-perf's set), the others to their header counts and bounds; readLas gives the same clouds
// as for the twins.
#include "io/las.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;

TEST_CASE("LAZ: every file with a .las twin decodes to the twin's point records, byte for byte") {
  int twins = 0;
  for (const LazFile& f : lazFiles()) {
    if (f.twin.empty()) continue;
    ++twins;
    const auto mine = lazRecords(f.laz);
    const auto theirs = lasRecords(f.twin);
    CHECK_EQ(mine.size(), theirs.size());
    if (mine.size() != theirs.size()) continue;
    const std::size_t stride = inspectLas(f.laz).pointRecordLength;
    std::size_t firstBad = mine.size();
    for (std::size_t i = 0; i < mine.size() && firstBad == mine.size(); ++i)
      if (mine[i] != theirs[i]) firstBad = i;
    if (firstBad != mine.size())
      test::recordFailure(__FILE__, __LINE__, f.laz + ": point " + std::to_string(firstBad / stride) +
                                                  " differs at record byte " + std::to_string(firstBad % stride));
  }
  CHECK(twins >= 8);
}

TEST_CASE("LAZ: readLas gives the twin's cloud, channel for channel") {
  for (const LazFile& f : lazFiles()) {
    if (f.twin.empty()) continue;
    const PointCloud a = readLas(f.twin), b = readLas(f.laz);
    lastest::checkSameCloud(a, b, lastest::positionTolerance(a, 0.001), f.laz);
    CHECK(b.header().pointFormat == a.header().pointFormat);
  }
}

TEST_CASE("LAZ: files without a twin read with the header's count, inside the header's bounds") {
  for (const LazFile& f : lazFiles()) {
    const CloudInfo info = inspectLas(f.laz);
    CHECK(info.format == FileFormat::Laz);
    const PointCloud c = readLas(f.laz);
    CHECK_EQ(std::uint64_t(c.size()), info.pointCount);
    if (c.size() == 0) continue;
    const Box3d b = lastest::pointBounds(c);
    for (int d = 0; d < 3; ++d) {
      const double tol = std::fabs(info.scale[d]) + 1e-6 * std::fabs(info.bounds.max[d]);
      CHECK(std::fabs(b.min[d] - info.bounds.min[d]) <= tol);
      CHECK(std::fabs(b.max[d] - info.bounds.max[d]) <= tol);
    }
    // The laszip VLR describes the file's encoding, not the data: it is not kept.
    for (const Vlr& v : c.header().vlrs) CHECK(v.userId != "laszip encoded");
  }
}

// COPC writers that leave the laszip VLR's chunk size at 0, or the chunk table out, still list
// every chunk (offset, bytes, points) in the COPC hierarchy: the chunks come from there, with a
// warning, and decode to the same records as through the chunk table.
TEST_CASE("LAZ: COPC with chunk size 0 or without a chunk table reads its chunks from the COPC hierarchy") {
  const std::string copc = lazDir() + "pdal__lone-star.copc.laz";
  const auto good = lastest::readBytes(copc);
  const auto records = lazRecords(copc);
  // The laszip VLR's payload (chunk size at +12) follows its 54-byte header.
  std::size_t vlr = lastest::get<std::uint16_t>(good, 94);
  while (std::string(reinterpret_cast<const char*>(&good[vlr + 2])) != "laszip encoded")
    vlr += 54 + lastest::get<std::uint16_t>(good, vlr + 20);
  const std::size_t points = lastest::get<std::uint32_t>(good, 96);
  for (const std::string variant : {"chunk-size-0", "no-table"}) {
    auto b = good;
    if (variant == "chunk-size-0")
      lastest::put<std::uint32_t>(b, vlr + 54 + 12, 0);
    else
      lastest::put<std::int64_t>(b, points, -1);  // the table's offset never patched
    const std::string path = test::tempDir() + "/copc-" + variant + ".laz";
    lastest::writeBytes(path, b);
    las::InputFile file(path);
    las::Header h = las::readHeader(path, file, true);
    const laz::ChunkPlan plan = laz::planChunks(path, file, h);
    CHECK(!plan.sequential);
    CHECK(plan.chunks.size() > 10);  // octree nodes, of many sizes
    bool warned = false;
    for (const std::string& w : h.warnings) warned = warned || w.find("COPC hierarchy") != std::string::npos;
    CHECK(warned);
    CHECK(lazRecords(path) == records);
    CHECK_EQ(readLas(path).size(), std::size_t(518862));
  }
}
