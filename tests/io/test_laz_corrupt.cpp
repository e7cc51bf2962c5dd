// Corrupt LAZ files made from valid ones: a flipped byte in a chunk, a truncated file, a lying
// chunk table, layer sizes or point count, unknown compressors and items. Each gives one
// dc3dcd::Error line naming the file (and the chunk where one is to blame), or, for a missing
// chunk table, a warning and the points that are valid; never a crash, a hang or a huge
// allocation (the address space is capped at 2 GiB here, as in test_las_corrupt.cpp).

#include "common/log.h"
#include "common/rng.h"
#include "io/laz_coder.h"
#include "io/las.h"
#include "test_laz_util.h"

using namespace dc3dcd;
using namespace laztest;
using lastest::get;
using lastest::put;

namespace {

const lastest::AddressSpaceCap g_cap;

const std::string kPointwise = "lazperf__autzen_trim.laz";  // PF3, 110,000 points, 3 chunks
const std::string kLayered = "pdal__lone-star.copc.laz";   // PF6, variable chunks

std::vector<std::uint8_t> bytesOf(const std::string& name) { return lastest::readBytes(lazDir() + name); }

std::string variant(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = test::tempDir() + "/" + name + ".laz";
  lastest::writeBytes(path, bytes);
  return path;
}

// readLas throws an Error of one line naming the path and every needle.
void expectError(const std::string& path, std::initializer_list<std::string> needles, int line) {
  try {
    readLas(path);
    test::recordFailure(__FILE__, line, path + ": no error");
  } catch (const Error& e) {
    const std::string m = e.what();
    bool ok = m.rfind(path + ": ", 0) == 0 && m.find('\n') == std::string::npos;
    for (const std::string& n : needles) ok = ok && m.find(n) != std::string::npos;
    if (!ok) test::recordFailure(__FILE__, line, "message \"" + m + "\" lacks the path or an expected word");
  } catch (const std::exception& e) {
    test::recordFailure(__FILE__, line, path + ": not a dc3dcd::Error: " + e.what());
  }
}
#define EXPECT_ERROR(path, ...) expectError(path, {__VA_ARGS__}, __LINE__)

// Where the laszip VLR's payload starts.
std::size_t laszipVlrAt(const std::vector<std::uint8_t>& b) {
  std::size_t at = get<std::uint16_t>(b, 94);
  const std::uint32_t count = get<std::uint32_t>(b, 100);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string user(reinterpret_cast<const char*>(&b[at + 2]));
    if (user == laz::kVlrUserId) return at + 54;
    at += 54 + get<std::uint16_t>(b, at + 20);
  }
  return 0;
}

laz::ChunkPlan planOf(const std::string& path) {
  las::InputFile file(path);
  las::Header h = las::readHeader(path, file, true);
  return laz::planChunks(path, file, h);
}

// Warnings logged while `f` runs.
template <class F>
std::vector<std::string> warningsOf(F&& f) {
  std::vector<std::string> w;
  setLogSink([&](LogLevel level, const std::string& m) {
    if (level == LogLevel::Warning) w.push_back(m);
  });
  f();
  setLogSink(nullptr);
  return w;
}

}  // namespace

TEST_CASE("LAZ corrupt: a flipped byte inside a chunk names the file and the chunk") {
  const std::string good = lazDir() + kPointwise;
  const laz::ChunkPlan plan = planOf(good);
  REQUIRE(plan.chunks.size() == 3);
  for (std::size_t chunk = 0; chunk < 3; ++chunk) {
    const laz::Chunk& c = plan.chunks[chunk];
    for (const double where : {0.3, 0.7}) {
      auto b = bytesOf(kPointwise);
      const std::size_t at = std::size_t(c.offset + 40 + (c.bytes - 60) * where);  // past the raw point
      b[at] ^= 0x5A;
      EXPECT_ERROR(variant("flip" + std::to_string(at), b), "LAZ chunk " + std::to_string(chunk), "corrupt");
    }
  }
  // Layered: each layer's stream must end at its size.
  const laz::ChunkPlan layered = planOf(lazDir() + kLayered);
  auto b = bytesOf(kLayered);
  const laz::Chunk& c = layered.chunks[2];
  b[std::size_t(c.offset + c.bytes / 2)] ^= 0x01;
  EXPECT_ERROR(variant("flip-layered", b), "LAZ chunk 2", "corrupt");
}

