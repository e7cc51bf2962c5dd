// The grid pyramid of one cylinder pair and the batch of several pairs (reference-method.md §1.8,
// §2.3, §2.4, §2.6): level 0 = the dl0 points as given, level l = barycentres of the round(p/grid)
// voxels of level l−1 with grid = d·2^l (in the cylinder-normalised frame, shared by both epochs
// so their grids align), and per level the index tables of NetworkBatch. Every search runs inside
// one cylinder; batches are made by concatenating single-cylinder batches and offsetting indices.
// Deviation (§2.3): when a radius search finds more than maxNeighbours points, the NEAREST are
// kept (sorted by distance); the reference's GPU kernel keeps the first found in index order.
// Tables have a fixed width = maxNeighbours (the reference's partial-dense layout).
#pragma once

#include <vector>

#include "data/cylinder_pair.h"
#include "data/network_batch.h"

namespace dc3dcd {

// Throws Error naming the field when the spec cannot drive a pyramid (no level, grid ≤ 0, fewer
// maxNeighbours entries than levels, a limit < 1).
void validatePyramidSpec(const PyramidSpec& spec);

// Grid size of level l: firstGridSize · 2^l.
float levelGridSize(const PyramidSpec& spec, int level);

// One epoch of one cylinder: `level0` = interleaved xyz of its dl0 points (normalised), at least
// one point. Tables (nearest kept when a limit is reached, padded with the target's row count):
// * neighbours of level l: level l → level l, radius factor·grid_l, maxNeighbours[l];
// * pooling of level l ≥ 1: level l → level l−1, radius factor·grid_{l−1}, maxNeighbours[l−1]
//   (the strided conv and the max-pool shortcut of the block entering level l);
// * upsampling of level l ≥ 1: level l−1 → nearest level-l point, [n_{l−1}, 1].
// Features are left empty (the caller owns them).
EpochPyramid buildEpochPyramid(std::vector<float> level0, const PyramidSpec& spec);

// Per level: every epoch-2 point → its nearest epoch-1 point of the same level, [n2_l, 1].
std::vector<IndexTable> crossEpochNearest(const EpochPyramid& epoch1, const EpochPyramid& epoch2);

// One cylinder pair as a batch of one. Both point sets normalised and non-empty; features
// [n, channels] per epoch; `sourceIndex2` / `labels2` per epoch-2 point (labels2 may be empty).
NetworkBatch buildCylinderBatch(CylinderPair pair, const PyramidSpec& spec);

// Stacks single- or multi-cylinder batches: points and features concatenated, batchOffsets
// extended, every index shifted by its target level's offset and every padded slot (the local
// shadow index = local row count) remapped to the concatenated row count. All parts must have
// the same levels, table widths and feature channels, and either all or none carry labels.
NetworkBatch concatenateBatches(std::vector<NetworkBatch> parts);

}  // namespace dc3dcd
