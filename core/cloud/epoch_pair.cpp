#include "cloud/epoch_pair.h"

#include <cmath>

#include "common/error.h"

namespace dc3dcd {

EpochPair::EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1, std::string name2)
    : e1_(std::move(epoch1)), e2_(std::move(epoch2)), n1_(std::move(name1)), n2_(std::move(name2)) {
  if (e1_.empty()) throwFileError(n1_, "the epoch has no points");
  if (e2_.empty()) throwFileError(n2_, "the epoch has no points");
  const Eigen::Vector3d centre = sharedOrigin(e1_.bounds(), e2_.bounds(), n1_, n2_);
  e1_.rebase(centre);
  e2_.rebase(centre);
}

Eigen::Vector3d EpochPair::sharedOrigin(const Box3d& b1, const Box3d& b2, const std::string& n1, const std::string& n2) {
  if (!b1.overlapsXY(b2))
    throw Error("the epochs do not overlap in plan (different coordinate systems?): " + n1 + " " + b1.toString() +
                ", " + n2 + " " + b2.toString());
  Box3d all = b1;
  all.extend(b2);
  return ((all.min + all.max) * 0.5).array().round().matrix();
}

EpochPair::EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1, std::string name2, KeepOrigin)
    : e1_(std::move(epoch1)), e2_(std::move(epoch2)), n1_(std::move(name1)), n2_(std::move(name2)) {
  if (e1_.empty()) throwFileError(n1_, "the epoch has no points");
  if (e2_.empty()) throwFileError(n2_, "the epoch has no points");
  if (e1_.origin() != e2_.origin()) throw Error("epoch pair: " + n1_ + " and " + n2_ + " are on different origins");
}

}  // namespace dc3dcd
