// A directory of tiles (workflow/tile_files.h): the sliver tiles training leaves out, counted from
// the files' headers (pointCountOf) in every format a tile may come in; and the tiles one big pair
// is cut into for training (workflow/tile_cut.h: trainingTileSize).
#include <filesystem>
#include <limits>

#include "cloud/point_cloud.h"
#include "io/cloud_io.h"
#include "testing.h"
#include "workflow/tile_cut.h"
#include "workflow/tile_files.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

// `n` points on a line, written as `path`.
std::string cloudOf(std::size_t n, const std::string& path) {
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) c.appendPoint({double(i) * 0.01, 0, 0});
  fs::create_directories(fs::path(path).parent_path());
  writeCloud(c, path);
  return path;
}

// A tile named `name` of `n1` and `n2` points, in files of extension `ext`.
PairFiles tileOf(const std::string& name, std::size_t n1, std::size_t n2, const std::string& ext = ".las") {
  const std::string dir = test::tempDir() + "/tiles/" + name;
  return {cloudOf(n1, dir + "/epoch1" + ext), cloudOf(n2, dir + "/epoch2" + ext), name};
}

std::vector<std::string> namesOf(const std::vector<PairFiles>& tiles) {
  std::vector<std::string> names;
  for (const PairFiles& t : tiles) names.push_back(t.name);
  return names;
}

}  // namespace

TEST_CASE("pointCountOf: the header's count for LAS, LAZ and PLY, the points of a text file") {
  for (const char* ext : {".las", ".laz", ".ply", ".xyz"})
    CHECK_EQ(pointCountOf(cloudOf(37, test::tempDir() + "/count/c" + ext)), std::uint64_t(37));
  CHECK_THROWS_WITH(pointCountOf(test::tempDir() + "/count/none.las"), "none.las");
}

TEST_CASE("slivers: under 1 % of the largest tile's points (either epoch) or under 100, in either epoch") {
  // The largest holds 30000 points (epoch 2): a tile needs 300 in each epoch.
  const std::vector<PairFiles> tiles = {tileOf("big", 20000, 30000),   tileOf("enough", 300, 300),
                                        tileOf("epoch1", 299, 5000),   tileOf("epoch2", 5000, 299),
                                        tileOf("edge", 1, 2, ".ply"),  tileOf("text", 400, 450, ".xyz")};
  const TileSelection s = separateSliverTiles(tiles);
  CHECK(namesOf(s.kept) == std::vector<std::string>({"big", "enough", "text"}));
  REQUIRE(s.slivers.size() == 3);
  CHECK_EQ(s.slivers[0].files.name, std::string("epoch1"));
  CHECK_EQ(s.slivers[0].points1, std::uint64_t(299));
  CHECK_EQ(s.slivers[0].points2, std::uint64_t(5000));
  CHECK_EQ(s.slivers[0].least, std::uint64_t(300));
  CHECK_EQ(s.slivers[1].files.name, std::string("epoch2"));
  CHECK_EQ(s.slivers[2].files.name, std::string("edge"));
  CHECK_EQ(s.slivers[2].points2, std::uint64_t(2));

  // Small tiles all: at least 100 points each epoch.
  const TileSelection small = separateSliverTiles({tileOf("a", 100, 150), tileOf("b", 99, 150), tileOf("c", 150, 10)});
  CHECK(namesOf(small.kept) == std::vector<std::string>({"a"}));
  CHECK_EQ(small.slivers.size(), std::size_t(2));
  CHECK_EQ(small.slivers[0].least, std::uint64_t(100));
  // One tile alone is no sliver (as a pair E1 E2 is not), however few its points.
  const TileSelection one = separateSliverTiles({tileOf("alone", 3, 4)});
  CHECK_EQ(one.kept.size(), std::size_t(1));
  CHECK(one.slivers.empty());
}

TEST_CASE("training tiles: a pair of more than 3 M epoch-2 points in squares of about 1 M, else whole") {
  Box3d km;
  km.min = {842000, 6519000, 100};
  km.max = {843000, 6520000, 160};
  CHECK_EQ(trainingTileSize(kWholeTrainingPoints, km), 0.0);  // read whole, as before
  // The 1 km² simulated pair, 6.2 M epoch-2 points: 1 M in 402 m squares, rounded up to 450.
  CHECK_EQ(trainingTileSize(6'200'000, km), 450.0);
  // LiDAR HD's densest 1 km² tiles (40 M points): 158 m, so 200.
  CHECK_EQ(trainingTileSize(40'000'000, km), 200.0);
  // A sparse campaign of 3.5 M points over 25 km²: one tile of 2.7 km holds 1 M.
  Box3d wide = km;
  wide.max = {847000, 6524000, 160};
  CHECK_EQ(trainingTileSize(3'500'000, wide), 2700.0);
  // A header whose box is a line or not finite: the least side, never 0 or NaN.
  Box3d line = km;
  line.max.y() = line.min.y();
  CHECK_EQ(trainingTileSize(5'000'000, line), 100.0);
  Box3d nan = km;
  nan.max.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_EQ(trainingTileSize(5'000'000, nan), 100.0);
}
