// The file-level steps every command shares (workflow/epoch_files.h): per-point values as a text
// column or a cloud attribute, result columns written atomically, output folders.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "cloud/point_cloud.h"
#include "io/cloud_io.h"
#include "testing.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {
std::string write(const std::string& name, const std::string& text) {
  const std::string path = dc3dcd::test::tempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST_CASE("a label column: comments, blank lines, spaces and CR skipped; negative values kept") {
  const std::string p = write("labels.txt", "# cluster ids\n3\n\n  -1 \r\n7\n# end\n0\n");
  CHECK(readPerPointValues(p) == std::vector<std::int32_t>({3, -1, 7, 0}));
}

TEST_CASE("a bad label line is refused naming the file, the line and what was found") {
  const std::string p = write("bad.txt", "1\n2\n3x\n");
  CHECK_THROWS_WITH(readPerPointValues(p), p + ": line 3: expected one integer, found '3x'");
  const std::string big = write("big.txt", "1\n99999999999\n");
  CHECK_THROWS_WITH(readPerPointValues(big), big + ": line 2: expected one integer");
  CHECK_THROWS_WITH(readPerPointValues(dc3dcd::test::tempDir() + "/none.txt"), "none.txt");
}

TEST_CASE("values written one per line read back exactly; NaN as nan") {
  const std::string ints = dc3dcd::test::tempDir() + "/ints.txt";
  const std::vector<std::int32_t> v = {0, -5, 2147483647, -2147483647 - 1, 42};
  writePerPointValues(ints, v);
  CHECK(readPerPointValues(ints) == v);
  const std::string reals = dc3dcd::test::tempDir() + "/reals.txt";
  writePerPointValues(reals, std::vector<float>{0.1f, -2.5f, std::numeric_limits<float>::quiet_NaN(), 1e-30f});
  CHECK_EQ(slurp(reals), std::string("0.1\n-2.5\nnan\n1e-30\n"));
}

TEST_CASE("values from a cloud: the named attribute, else label_ch, cluster_id, ... in that order") {
  PointCloud c;
  c.resize(3);
  c.add<std::uint16_t>("cluster_id", std::vector<std::uint16_t>{10, 11, 12});
  c.add<std::uint8_t>("label_ch", std::vector<std::uint8_t>{0, 1, 2});
  const std::string path = dc3dcd::test::tempDir() + "/cloud.ply";
  writeCloud(c, path);
  CHECK(readPerPointValues(path) == std::vector<std::int32_t>({0, 1, 2}));
  CHECK(readPerPointValues(path, "cluster_id") == std::vector<std::int32_t>({10, 11, 12}));
  CHECK_THROWS_WITH(readPerPointValues(path, "change_class"), path + ": no per-point attribute 'change_class'");
}

TEST_CASE("outputPath creates the folder; a file in the way is an error naming it") {
  const std::string dir = dc3dcd::test::tempDir() + "/out/nested";
  CHECK_EQ(outputPath(dir, "a.las"), dir + "/a.las");
  CHECK(fs::is_directory(dir));
  const std::string file = write("plain_file", "x");
  CHECK_THROWS_WITH(outputPath(file + "/sub", "a.las"), file + "/sub: cannot create the output folder");
}
