// What the network consumes for one batch of cylinder pairs: for each epoch, the dl0 points and
// the grid pyramid (levels d, 2d, 4d, ...: barycentres), with the neighbour lists every KPConv
// block needs, the pooling lists of strided blocks, the 1-NN upsampling lists of the decoder, and
// the cross-epoch 1-NN lists per level used for the differences t2 − t1. Plain arrays (no Torch):
// built on CPU worker threads ahead of the network; core/nn turns them into tensors.
//
// Batching is by concatenation: points of the B cylinders of a batch are stacked, `batchOffsets`
// gives where each cylinder starts, and every neighbour search stays inside its cylinder.
// Index conventions: all indices are into the concatenated arrays of the level they point to; a
// padded slot holds the row count of its target level (one past the last point, the "shadow"
// point of KPConv with zero features and far position), so a gather on a zero-padded tensor is
// a no-op for it.
#pragma once

#include <cstdint>
#include <vector>

namespace dc3dcd {

// A fixed-width index table: rows × cols, row-major.
struct IndexTable {
  std::int64_t rows = 0, cols = 0;
  std::vector<std::int64_t> index;
};

struct PyramidLevel {
  float gridSize = 0;                   // d · 2^l
  std::vector<float> points;            // interleaved xyz, cylinder-normalised, [n, 3]
  std::vector<std::int64_t> batchOffsets;  // B + 1 entries: cylinder b owns [off[b], off[b+1])
  IndexTable neighbours;    // this level's points → this level's points (conv at this level)
  IndexTable pooling;       // this level's points → previous (finer) level's points (strided conv,
                            // max-pool shortcut); empty for level 0
  IndexTable upsampling;    // previous (finer) level's points → this level's nearest point
                            // (decoder 1-NN); [n_finer, 1]; empty for level 0
  std::int64_t size() const { return std::int64_t(points.size() / 3); }
};

struct EpochPyramid {
  std::vector<PyramidLevel> levels;
  std::vector<float> features;          // [n_level0, channels] input features (1 + optional 10)
  int featureChannels = 0;
};

struct NetworkBatch {
  EpochPyramid epoch1, epoch2;
  // Per level l: for every epoch-2 point of level l, its nearest epoch-1 point of level l (same
  // cylinder), [n2_l, 1]. Used for Δ_l = f2_l − f1_l[NN_l].
  std::vector<IndexTable> crossNearest;
  // Per epoch-2 dl0 point: index of the point in its source cloud (to bring predictions back) and
  // the cylinder it belongs to.
  std::vector<std::uint32_t> sourceIndex2;
  std::vector<std::int32_t> labels2;    // pseudo-labels (or truth) per epoch-2 dl0 point; may be empty
  int cylinders = 0;
  // Per cylinder: the tile (EpochPair of a multi-tile dataset) it was cut from, and its centre
  // (x, y) in that tile's shared offset frame, [B, 2]. sourceIndex2 indexes that tile's dl0 cloud.
  std::vector<std::uint32_t> tileOfCylinder;
  std::vector<float> centres;
};

// The per-level search parameters of a backbone preset (reference-method.md §2.2, §2.6).
struct PyramidSpec {
  float firstGridSize = 1.0f;           // dl0 = d
  int levels = 5;                       // grids d, 2d, ..., 2^(levels-1) d
  // Search radius = radiusFactor × the grid size of the support points (2.5 in the reference).
  float radiusFactor = 2.5f;
  // Max neighbours per level for the conv at that level; the strided conv into level l uses
  // maxNeighbours[l-1] (table 2.6: 25, 30, 38, 38, 38 -> level-0 a/b 25, level-1 a 25, b 30, ...).
  std::vector<int> maxNeighbours{25, 30, 38, 38, 38};
};

}  // namespace dc3dcd
