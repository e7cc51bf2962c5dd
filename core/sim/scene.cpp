#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dc3dcd::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Extinction coefficients (1/m): how quickly a crown stops a pulse. With these (and the echo
// model of als_survey.cpp) about a third of the pulses that enter a broad-leaved crown still
// reach the ground below it, as leaf-on ALS.
constexpr double kBroadleafExtinction = 0.9, kConiferExtinction = 1.1, kHedgeExtinction = 1.5;

// Ray against an axis-aligned box: the parameter interval inside it.
bool slab(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
          const Eigen::Vector3d& d, double& t0, double& t1) {
  t0 = -kInf;
  t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1 && t1 > 0;
}

// Ray against a vegetation volume (convex): the parameter interval inside it.
bool intersectVolume(const VegetationVolume& v, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double& tIn, double& tOut) {
  double b0, b1;
  if (!slab(v.lo, v.hi, o, d, b0, b1)) return false;
  if (v.shape == VolumeShape::Box) {
    tIn = b0;
    tOut = b1;
    return true;
  }
  const Eigen::Vector3d c = 0.5 * (v.lo + v.hi), r = 0.5 * (v.hi - v.lo);
  if (v.shape == VolumeShape::Ellipsoid) {
    const Eigen::Vector3d q = (o - c).cwiseQuotient(r), e = d.cwiseQuotient(r);
    const double a = e.squaredNorm(), b = 2 * q.dot(e), cc = q.squaredNorm() - 1;
    const double disc = b * b - 4 * a * cc;
    if (disc <= 0) return false;
    const double s = std::sqrt(disc);
    tIn = (-b - s) / (2 * a);
    tOut = (-b + s) / (2 * a);
    return tOut > tIn;
  }
  // Cone, apex at the top centre: the boundary is where the plan distance to the axis equals
  // k (apexZ - z). The solid is convex, so the inside part of the line is one interval: take the
  // roots and the box bounds as candidates and keep the pieces whose midpoint is inside.
  const double k = r.x() / (v.hi.z() - v.lo.z());
  const double ox = o.x() - c.x(), oy = o.y() - c.y(), oz = v.hi.z() - o.z(), dz = -d.z();
  const double a = d.x() * d.x() + d.y() * d.y() - k * k * dz * dz;
  const double b = 2 * (ox * d.x() + oy * d.y() - k * k * oz * dz);
  const double cc = ox * ox + oy * oy - k * k * oz * oz;
  double cand[4] = {b0, b1, 0, 0};
  int n = 2;
  auto addRoot = [&](double t) {
    if (t > b0 && t < b1) cand[n++] = t;
  };
  if (std::fabs(a) > 1e-12) {
    const double disc = b * b - 4 * a * cc;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      addRoot((-b - s) / (2 * a));
      addRoot((-b + s) / (2 * a));
    }
  } else if (std::fabs(b) > 1e-12) {
    addRoot(-cc / b);
  }
  for (int i = 1; i < n; ++i)  // insertion sort of at most 4 values
    for (int j = i; j > 0 && cand[j] < cand[j - 1]; --j) std::swap(cand[j], cand[j - 1]);
  tIn = kInf;
  tOut = -kInf;
  for (int i = 0; i + 1 < n; ++i) {
    const double mid = 0.5 * (cand[i] + cand[i + 1]);
    if (v.contains(o + mid * d)) {
      tIn = std::min(tIn, cand[i]);
      tOut = std::max(tOut, cand[i + 1]);
    }
  }
  return tOut > tIn;
}

}  // namespace

Scene::Scene(const CityModel& model, int epoch) : model_(model) {
  for (const Building& b : model.buildings)
    if (b.present[epoch]) addBuilding(b, epoch);
  for (const Car& c : model.cars)
    if (c.present[epoch]) addCar(c, epoch);
  for (const Plant& p : model.plants)
    if (p.present[epoch]) addPlant(p, epoch);
  if (epoch == 1) {
    // The ground where something stood in epoch 1 and no longer stands carries its change.
    for (const Building& b : model.buildings)
      if (b.present[0] && !b.present[1])
        for (const BuildingPart& p : b.parts) {
          VegetationVolume area;
          area.shape = VolumeShape::Box;
          area.lo = {p.footprint.x0, p.footprint.y0, 0};
          area.hi = {p.footprint.x1, p.footprint.y1, 0};
          zones_.push_back({area, 2});
        }
    for (const Plant& p : model.plants)
      if (p.present[0] && !p.present[1]) zones_.push_back({p.crown[0], 5});
  }
  // From the objects of both epochs, so that both scans cast from the same height.
  top_ = model.terrain.maxHeight();
  for (const Building& b : model.buildings)
    for (const BuildingPart& p : b.parts) top_ = std::max(top_, p.topZ());
  for (const Car& c : model.cars) top_ = std::max(top_, c.groundZ + c.bodyHeight + c.cabinHeight);
  for (const Plant& p : model.plants) top_ = std::max({top_, p.crown[0].hi.z(), p.crown[1].hi.z()});
  top_ += 1.0;
  bottom_ = model.terrain.minHeight() - 1.0;
  binItems();
}

