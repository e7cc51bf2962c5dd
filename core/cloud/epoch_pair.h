// Two epochs of one area on ONE shared double-precision origin, so that their float offsets are
// directly comparable (cross-epoch neighbour searches, differences, cylinders).
#pragma once

#include <string>

#include "cloud/point_cloud.h"

namespace dc3dcd {

class EpochPair {
 public:
  // Rebases both clouds on a shared origin (the centre of the union of their boxes, rounded to
  // the metre) and checks that they overlap in plan; throws Error naming both files and both
  // bounding boxes when they don't (a usual sign of different CRSs), or when one is empty.
  EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1 = "epoch 1",
            std::string name2 = "epoch 2");
  // Two clouds already on one origin (a tile cut out of a pair) keep it: same offsets, same
  // results as in the whole pair. Throws Error when the origins differ or an epoch is empty.
  struct KeepOrigin {};
  // The origin the first constructor gives epochs of these absolute boxes (the same checks and
  // errors): the centre of their union, rounded to the metre.
  static Eigen::Vector3d sharedOrigin(const Box3d& box1, const Box3d& box2, const std::string& name1,
                                      const std::string& name2);
  EpochPair(PointCloud epoch1, PointCloud epoch2, std::string name1, std::string name2, KeepOrigin);

  PointCloud& epoch1() { return e1_; }
  PointCloud& epoch2() { return e2_; }
  const PointCloud& epoch1() const { return e1_; }
  const PointCloud& epoch2() const { return e2_; }
  const std::string& name1() const { return n1_; }
  const std::string& name2() const { return n2_; }
  const Eigen::Vector3d& origin() const { return e1_.origin(); }

 private:
  PointCloud e1_, e2_;
  std::string n1_, n2_;
};

}  // namespace dc3dcd
