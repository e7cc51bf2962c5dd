// The change context of each point against the other epoch, the random forest's by default
// (`baseline --method rf --rf-features hand-crafted+change`) and the networks' with
// network.changeContext: what the 10 hand-crafted features of one epoch leave out. f9
// counts the other epoch's points near p, but not whether the other epoch was above p (a
// demolition, felled trees), below it (a new building, growth) or absent; and one point's
// features are noisy where a change is a surface of some extent. Per epoch-2 point p, with C the
// epoch-1 points in the vertical cylinder of radius `radius` around p:
//
//   c0 epoch 1 above p   max z(C) − z_p                   0 where C is empty
//   c1 epoch 1 below p   z_p − min z(C)                   0 where C is empty
//   c2 cloud-to-cloud    3-D distance to the nearest epoch-1 point (C2C)
//   c3 epoch 1's height  f8 (height above its own DTM) of the planimetrically nearest epoch-1 point
//   c4 local stability   mean f9 over the epoch-2 points within `radius` of p (the ball, p in it)
//
// The network's context may measure c0-c2 in a narrower cylinder and take, in place of c4,
//
//   c4' own epoch above p   max z of p's own epoch within `ownTopRadius` in plan − z_p   (ctx_own_top)
//
// Why: a removed tree leaves bare ground under epoch 1's crown, and so does a crown's edge where
// epoch 2's sampling missed it, or the ground just outside its footprint; epoch 1 above tells
// none of them apart. Whether epoch 2 still has a canopy a few metres around does (a forest on
// the 1 km² pair's 150 m tile: missing vegetation 0 → 52 IoU, trained on three other tiles).
//
// Heights are differences of z, so a datum both epochs share does not enter; a vertical shift
// between the epochs does (c0-c2 move with it: align first, `--register`). No count enters, so
// a denser or sparser survey shifts none of them systematically.
#pragma once

#include <string>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/progress.h"

namespace dc3dcd {

inline constexpr int kChangeContextFeatures = 5;

inline constexpr float kDefaultContextRadius = 1.5f;  // the first context's (older models and forests)
// The context of new forests and of the cpu preset: epoch 1 above and below in 0.75 m, the own
// epoch's top in 3 m (docs/benchmarks.md, "The own epoch's top in the change context").
inline constexpr float kContextRadius = 0.75f, kContextOwnTop = 3.0f;

// What the context measures: the cylinder (and c4's ball) radius, and with ownTopRadius > 0 c4'
// in place of c4. A float converts to a radius with c4 (the forest's context, older models).
struct ChangeContextOptions {
  ChangeContextOptions(float r = kDefaultContextRadius, float ownTop = 0.0f) : radius(r), ownTopRadius(ownTop) {}
  float radius;
  float ownTopRadius;
};

// n2 × 5 row-major, epoch-2 point order. Both epochs must carry f0..f9 (ensureFeatureChannels).
// Throws Error when either epoch is empty or lacks them.
std::vector<float> changeContextFeatures(const EpochPair& pair, const ChangeContextOptions& options,
                                         Progress& progress = noProgress());
// The same for the points of `self` against `other` (epoch 1's context against epoch 2: epoch 2
// above and below it, and so on); the names are for errors.
std::vector<float> changeContextFeatures(const PointCloud& self, const PointCloud& other, const ChangeContextOptions& options,
                                         const std::string& selfName, const std::string& otherName,
                                         Progress& progress = noProgress());

// The network's change context (network.changeContext): the five columns as float channels
// ctx_above, ctx_below, ctx_c2c, ctx_height, ctx_stability (or ctx_own_top) of each epoch, each
// against the other, where absent or measured with other options (the radii are in the
// channels' descriptions). Returns whether anything was computed. They hold for this pair only
// (against its other epoch), so outputs leave them out (removeChangeContextChannels): a written
// cloud read again as an epoch gets its context computed afresh against its new partner.
const char* changeContextName(int c, const ChangeContextOptions& options = {});
void removeChangeContextChannels(PointCloud& cloud);
bool hasChangeContextChannels(const PointCloud& cloud, const ChangeContextOptions& options = {});
bool ensureChangeContextChannels(EpochPair& pair, const ChangeContextOptions& options, Progress& progress = noProgress());
bool ensureChangeContextChannels(PointCloud& epoch1, PointCloud& epoch2, const ChangeContextOptions& options,
                                 const std::string& name1, const std::string& name2, Progress& progress = noProgress());

}  // namespace dc3dcd
