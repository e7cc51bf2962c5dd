// Measurements on simulated clouds shared by the simulator's tests: channels, bit identity (also
// across thread counts), plan grids, a ground model, label counts, the density on open ground.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <omp.h>

#include "cloud/point_cloud.h"
#include "sim/city_simulator.h"

namespace dc3dcd::test {

template <class T>
inline const T* channel(const PointCloud& c, const char* name) {
  return c.attribute(name).data<T>();
}

inline bool identical(const PointCloud& a, const PointCloud& b) {
  if (a.size() != b.size() || a.origin() != b.origin() || a.attributes().size() != b.attributes().size())
    return false;
  if (std::memcmp(a.positions(), b.positions(), 3 * a.size() * sizeof(float)) != 0) return false;
  for (std::size_t k = 0; k < a.attributes().size(); ++k) {
    const AttributeChannel &x = a.attributes()[k], &y = b.attributes()[k];
    if (x.name() != y.name() || x.type() != y.type() ||
        std::memcmp(x.bytes(), y.bytes(), a.size() * scalarSize(x.type())) != 0)
      return false;
  }
  return true;
}

// A plan raster over the tile (local coordinates = offsets from the origin).
struct Grid {
  double cell, size;
  int n;
  Grid(double cellSize, double tileSize) : cell(cellSize), size(tileSize), n(int(std::ceil(tileSize / cellSize))) {}
  int index(float x, float y) const {
    const int i = std::clamp(int(x / cell), 0, n - 1), j = std::clamp(int(y / cell), 0, n - 1);
    return j * n + i;
  }
};

// Ground height per 4 m cell from the ground points of a cloud, holes filled from neighbours.
inline std::vector<double> groundModel(const PointCloud& c, const Grid& g) {
  std::vector<double> z(std::size_t(g.n) * g.n, 1e30);
  const float* p = c.positions();
  const auto* cls = channel<std::uint8_t>(c, attr::Classification);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (cls[i] == 2) z[g.index(p[3 * i], p[3 * i + 1])] = std::min(z[g.index(p[3 * i], p[3 * i + 1])], double(p[3 * i + 2]));
  for (bool holes = true; holes;) {
    holes = false;
    std::vector<double> next = z;
    for (int j = 0; j < g.n; ++j)
      for (int i = 0; i < g.n; ++i) {
        if (z[j * g.n + i] < 1e29) continue;
        double sum = 0;
        int count = 0;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int a = i + di, b = j + dj;
            if (a >= 0 && b >= 0 && a < g.n && b < g.n && z[b * g.n + a] < 1e29) {
              sum += z[b * g.n + a];
              ++count;
            }
          }
        if (count) next[j * g.n + i] = sum / count;
        else holes = true;
      }
    z.swap(next);
  }
  return z;
}

inline std::vector<std::size_t> labelCounts(const PointCloud& c) {
  std::vector<std::size_t> counts(7, 0);
  const auto* label = channel<std::int32_t>(c, attr::ChangeLabel);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (label[i] >= 0 && label[i] <= 6) ++counts[label[i]];
  return counts;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Ground points per m^2 where nothing stands: no building or tree within 8 m (no shadow either),
// no car or hedge in or next to the 2 m cell.
struct OpenGround {
  double density = 0, area = 0;
};
inline OpenGround openGround(const PointCloud& c, double size) {
  const Grid g(2.0, size);
  std::vector<int> ground(g.n * g.n, 0), tall(g.n * g.n, 0), low(g.n * g.n, 0);
  const float* xyz = c.positions();
  const auto* cls = channel<std::uint8_t>(c, attr::Classification);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int k = g.index(xyz[3 * i], xyz[3 * i + 1]);
    (cls[i] == 2 ? ground : cls[i] == 5 || cls[i] == 6 ? tall : low)[k]++;
  }
  auto none = [&](const std::vector<int>& v, int i, int j, int r) {
    for (int dj = -r; dj <= r; ++dj)
      for (int di = -r; di <= r; ++di)
        if (v[(j + dj) * g.n + i + di] != 0) return false;
    return true;
  };
  double points = 0, cells = 0;
  for (int j = 4; j < g.n - 4; ++j)
    for (int i = 4; i < g.n - 4; ++i) {
      if (!none(tall, i, j, 4) || !none(low, i, j, 1)) continue;
      points += ground[j * g.n + i];
      cells += 1;
    }
  OpenGround out;
  out.area = cells * g.cell * g.cell;
  out.density = cells > 0 ? points / out.area : 0.0;
  return out;
}

// Whether the pair comes out bit-identical on one thread and on several.
inline bool sameOnAnyThreads(const CitySimOptions& o) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const SimulatedPair serial = simulateCityPair(o);
  omp_set_num_threads(std::max(2, threads));
  const SimulatedPair parallel = simulateCityPair(o);
  omp_set_num_threads(threads);
  return identical(serial.epoch1, parallel.epoch1) && identical(serial.epoch2, parallel.epoch2);
}

}  // namespace dc3dcd::test
