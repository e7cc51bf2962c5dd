// Points bucketed into square cells of the (x, y) plane, stored cell by cell (a counting sort: no
// tree to build), and the queries that only ever look a few cells around a point:
// - the planar-nearest point within a radius (a ring search that stops once no closer cell is left);
// - whether any point lies within a 3-D radius (stops at the first one).
// The studio's loading asks both of every point of both epochs (10 M points each): against a 2-D
// nanoflann tree, whose build alone takes 2 s there, the grid answers in a fraction of that.
// Distances are computed in the k-d tree's float arithmetic (dx² + dy² (+ dz²)), so a search
// finds the same distance as KdTree; among equally near points it returns the lowest index.
// A cloud the grid cannot split (one far-off point stretching the box so that the cells must be
// coarse, or every point on one vertical line) would make each search scan thousands of points:
// when a query's own cell holds more than kMaxCellLoad points on average, the grid answers
// through k-d trees instead (same distances; ties as the tree finds them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace dc3dcd {

// The bucketing itself, shared with ColumnCounter: cells of `cell` metres from (x0, y0), nx × ny
// of them row by row; the points of cell c are order[start[c] .. start[c + 1]).
struct PlanarCells {
  float x0 = 0, y0 = 0, cell = 1;
  long nx = 0, ny = 0;
  std::vector<std::uint32_t> start, order;

  // `cellSize` is doubled until the grid has at most max(4 × count, 65536) cells (a sparse,
  // wide cloud). An empty cloud gives one empty cell.
  static PlanarCells bucket(const float* xyz, std::size_t count, float cellSize);
  long column(double x) const;  // unclamped: < 0 or >= nx outside the grid
  long row(double y) const;
  // The cell of a position, clamped into the grid.
  std::size_t cellOf(float x, float y) const;
};

class KdTree;

class PlanarGrid {
 public:
  static constexpr double kMaxCellLoad = 256;

  // `xyz`: interleaved float coordinates (copied in cell order; the input may go afterwards).
  // `cellSize` <= 0: about four points per cell at the cloud's mean plan density.
  PlanarGrid(const float* xyz, std::size_t count, float cellSize = 0);

  PlanarGrid(PlanarGrid&&) noexcept;
  PlanarGrid& operator=(PlanarGrid&&) noexcept;
  ~PlanarGrid();

  std::size_t size() const { return original_.size(); }
  float cellSize() const { return cells_.cell; }
  // Whether the searches go through k-d trees (see above).
  bool usesTrees() const { return planarTree_ != nullptr; }

  // Index (into the input) of the planar-nearest point within `maxRadius` (inclusive), or
  // kNoNeighbour; `sq`: its squared planar distance.
  std::uint32_t nearestInPlan(const float* query, float maxRadius, float* sq = nullptr) const;
  // The same by the grid's cells whatever their load (not through the k-d trees): the lowest
  // index among equally near points, KdTree::knnByIndex's answer for k = 1 where one lies within
  // `maxRadius`.
  std::uint32_t nearestInPlanByIndex(const float* query, float maxRadius, float* sq = nullptr) const;
  // Every point within the planar distance `radius` (inclusive: dx² + dy² <= radius², in float),
  // unsorted, with its squared planar distance: KdTree::radius's set and distances on a 2-D tree.
  void radius(const float* query, float radius, std::vector<std::uint32_t>& indices,
              std::vector<float>* sqDistances = nullptr) const;
  // The highest z among `floor` and the points within the planar distance `radius` (the set of
  // radius()): cells wholly inside the circle answer by their own highest z, only the cells its
  // edge crosses point by point.
  float topWithin(const float* query, float radius, float floor) const;
  // Whether some point lies within the 3-D distance `radius`: double(dx² + dy² + dz²) <= radius².
  bool anyWithin(const float* query, double radius) const;

  // The same for `n` interleaved query points, on all threads.
  std::vector<std::uint32_t> nearestInPlanBatch(const float* queries, std::size_t n, float maxRadius,
                                                std::vector<float>* sq = nullptr) const;
  std::vector<std::uint8_t> anyWithinBatch(const float* queries, std::size_t n, double radius) const;

  // The planar-nearest point at any distance: the grid within a few cells, a 2-D k-d tree (built
  // only when some query has nothing that close: epoch 2 reaching past epoch 1) for the rest.
  std::vector<std::uint32_t> nearestInPlanAnywhere(const float* queries, std::size_t n,
                                                   std::vector<float>* sq = nullptr) const;

 private:
  std::uint32_t ringNearest(const float* query, float maxRadius, float* sq) const;

  PlanarCells cells_;
  std::vector<float> xyz_;               // the points in cell order, interleaved
  std::vector<std::uint32_t> original_;  // cell-order position -> input index
  std::vector<float> cellTop_;           // per cell, its points' highest z (-inf: none)
  std::unique_ptr<KdTree> planarTree_, spatialTree_;  // only for a cloud the grid cannot split
};

}  // namespace dc3dcd