Scene::Solid Scene::box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Surface side, Surface topFace) const {
  Solid s;
  s.planes[0] = {{-1, 0, 0}, -lo.x(), side};
  s.planes[1] = {{1, 0, 0}, hi.x(), side};
  s.planes[2] = {{0, -1, 0}, -lo.y(), side};
  s.planes[3] = {{0, 1, 0}, hi.y(), side};
  s.planes[4] = {{0, 0, -1}, -lo.z(), side};
  s.planes[5] = {{0, 0, 1}, hi.z(), topFace};
  s.count = 6;
  s.box = {lo.x(), lo.y(), hi.x(), hi.y()};
  return s;
}

void Scene::addBuilding(const Building& b, int epoch) {
  for (const BuildingPart& p : b.parts) {
    const Rect& f = p.footprint;
    Solid s = box({f.x0, f.y0, p.baseZ}, {f.x1, f.y1, p.eaveZ}, Surface::Facade, Surface::Roof);
    s.count = 5;  // the roof planes replace the flat top
    const double k = p.slope, e = p.eaveZ;
    const bool slopesAcrossY = p.roof == RoofShape::Hip || (p.roof == RoofShape::Gable && p.ridgeAxis == 0);
    const bool slopesAcrossX = p.roof == RoofShape::Hip || (p.roof == RoofShape::Gable && p.ridgeAxis == 1);
    if (p.roof == RoofShape::Flat) s.planes[s.count++] = {{0, 0, 1}, e, Surface::Roof};
    if (slopesAcrossY) {
      s.planes[s.count++] = {{0, k, 1}, e + k * f.y1, Surface::Roof};
      s.planes[s.count++] = {{0, -k, 1}, e - k * f.y0, Surface::Roof};
    }
    if (slopesAcrossX) {
      s.planes[s.count++] = {{k, 0, 1}, e + k * f.x1, Surface::Roof};
      s.planes[s.count++] = {{-k, 0, 1}, e - k * f.x0, Surface::Roof};
    }
    s.info = {Surface::Roof, 6, epoch == 1 && !b.present[0] ? 1 : 0, float(b.reflectance), 1.0f};
    solids_.push_back(s);
  }
}

void Scene::addCar(const Car& c, int epoch) {
  const std::int32_t label = epoch == 1 && !c.present[0] ? 6 : 0;
  const double roof = c.groundZ + c.bodyHeight;
  Solid body = box({c.body.x0, c.body.y0, c.groundZ - 0.3}, {c.body.x1, c.body.y1, roof}, Surface::Car, Surface::Car);
  body.info = {Surface::Car, 1, label, float(c.reflectance), 1.0f};
  solids_.push_back(body);
  if (c.cabinHeight > 0) {
    Solid cabin = box({c.cabin.x0, c.cabin.y0, roof - 0.05}, {c.cabin.x1, c.cabin.y1, roof + c.cabinHeight},
                      Surface::Car, Surface::Car);
    cabin.info = body.info;
    solids_.push_back(cabin);
  }
}

void Scene::addPlant(const Plant& p, int epoch) {
  const VegetationVolume& crown = p.crown[epoch];
  const bool isNew = epoch == 1 && !p.present[0];
  Volume v;
  v.shape = crown;
  // Leaf-off, a broad-leaved crown is bare branches: fewer interactions, darker (bark, not leaves).
  const bool broadleaf = !p.hedge && crown.shape != VolumeShape::Cone;
  const double foliage = broadleaf ? model_.foliage[epoch] : 1.0;
  v.extinction = p.hedge ? kHedgeExtinction : broadleaf ? kBroadleafExtinction * foliage : kConiferExtinction;
  v.info = {p.hedge ? Surface::Hedge : Surface::Crown, std::uint8_t(p.hedge ? 4 : 5), isNew ? 3 : 0,
            float(0.45 * (0.5 + 0.5 * foliage)), 0.7f};
  if (epoch == 1 && p.grown && p.present[0]) {
    v.before = int(before_.size());
    before_.push_back(p.crown[0]);
  }
  volumes_.push_back(v);
  if (p.hedge) return;
  const double cx = 0.5 * (crown.lo.x() + crown.hi.x()), cy = 0.5 * (crown.lo.y() + crown.hi.y());
  const double r = p.trunkRadius, trunkTop = crown.lo.z() + 0.3 * (crown.hi.z() - crown.lo.z());
  Solid trunk = box({cx - r, cy - r, p.groundZ - 0.5}, {cx + r, cy + r, trunkTop}, Surface::Trunk, Surface::Trunk);
  trunk.info = {Surface::Trunk, 5, isNew ? 3 : 0, 0.25f, 1.0f};
  solids_.push_back(trunk);
}