TEST_CASE("LAZ corrupt: a lying layer size or chunk table") {
  {
    const laz::ChunkPlan layered = planOf(lazDir() + kLayered);
    auto b = bytesOf(kLayered);
    const laz::Chunk& c = layered.chunks[1];
    const std::size_t sizes = std::size_t(c.offset) + 30 + 4;  // raw PF6 point, point count
    put<std::uint32_t>(b, sizes + 4, 0x7FFFFFFF);               // the Z layer
    EXPECT_ERROR(variant("layer-size", b), "LAZ chunk 1", "layers need");
    b = bytesOf(kLayered);
    put<std::uint32_t>(b, sizes - 4, 7);  // the chunk's own point count
    EXPECT_ERROR(variant("layer-count", b), "LAZ chunk 1", "says it holds 7 points");
  }
  const auto good = bytesOf(kPointwise);
  const std::size_t points = get<std::uint32_t>(good, 96);
  const auto tableAt = std::size_t(get<std::int64_t>(good, points));
  {
    auto b = good;
    put<std::uint32_t>(b, tableAt + 4, 0xFFFFFFFFu);  // chunk count
    EXPECT_ERROR(variant("chunks-huge", b), "chunk table lies", "4294967295 chunks");
  }
  {
    auto b = good;
    put<std::uint32_t>(b, tableAt + 4, 2);  // one chunk short of the header's count
    EXPECT_ERROR(variant("chunks-short", b), "chunk table lies", "2 chunks of 50000 points");
  }
  {
    auto b = good;
    put<std::uint32_t>(b, 107, 110001);  // header count: the last chunk cannot hold one more
    EXPECT_ERROR(variant("count-plus-one", b), "LAZ chunk 2", "corrupt");
    put<std::uint32_t>(b, 107, 160001);
    EXPECT_ERROR(variant("count-chunk-more", b), "chunk table lies", "3 chunks of 50000 points");
    put<std::uint32_t>(b, 107, 0xFFFFFFFFu);
    EXPECT_ERROR(variant("count-huge", b), "lies");
  }
}

TEST_CASE("LAZ corrupt: missing or truncated chunk table: sequential reading with a warning") {
  setLogLevel(LogLevel::Warning);
  const auto good = bytesOf(kPointwise);
  const PointCloud ref = readLas(lazDir() + kPointwise);
  const std::size_t points = get<std::uint32_t>(good, 96);
  const auto tableAt = std::size_t(get<std::int64_t>(good, points));
  {
    auto b = good;
    put<std::int64_t>(b, points, std::int64_t(good.size()) + 1000);  // offset outside the file
    const std::string p = variant("table-missing", b);
    PointCloud c;
    const auto w = warningsOf([&] { c = readLas(p); });
    CHECK(!w.empty() && w.front().find("chunk table missing") != std::string::npos);
    lastest::checkSameCloud(ref, c, 0.0, "table-missing");
  }
  {
    std::vector<std::uint8_t> b(good.begin(), good.begin() + long(tableAt) + 9);  // table cut
    const std::string p = variant("table-cut", b);
    PointCloud c;
    const auto w = warningsOf([&] { c = readLas(p); });
    CHECK(!w.empty());
    CHECK_EQ(c.size(), ref.size());
  }
  {
    // Cut inside chunk 2: chunks 0 and 1 are kept, with a warning naming chunk 2.
    const laz::ChunkPlan plan = planOf(lazDir() + kPointwise);
    std::vector<std::uint8_t> b(good.begin(), good.begin() + long(plan.chunks[2].offset + 500));
    const std::string p = variant("cut-chunk2", b);
    PointCloud c;
    const auto w = warningsOf([&] { c = readLas(p); });
    CHECK_EQ(c.size(), std::size_t(100000));
    bool named = false;
    for (const std::string& m : w) named = named || m.find("LAZ chunk 2") != std::string::npos;
    CHECK(named);
    const std::vector<std::uint32_t> first = [] {
      std::vector<std::uint32_t> v(100000);
      for (std::uint32_t i = 0; i < v.size(); ++i) v[i] = i;
      return v;
    }();
    lastest::checkSameCloud(ref.subset(first), c, 1e-6, "cut-chunk2");
  }
}

