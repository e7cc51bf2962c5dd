// LasPartsWriter: a cloud written in parts, each part's points at their places in the file, is the
// file writeLas writes of the whole cloud, byte for byte, as LAS and as LAZ; a part that does not
// fit the plan, a point written twice or left out, or content that would have chosen another
// format is refused at once or at commit, and leaves no file.
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/error.h"
#include "common/log.h"
#include "common/rng.h"
#include "io/cloud_io.h"
#include "io/las.h"
#include "io_manifest.h"
#include "test_laz_util.h"

using namespace dc3dcd;

namespace {

std::string tmp(const std::string& name) { return test::tempDir() + "/parts-" + name; }

std::string bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The points cut into `parts` parts of scattered places (a seeded shuffle, each part's places
// ascending, as cells of a tile are), then written part by part.
std::string writeInParts(const PointCloud& c, std::size_t parts, const std::string& path, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::vector<std::uint32_t>> at(parts);
  for (std::uint32_t i = 0; i < c.size(); ++i) at[uniformIndex(rng, parts)].push_back(i);
  LasContent planned;
  for (const auto& a : at) planned.merge(LasContent::of(c.subset(a)));
  std::size_t first = 0;
  while (first + 1 < parts && at[first].empty()) ++first;
  LasPartsWriter writer(c.subset(at[first]), planned, path);
  for (std::size_t p = parts; p-- > 0;) writer.write(c.subset(at[p]), at[p]);  // any order of parts
  writer.commit();
  return bytesOf(path);
}

// Both ways, as .las and .laz: the same bytes.
void checkSameAsWhole(const PointCloud& c, const std::string& name, std::size_t parts) {
  for (const std::string ext : {".las", ".laz"}) {
    const std::string whole = tmp(name + "-whole" + ext), split = tmp(name + "-parts" + ext);
    writeLas(c, whole);
    const std::string a = bytesOf(whole), b = writeInParts(c, parts, split, 11);
    if (a != b) {
      std::size_t i = 0;
      while (i < std::min(a.size(), b.size()) && a[i] == b[i]) ++i;
      test::recordFailure(__FILE__, __LINE__, name + ext + ": written in parts differs at byte " + std::to_string(i) +
                                                  " of " + std::to_string(a.size()) + " (" + std::to_string(b.size()) + ")");
    }
  }
}

}  // namespace

TEST_CASE("LAS parts: every LAS file of other software, with extra channels, written in parts is writeLas's file") {
  setLogLevel(LogLevel::Error);
  int files = 0;
  for (const iotest::ManifestRow& row : iotest::manifest("LAS")) {
    PointCloud c = readCloud(iotest::ioDir() + row.at("file"));
    if (c.size() < 3) continue;
    // Extra channels as predict adds them: their VLR ranges are the parts' merged.
    std::vector<float> margin(c.size());
    std::vector<std::uint16_t> cluster(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) margin[i] = float(i % 97) * 0.25f - 3.0f, cluster[i] = std::uint16_t(i * 7919 % 1000);
    c.add("cluster_margin", margin, "test");
    c.add("cluster_id", cluster, "test");
    checkSameAsWhole(c, row.at("file"), 5);
    ++files;
  }
  CHECK(files >= 20);
}

TEST_CASE("LAS parts: the LAZ test set and a one-point and one-part cloud") {
  setLogLevel(LogLevel::Error);
  int k = 0;
  for (const laztest::LazFile& f : laztest::lazFiles()) {
    if (k >= 12) break;  // the point formats are covered; the rest only repeats them
    checkSameAsWhole(readLas(f.laz), "laz" + std::to_string(k++), 7);
  }
  CHECK(k >= 8);
  const PointCloud c = readLas(laztest::lazFiles().front().laz);
  checkSameAsWhole(c.subset({0}), "one-point", 1);
  checkSameAsWhole(c, "one-part", 1);
}

TEST_CASE("LAS parts: a point twice, a point left out, another layout or a wrong plan leave no file") {
  setLogLevel(LogLevel::Error);
  std::string legacy;  // a file of point format 0-5: classes up to 31
  for (const laztest::LazFile& f : laztest::lazFiles())
    if (legacy.empty() && inspectLas(f.laz).pointFormat < 6) legacy = f.laz;
  REQUIRE(!legacy.empty());
  const PointCloud c = readLas(legacy).subset({0, 1, 2, 3, 4, 5});
  const LasContent planned = LasContent::of(c);
  const std::string path = tmp("refused.las");
  std::filesystem::remove(path);
  {
    LasPartsWriter w(c, planned, path);
    w.write(c.subset({0, 1}), {0, 1});
    CHECK_THROWS_WITH(w.write(c.subset({1}), {1}), "written twice");
  }
  {
    LasPartsWriter w(c, planned, path);
    w.write(c.subset({0, 1, 2}), {0, 1, 2});
    CHECK_THROWS_WITH(w.commit(), "3 of its 6 points written");
  }
  {
    LasPartsWriter w(c, planned, path);
    PointCloud other = c.subset({0});
    other.add("extra", std::vector<float>{1.0f}, "test");
    CHECK_THROWS_WITH(w.write(other, {0}), "differs in channels");
  }
  {
    // Planned for classes below 32 (point format 1): a part with class 40 needs format 6.
    PointCloud odd = c;
    odd.attribute(attr::Classification).data<std::uint8_t>()[3] = 40;
    LasPartsWriter w(odd, planned, path);
    w.write(odd.subset({0, 1, 2, 3, 4, 5}), {0, 1, 2, 3, 4, 5});
    CHECK_THROWS_WITH(w.commit(), "differ from those planned");
  }
  CHECK(!std::filesystem::exists(path));
  bool stray = false;  // no temporary or scratch file left beside it
  for (const auto& e : std::filesystem::directory_iterator(test::tempDir()))
    stray = stray || e.path().filename().string().rfind("parts-refused.las.", 0) == 0;
  CHECK(!stray);
}
