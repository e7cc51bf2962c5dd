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

inline constexpr float kDefaultContextRadius = 1.5f;

// n2 × 5 row-major, epoch-2 point order. Both epochs must carry f0..f9 (ensureFeatureChannels).
// Throws Error when either epoch is empty or lacks them.
std::vector<float> changeContextFeatures(const EpochPair& pair, float radius, Progress& progress = noProgress());
// The same for the points of `self` against `other` (epoch 1's context against epoch 2: epoch 2
// above and below it, and so on); the names are for errors.
std::vector<float> changeContextFeatures(const PointCloud& self, const PointCloud& other, float radius,
                                         const std::string& selfName, const std::string& otherName,
                                         Progress& progress = noProgress());

// The network's change context (network.changeContext): the five columns as float channels
// ctx_above, ctx_below, ctx_c2c, ctx_height, ctx_stability of each epoch, each against the other,
// where absent. Returns whether anything was computed. They hold for this pair only (against
// its other epoch), so outputs leave them out (removeChangeContextChannels): a written cloud read
// again as an epoch gets its context computed afresh against its new partner.
const char* changeContextName(int c);
void removeChangeContextChannels(PointCloud& cloud);
bool hasChangeContextChannels(const PointCloud& cloud);
bool ensureChangeContextChannels(EpochPair& pair, float radius, Progress& progress = noProgress());
bool ensureChangeContextChannels(PointCloud& epoch1, PointCloud& epoch2, float radius, const std::string& name1,
                                 const std::string& name2, Progress& progress = noProgress());

}  // namespace dc3dcd