TEST_CASE("LAZ corrupt: unknown compressor, coder, item type or version; no laszip VLR") {
  const auto good = bytesOf(kPointwise);
  const std::size_t vlr = laszipVlrAt(good);
  REQUIRE(vlr != 0);
  auto b = good;
  put<std::uint16_t>(b, vlr, 7);
  EXPECT_ERROR(variant("compressor", b), "unknown compressor 7");
  b = good;
  put<std::uint16_t>(b, vlr + 2, 1);
  EXPECT_ERROR(variant("coder", b), "unknown coder 1");
  b = good;
  put<std::uint16_t>(b, vlr + 34 + 4, 1);  // POINT10 version 1
  EXPECT_ERROR(variant("item-version", b), "unsupported LAZ item POINT10 version 1");
  b = good;
  put<std::uint16_t>(b, vlr + 34 + 6, 9);  // the second item becomes WAVEPACKET13
  EXPECT_ERROR(variant("item-type", b), "unsupported LAZ item WAVEPACKET13");
  b = good;
  put<std::uint16_t>(b, vlr + 34 + 8, 7);  // GPSTIME11 of 7 bytes: items no longer add up
  EXPECT_ERROR(variant("item-size", b), "unsupported LAZ item GPSTIME11");
  b = good;
  b[vlr - 54 + 2] = 'X';  // the VLR's user id
  EXPECT_ERROR(variant("no-vlr", b), "no laszip VLR");
}

// The three inputs libFuzzer found (tests/fuzz/regressions/fuzz_laz/layered-*, from
// ../shared/data/fuzz/laz): PF6-8 files without a chunk table, so read chunk after chunk, where a
// layer's stream starts FF FF FF FF. That start breaks the decoder's value < length invariant: the
// table look-up of the next symbol ran off the model (heap overflow, a read of freed memory) and
// length could reach 0 (renormalisation spun for ever). Now: one error naming the file and chunk.
TEST_CASE("LAZ corrupt: the fuzz_laz inputs end in one error naming the file and the chunk") {
  setLogLevel(LogLevel::Error);
  const std::string dir = test::sourceDir() + "/tests/fuzz/regressions/fuzz_laz/";
  for (const char* name : {"layered-extra-overflow", "layered-extra-overflow-2", "layered-extra-use-after-free"}) {
    const std::string path = variant(name, lastest::readBytes(dir + name));
    EXPECT_ERROR(path, "LAZ chunk ", "read in sequence", "starts with FF FF FF FF", "corrupt");
  }
}

