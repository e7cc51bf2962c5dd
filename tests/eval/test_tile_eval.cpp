// Scoring over tiles (eval/tile_eval.h): one majority mapping fitted on all tiles together, one
// cumulative confusion matrix, each tile's matrix under that mapping; hand-computed.
#include "eval/class_schema.h"
#include "eval/tile_eval.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("tiles: the mapping is fitted on all tiles together and the tiles' matrices add up") {
  // Cluster 0 is mostly class 1 on tile A (3 of 4 points) but class 0 on tile B (2 of 3).
  // Cluster 1 is class 0 everywhere.
  std::vector<TileLabels> tiles = {{"A", {0, 0, 0, 0, 1}, {1, 1, 1, 0, 0}}, {"B", {0, 0, 0, 1}, {0, 0, 1, 0}}};
  const TiledEvalReport r = evaluateTiles(tiles, ClassSchema::urb3dcd());
  // Cluster 0 over both tiles: class 1 × 4, class 0 × 3 → class 1.
  CHECK_EQ(r.cumulative.mapping[0], 1);
  CHECK_EQ(r.cumulative.mapping[1], 0);
  CHECK_EQ(r.cumulative.points, std::int64_t(9));
  REQUIRE(r.tiles.size() == 2);
  // Tile B alone would map cluster 0 to class 0 (2 of 3); under the common mapping its two
  // class-0 points of cluster 0 count as predicted class 1.
  CHECK_EQ(r.tiles[1].confusion.at(0, 1), std::int64_t(2));
  CHECK_EQ(r.tiles[1].confusion.at(1, 1), std::int64_t(1));
  CHECK_EQ(r.tiles[1].confusion.at(0, 0), std::int64_t(1));
  CHECK_EQ(r.tiles[0].confusion.at(1, 1), std::int64_t(3));
  CHECK_EQ(r.tiles[0].confusion.at(0, 1), std::int64_t(1));
  CHECK_EQ(r.tiles[0].confusion.at(0, 0), std::int64_t(1));
  for (int a = 0; a < 7; ++a)
    for (int b = 0; b < 7; ++b)
      CHECK_EQ(r.tiles[0].confusion.at(a, b) + r.tiles[1].confusion.at(a, b), r.cumulative.confusion.at(a, b));
  CHECK_NEAR(r.tiles[1].metrics.overallAccuracy, 2.0 / 4, 1e-15);
  CHECK(r.table().find("2 tiles, one cumulative confusion matrix") != std::string::npos);
}

TEST_CASE("tiles: a length mismatch or an empty tile names the tile") {
  CHECK_THROWS_WITH(evaluateTiles({{"A", {0, 1}, {0, 1}}, {"B", {0}, {0, 1}}}, ClassSchema::urb3dcd()),
                    "tile 'B': 1 predicted points but 2 ground-truth labels");
  CHECK_THROWS_WITH(evaluateTiles({{"A", {0}, {0}}, {"C", {}, {}}}, ClassSchema::urb3dcd()), "tile 'C': no point");
  CHECK_THROWS_WITH(evaluateTiles({}, ClassSchema::urb3dcd()), "no tile");
}
