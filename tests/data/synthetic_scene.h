// Synthetic bi-temporal scenes for the data-pipeline tests and benchmark (header-only, tests
// only): a flat ground with box buildings, ~density points per m² on ground and roofs (walls at
// half of it), with buildings removed or added in epoch 2 and a per-point change label on epoch 2
// (0 unchanged, 1 new building, 2 demolition). Points are random (not a scan pattern): enough to
// exercise voxel grids, cylinders and neighbour limits with city-like densities.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cloud/epoch_pair.h"
#include "common/rng.h"

namespace dc3dcd::test {

struct SceneOptions {
  double size = 100;        // square side (m)
  double density = 10;      // points per m² on horizontal surfaces
  int buildings = 10;
  std::uint64_t seed = 1;
  Eigen::Vector3d origin{155000.0, 463000.0, 0.0};  // absolute corner (RD-like coordinates)
  bool handCrafted = false;  // add f0..f9 = (x + c) for channel c (float32, absolute-free offsets)
  // Planar square [holeMin, holeMax)² (offsets from the corner) left empty in epoch 1 (no data).
  double holeMin = 0, holeMax = 0;
};

struct Box {
  double x0, y0, x1, y1, height;
};

namespace scene_detail {
struct Builder {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::int32_t> labels;
  void add(const Eigen::Vector3d& p, std::int32_t label) {
    points.push_back(p);
    labels.push_back(label);
  }
};

inline std::size_t poissonCount(double expected) { return std::size_t(std::llround(expected)); }

inline void addRect(Builder& b, Rng& rng, double x0, double y0, double x1, double y1, double z, double density,
                    std::int32_t label) {
  const std::size_t n = poissonCount((x1 - x0) * (y1 - y0) * density);
  for (std::size_t i = 0; i < n; ++i)
    b.add({x0 + (x1 - x0) * uniform01(rng), y0 + (y1 - y0) * uniform01(rng), z + 0.05 * standardNormal(rng)}, label);
}

inline void addWalls(Builder& b, Rng& rng, const Box& box, double density, std::int32_t label) {
  const double perimeter = 2 * ((box.x1 - box.x0) + (box.y1 - box.y0));
  const std::size_t n = poissonCount(perimeter * box.height * density);
  for (std::size_t i = 0; i < n; ++i) {
    double s = perimeter * uniform01(rng);
    const double z = box.height * uniform01(rng);
    const double w = box.x1 - box.x0, h = box.y1 - box.y0;
    Eigen::Vector3d p;
    if (s < w) p = {box.x0 + s, box.y0, z};
    else if ((s -= w) < h) p = {box.x1, box.y0 + s, z};
    else if ((s -= h) < w) p = {box.x1 - s, box.y1, z};
    else p = {box.x0, box.y1 - (s - w), z};
    b.add(p, label);
  }
}

inline bool inside(const Box& box, double x, double y) { return x >= box.x0 && x < box.x1 && y >= box.y0 && y < box.y1; }

inline PointCloud toCloud(const Builder& b, const SceneOptions& o, bool withLabels) {
  PointCloud c;
  c.setOrigin(o.origin);
  c.resize(b.points.size());
  std::int32_t* label = withLabels ? c.add<std::int32_t>("label_ch") : nullptr;
  std::vector<float*> f;
  if (o.handCrafted)
    for (int k = 0; k < 10; ++k) f.push_back(c.add<float>("f" + std::to_string(k)));
  for (std::size_t i = 0; i < b.points.size(); ++i) {
    c.setPosition(i, o.origin + b.points[i]);
    if (label) label[i] = b.labels[i];
    for (int k = 0; k < int(f.size()); ++k) f[std::size_t(k)][i] = float(b.points[i].x() + k);
  }
  return c;
}
}  // namespace scene_detail

// Buildings of epoch 1 (some demolished in epoch 2) and new ones in epoch 2.
inline EpochPair syntheticCity(const SceneOptions& o) {
  using namespace scene_detail;
  Rng rng(o.seed);
  std::vector<Box> boxes;
  for (int k = 0; k < o.buildings; ++k) {
    const double w = std::min(o.size / 2, 8 + 17 * uniform01(rng)), h = std::min(o.size / 2, 8 + 17 * uniform01(rng));
    const double x = (o.size - w) * uniform01(rng), y = (o.size - h) * uniform01(rng);
    boxes.push_back({x, y, x + w, y + h, 4 + 16 * uniform01(rng)});
  }
  // Building k: in epoch 1 unless k % 5 == 4 (new); in epoch 2 unless k % 5 == 3 (demolished).
  Builder b1, b2;
  for (int e = 0; e < 2; ++e) {
    Builder& b = e ? b2 : b1;
    const auto present = [&](int k) { return e ? k % 5 != 3 : k % 5 != 4; };
    // Ground: cells not under a present building.
    const std::size_t n = poissonCount(o.size * o.size * o.density);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = o.size * uniform01(rng), y = o.size * uniform01(rng);
      bool covered = false;
      for (int k = 0; k < int(boxes.size()) && !covered; ++k) covered = present(k) && inside(boxes[std::size_t(k)], x, y);
      const bool hole = e == 0 && x >= o.holeMin && x < o.holeMax && y >= o.holeMin && y < o.holeMax;
      if (!covered && !hole) {
        std::int32_t label = 0;
        for (int k = 0; k < int(boxes.size()); ++k)
          if (e == 1 && k % 5 == 3 && inside(boxes[std::size_t(k)], x, y)) label = 2;
        b.add({x, y, 0.05 * standardNormal(rng)}, label);
      }
    }
    for (int k = 0; k < int(boxes.size()); ++k) {
      if (!present(k)) continue;
      const Box& box = boxes[std::size_t(k)];
      if (e == 0 && o.holeMax > o.holeMin && box.x1 > o.holeMin && box.x0 < o.holeMax && box.y1 > o.holeMin && box.y0 < o.holeMax) continue;
      const std::int32_t label = (e == 1 && k % 5 == 4) ? 1 : 0;
      addRect(b, rng, box.x0, box.y0, box.x1, box.y1, box.height, o.density, label);
      addWalls(b, rng, box, o.density / 2, label);
    }
  }
  return EpochPair(toCloud(b1, o, true), toCloud(b2, o, true), "synthetic epoch 1", "synthetic epoch 2");
}

}  // namespace dc3dcd::test
