// Filling the empty cells of a raster built from points, the rule the DTM of f8 follows
// (reference-method.md §5.2; geometry/dtm.h for the one deviation): an empty cell inside the
// convex hull of the filled cells gets the inverse-distance-squared mean of its 8 nearest filled
// cells (cell-index distances; the reference interpolates linearly on a Delaunay triangulation),
// a cell outside that hull the minimum of all filled cells. The DSMs of raster/dsm.h fill their
// gaps the same way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dc3dcd {

// `values` and `measured`: cols × rows cells, row by row; cells with measured == 0 are
// overwritten. Returns the number of filled cells, 0 when there was none (values then untouched).
std::size_t fillEmptyCells(std::vector<double>& values, const std::vector<std::uint8_t>& measured, int cols, int rows);

}  // namespace dc3dcd