TEST_CASE("LAZ coder: a stream starting FF FF FF FF is refused; any other bytes decode inside the models") {
  const std::vector<std::uint8_t> ff = {0xFF, 0xFF, 0xFF, 0xFF, 0x12};
  laz::Decoder dec;
  CHECK_THROWS_WITH(dec.init(ff.data(), ff.data() + ff.size()), "FF FF FF FF");
  // Random streams (runs of FF bytes among them) through models of every table shape: each symbol
  // lies in its alphabet, the stream never stalls (ASan/UBSan check the look-ups in CI).
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> bytes(64 + uniformIndex(rng, 512));
    for (auto& b : bytes) b = uniformIndex(rng, 4) == 0 ? 0xFF : std::uint8_t(rng());
    bytes[0] = 0x7F;  // any start but FF FF FF FF
    laz::Decoder d;
    d.init(bytes.data(), bytes.data() + bytes.size());
    std::vector<laz::SymbolModel> models;
    for (const std::uint32_t symbols : {2u, 3u, 16u, 17u, 33u, 256u, 2048u}) models.emplace_back(symbols, true);
    laz::BitModel bit;
    laz::IntegerCodec ic(32, 1);
    ic.initDecoding();
    bool inside = true;
    for (int i = 0; i < 2000 && d.overrun() < 64; ++i) {
      laz::SymbolModel& m = models[std::size_t(i) % models.size()];
      inside = inside && d.decodeSymbol(m) < m.symbols() && d.decodeBit(bit) < 2;
      d.readBits(23);  // may give 2^23 on such bytes (as LASzip's): harmless, only OR-ed in
      ic.decode(d, std::int32_t(rng()));
    }
    CHECK(inside);
  }
}

// A layered chunk whose first layer (returns and x/y) is empty cannot hold more than its raw first
// point. Before, the layer's decoder was simply not started, so it kept reading the previous
// chunk's buffer, freed or reused since.
TEST_CASE("LAZ corrupt: an empty first layer is refused, not decoded from the previous chunk's bytes") {
  const laz::ChunkPlan plan = planOf(lazDir() + kLayered);
  REQUIRE(plan.chunks.size() > 2);
  auto b = bytesOf(kLayered);
  const laz::Chunk& c0 = plan.chunks[0];
  const laz::Chunk& c1 = plan.chunks[1];
  put<std::uint32_t>(b, std::size_t(c1.offset) + 30 + 4, 0);  // chunk 1's XY layer size
  EXPECT_ERROR(variant("xy-empty", b), "LAZ chunk 1", "first layer", "is empty");
  // Through the codec: chunk 0 from a buffer that is freed, then chunk 1 from another.
  auto dec = laz::makeDecoder(plan.vlr, 30);
  std::vector<std::uint8_t> out(std::size_t(std::max(c0.points, c1.points)) * 30);
  {
    std::vector<std::uint8_t> in(b.begin() + long(c0.offset), b.begin() + long(c0.offset + c0.bytes));
    CHECK_EQ(dec->decode(in.data(), in.size(), std::size_t(c0.points), out.data()), in.size());
  }
  std::vector<std::uint8_t> in(b.begin() + long(c1.offset), b.begin() + long(c1.offset + c1.bytes));
  CHECK_THROWS_WITH(dec->decode(in.data(), in.size(), std::size_t(c1.points), out.data()), "first layer");
}

TEST_CASE("LAZ corrupt: a COPC hierarchy that lies about its chunks") {
  auto good = bytesOf(kLayered);
  const std::size_t vlr = laszipVlrAt(good);
  put<std::uint32_t>(good, vlr + 12, 0);  // chunk size 0: the chunks come from the hierarchy
  // The root page (its offset in the copc info VLR at byte 375 + 54 + 40).
  const auto root = std::size_t(get<std::uint64_t>(good, 375 + 54 + 40));
  {
    auto b = good;
    put<std::int32_t>(b, root + 28, get<std::int32_t>(b, root + 28) + 1);  // one point too many
    EXPECT_ERROR(variant("copc-count", b), "COPC hierarchy lies", "the header says 518862");
  }
  {
    auto b = good;
    put<std::int32_t>(b, root + 24, get<std::int32_t>(b, root + 24) - 1);  // a byte short: a gap
    EXPECT_ERROR(variant("copc-gap", b), "COPC hierarchy lies about chunk");
  }
  {
    auto b = good;
    put<std::uint64_t>(b, 375 + 54 + 48, 1u << 30);  // a root page past the end of the file
    EXPECT_ERROR(variant("copc-page", b), "COPC hierarchy lies", "page 0");
  }
}
