#include "cloud/epoch_pair.h"

#include <cmath>

#include "common/error.h"

namespace dc3dcd {

EpochPair::EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1, std::string name2)
    : e1_(std::move(epoch1)), e2_(std::move(epoch2)), n1_(std::move(name1)), n2_(std::move(name2)) {
  if (e1_.empty()) throwFileError(n1_, "the epoch has no points");
  if (e2_.empty()) throwFileError(n2_, "the epoch has no points");
  const Box3d b1 = e1_.bounds(), b2 = e2_.bounds();
  if (!b1.overlapsXY(b2))
    throw Error("the epochs do not overlap in plan (different coordinate systems?): " + n1_ + " " +
                b1.toString() + ", " + n2_ + " " + b2.toString());
  Box3d all = b1;
  all.extend(b2);
  const Eigen::Vector3d centre = ((all.min + all.max) * 0.5).array().round().matrix();
  e1_.rebase(centre);
  e2_.rebase(centre);
}

EpochPair::EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1, std::string name2, KeepOrigin)
    : e1_(std::move(epoch1)), e2_(std::move(epoch2)), n1_(std::move(name1)), n2_(std::move(name2)) {
  if (e1_.empty()) throwFileError(n1_, "the epoch has no points");
  if (e2_.empty()) throwFileError(n2_, "the epoch has no points");
  if (e1_.origin() != e2_.origin()) throw Error("epoch pair: " + n1_ + " and " + n2_ + " are on different origins");
}

}  // namespace dc3dcd