void Scene::binItems() {
  const Rect& e = model_.extent;
  nx_ = int(std::ceil(e.width() / cell_));
  ny_ = int(std::ceil(e.height() / cell_));
  std::vector<Rect> boxes;
  for (const Solid& s : solids_) boxes.push_back(s.box);
  for (const Volume& v : volumes_) boxes.push_back(v.shape.footprint());
  for (const Zone& z : zones_) boxes.push_back(z.area.footprint());
  auto cellRange = [&](const Rect& r, int& i0, int& i1, int& j0, int& j1) {
    i0 = std::max(0, int(std::floor((r.x0 - e.x0) / cell_)));
    i1 = std::min(nx_ - 1, int(std::floor((r.x1 - e.x0) / cell_)));
    j0 = std::max(0, int(std::floor((r.y0 - e.y0) / cell_)));
    j1 = std::min(ny_ - 1, int(std::floor((r.y1 - e.y0) / cell_)));
  };
  std::vector<std::uint32_t> counts(std::size_t(nx_) * ny_ + 1, 0);
  int i0, i1, j0, j1;
  for (const Rect& r : boxes) {
    cellRange(r, i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++counts[std::size_t(j) * nx_ + i + 1];
  }
  for (std::size_t c = 1; c < counts.size(); ++c) counts[c] += counts[c - 1];
  cellStart_ = counts;
  cellItems_.resize(counts.back());
  for (std::uint32_t id = 0; id < boxes.size(); ++id) {
    cellRange(boxes[id], i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) cellItems_[counts[std::size_t(j) * nx_ + i]++] = id;
  }
}

// 2-D DDA (Amanatides & Woo) over the bins crossed by the plan segment.
template <class F>
void Scene::forCellsOnSegment(double x0, double y0, double x1, double y1, F&& visit) const {
  const Rect& e = model_.extent;
  const double gx0 = (x0 - e.x0) / cell_, gy0 = (y0 - e.y0) / cell_;
  const double gx1 = (x1 - e.x0) / cell_, gy1 = (y1 - e.y0) / cell_;
  int ix = int(std::floor(gx0)), iy = int(std::floor(gy0));
  const int ixEnd = int(std::floor(gx1)), iyEnd = int(std::floor(gy1));
  const int stepX = gx1 >= gx0 ? 1 : -1, stepY = gy1 >= gy0 ? 1 : -1;
  const double dx = std::fabs(gx1 - gx0), dy = std::fabs(gy1 - gy0);
  double tMaxX = dx > 0 ? (stepX > 0 ? ix + 1 - gx0 : gx0 - ix) / dx : kInf;
  double tMaxY = dy > 0 ? (stepY > 0 ? iy + 1 - gy0 : gy0 - iy) / dy : kInf;
  const double tDeltaX = dx > 0 ? 1 / dx : kInf, tDeltaY = dy > 0 ? 1 / dy : kInf;
  for (int steps = std::abs(ixEnd - ix) + std::abs(iyEnd - iy); steps >= 0; --steps) {
    if (ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_) visit(std::size_t(iy) * nx_ + ix);
    if (tMaxX < tMaxY) {
      tMaxX += tDeltaX;
      ix += stepX;
    } else {
      tMaxY += tDeltaY;
      iy += stepY;
    }
  }
}

bool Scene::hitSolid(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t, int& face) const {
  double tIn = -kInf, tOut = kInf;
  face = -1;
  for (int i = 0; i < s.count; ++i) {
    const double den = s.planes[i].n.dot(d), num = s.planes[i].d - s.planes[i].n.dot(o);
    if (std::fabs(den) < 1e-12) {
      if (num < 0) return false;
      continue;
    }
    const double tc = num / den;
    if (den < 0) {
      if (tc > tIn) {
        tIn = tc;
        face = i;
      }
    } else {
      tOut = std::min(tOut, tc);
    }
    if (tIn > tOut) return false;
  }
  if (face < 0 || tIn < 0) return false;
  t = tIn;
  return true;
}

// The terrain is smooth and the rays nearly vertical: a fixed-point iteration on the height
// converges in a few steps (|grad h| * tan(scan angle) << 1).
double Scene::groundHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
  const Terrain& terrain = model_.terrain;
  const double down = -d.z();
  double t = (o.z() - 0.5 * (terrain.minHeight() + terrain.maxHeight())) / down;
  for (int k = 0; k < 6; ++k) {  // at a curb it may hop between the two sides: stop anyway
    const Eigen::Vector3d p = o + t * d;
    const double next = (o.z() - terrain.height(p.x(), p.y())) / down;
    if (std::fabs(next - t) < 1e-5) return next;
    t = next;
  }
  return t;
}

RayStop Scene::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayScratch& scratch) const {
  const std::size_t items = solids_.size() + volumes_.size() + zones_.size();
  if (scratch.stamp.size() != items) {
    scratch.stamp.assign(items, 0);
    scratch.ray = 0;
  }
  if (++scratch.ray == 0) {  // wrapped around: forget old stamps
    std::fill(scratch.stamp.begin(), scratch.stamp.end(), 0);
    scratch.ray = 1;
  }
  scratch.spans.clear();
  scratch.zones.clear();

  RayStop stop;
  stop.t = kInf;
  int stopSolid = -1, stopFace = -1;
  const std::uint32_t nSolids = std::uint32_t(solids_.size()), nVolumes = std::uint32_t(volumes_.size());
  const double tBottom = (o.z() - bottom_) / -d.z();
  const Eigen::Vector3d end = o + tBottom * d;
  forCellsOnSegment(o.x(), o.y(), end.x(), end.y(), [&](std::size_t cell) {
    for (std::uint32_t k = cellStart_[cell]; k < cellStart_[cell + 1]; ++k) {
      const std::uint32_t id = cellItems_[k];
      if (scratch.stamp[id] == scratch.ray) continue;
      scratch.stamp[id] = scratch.ray;
      double t0, t1;
      int face;
      if (id < nSolids) {
        if (hitSolid(solids_[id], o, d, t0, face) && t0 < stop.t) {
          stop.t = t0;
          stopSolid = int(id);
          stopFace = face;
        }
      } else if (id < nSolids + nVolumes) {
        if (intersectVolume(volumes_[id - nSolids].shape, o, d, t0, t1))
          scratch.spans.push_back({t0, t1, id - nSolids});
      } else {
        scratch.zones.push_back(id - nSolids - nVolumes);
      }
    }
  });

  const double tGround = groundHit(o, d);
  if (stopSolid >= 0 && stop.t < tGround) {
    const Solid& s = solids_[stopSolid];
    const Plane& pl = s.planes[stopFace];
    stop.info = s.info;
    stop.info.surface = s.info.surface == Surface::Roof ? pl.face : s.info.surface;
    stop.info.cosIncidence = float(std::fabs(pl.n.dot(d)) / pl.n.norm());
  } else {
    stop.t = tGround;
    const Eigen::Vector3d p = o + tGround * d;
    stop.info = {Surface::Ground, 2, 0, model_.terrain.onCarriageway(p.x(), p.y()) ? 0.12f : 0.3f, float(-d.z())};
    for (std::uint32_t z : scratch.zones)
      if (zones_[z].area.covers(p.x(), p.y())) {
        stop.info.label = zones_[z].label;
        break;
      }
  }
  // Keep what lies above the stop, in the order the pulse meets it.
  auto& spans = scratch.spans;
  spans.erase(std::remove_if(spans.begin(), spans.end(), [&](const VegetationSpan& s) { return s.tIn >= stop.t; }),
              spans.end());
  for (auto& s : spans) s.tOut = std::min(s.tOut, stop.t);
  std::sort(spans.begin(), spans.end(), [](const VegetationSpan& a, const VegetationSpan& b) {
    return a.tIn < b.tIn || (a.tIn == b.tIn && a.volume < b.volume);
  });
  return stop;
}

SurfaceInfo Scene::vegetationAt(std::uint32_t v, const Eigen::Vector3d& p) const {
  const Volume& vol = volumes_[v];
  SurfaceInfo info = vol.info;
  if (vol.before >= 0 && !before_[vol.before].contains(p)) info.label = 4;
  return info;
}

}  // namespace dc3dcd::sim
