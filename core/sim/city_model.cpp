#include "sim/city_model.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/rng.h"

namespace dc3dcd::sim {

Rect Rect::clippedTo(const Rect& o) const {
  return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
}

// ---------------------------------------------------------------------------------------------
// Terrain

Terrain::Terrain(const Rect& extent, double cell, std::vector<double> relief,
                 const std::vector<Street>& streets)
    : extent_(extent), cell_(cell), relief_(std::move(relief)) {
  nx_ = int(std::lround(extent.width() / cell)) + 1;
  ny_ = int(std::lround(extent.height() / cell)) + 1;
  min_ = *std::min_element(relief_.begin(), relief_.end()) - kCurb;
  max_ = *std::max_element(relief_.begin(), relief_.end());
  for (const Street& s : streets) {
    auto& list = s.axis == 0 ? carriageX_ : carriageY_;
    list.emplace_back(s.center - s.carriageHalfWidth, s.center + s.carriageHalfWidth);
  }
  std::sort(carriageX_.begin(), carriageX_.end());
  std::sort(carriageY_.begin(), carriageY_.end());
}

namespace {
// Whether v lies in one of the sorted, disjoint intervals.
bool inIntervals(const std::vector<std::pair<double, double>>& list, double v) {
  auto it = std::upper_bound(list.begin(), list.end(), v,
                             [](double value, const std::pair<double, double>& i) { return value < i.first; });
  return it != list.begin() && v <= std::prev(it)->second;
}
}  // namespace

bool Terrain::onCarriageway(double x, double y) const {
  return inIntervals(carriageX_, x) || inIntervals(carriageY_, y);
}

double Terrain::height(double x, double y) const {
  const double fx = std::clamp((x - extent_.x0) / cell_, 0.0, double(nx_ - 1));
  const double fy = std::clamp((y - extent_.y0) / cell_, 0.0, double(ny_ - 1));
  const int ix = std::min(int(fx), nx_ - 2), iy = std::min(int(fy), ny_ - 2);
  const double ux = fx - ix, uy = fy - iy;
  const double* r = relief_.data() + std::size_t(iy) * nx_ + ix;
  const double h = (1 - uy) * ((1 - ux) * r[0] + ux * r[1]) + uy * ((1 - ux) * r[nx_] + ux * r[nx_ + 1]);
  return onCarriageway(x, y) ? h - kCurb : h;
}

// ---------------------------------------------------------------------------------------------
// Shapes

double BuildingPart::topZ() const {
  const double hx = 0.5 * footprint.width(), hy = 0.5 * footprint.height();
  switch (roof) {
    case RoofShape::Flat: return eaveZ;
    case RoofShape::Gable: return eaveZ + slope * (ridgeAxis == 0 ? hy : hx);
    case RoofShape::Hip: return eaveZ + slope * std::min(hx, hy);
  }
  return eaveZ;
}

bool VegetationVolume::contains(const Eigen::Vector3d& p) const {
  if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) return false;
  const Eigen::Vector3d c = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
  switch (shape) {
    case VolumeShape::Box: return true;
    case VolumeShape::Ellipsoid: return ((p - c).array() / r.array()).square().sum() <= 1.0;
    case VolumeShape::Cone: {
      const double radius = r.x() * (hi.z() - p.z()) / (hi.z() - lo.z());
      return (p.head<2>() - c.head<2>()).squaredNorm() <= radius * radius;
    }
  }
  return false;
}

bool VegetationVolume::covers(double x, double y) const {
  if (shape == VolumeShape::Box) return footprint().contains(x, y);
  const double r = 0.5 * (hi.x() - lo.x());
  const double dx = x - 0.5 * (lo.x() + hi.x()), dy = y - 0.5 * (lo.y() + hi.y());
  return dx * dx + dy * dy <= r * r;
}

// ---------------------------------------------------------------------------------------------
// Layout

namespace {

constexpr double kPi = 3.14159265358979323846;

double uniform(Rng& rng, double a, double b) { return a + (b - a) * uniform01(rng); }
bool chance(Rng& rng, double p) { return uniform01(rng) < p; }

template <class T>
void shuffle(std::vector<T>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[uniformIndex(rng, i)]);
}

// Changes of a kind: the rate applied to the population, but at least the guaranteed minimum.
int instancesWanted(double rate, int population, int minimum) {
  return std::max(minimum, int(std::lround(rate * population)));
}

enum class ParcelUse { Building, Garden, Park, Lot, Parking, Site, Courtyard };
struct Parcel {
  Rect rect;
  ParcelUse use;
};

// A place a car can stand: centre, direction of its length (0: along x), parking lot or street.
struct CarSlot {
  double x, y;
  int axis;
  bool lot;
};

// Spatial hash of plant footprints (10 m cells) so placing thousands of trees stays linear.
class PlantIndex {
 public:
  void add(const Rect& footprint, int id) {
    forCells(footprint, [&](long long key) { cells_[key].push_back(id); });
  }
  template <class F>
  bool anyNear(const Rect& r, F&& conflicts) const {
    bool found = false;
    forCells(r, [&](long long key) {
      auto it = cells_.find(key);
      if (found || it == cells_.end()) return;
      for (int id : it->second)
        if (conflicts(id)) { found = true; return; }
    });
    return found;
  }

 private:
  template <class F>
  void forCells(const Rect& r, F&& f) const {
    const long long i0 = (long long)std::floor(r.x0 / kCell), i1 = (long long)std::floor(r.x1 / kCell);
    const long long j0 = (long long)std::floor(r.y0 / kCell), j1 = (long long)std::floor(r.y1 / kCell);
    for (long long j = j0; j <= j1; ++j)
      for (long long i = i0; i <= i1; ++i) f(j * 1000003LL + i);
  }
  static constexpr double kCell = 10.0;
  std::unordered_map<long long, std::vector<int>> cells_;
};

class CityBuilder {
 public:
  explicit CityBuilder(const CitySimOptions& o)
      : opt_(o), rng_(deriveSeed(o.seed, 1)), changeRng_(deriveSeed(o.seed, 2)), styleRng_(deriveSeed(o.seed, 4)),
        margin_(marginFor(o)) {}

  CityModel build() {
    m_.tile = {0, 0, opt_.size, opt_.size};
    m_.extent = m_.tile.expanded(margin_);
    m_.foliage[0] = opt_.foliage1;
    m_.foliage[1] = opt_.foliage2;
    layStreets();
    makeTerrain();
    layParcels();
    chooseConstructionSites();
    for (const Parcel& p : parcels_) populate(p);
    furnishStreets();
    demolishBuildings();
    changeVegetation();
    parkCars();
    summarize();
    return std::move(m_);
  }

 private:
  // Objects this far outside the tile are laid out too, since they shade it: more than the
  // shadow of the tallest building (its roof included) at the widest scan angle.
  static double marginFor(const CitySimOptions& o) {
    const double tanMax = std::tan(std::max(o.scanAngle1, o.scanAngle2) * kPi / 180);
    return std::max(30.0, 1.2 * (o.maxBuildingHeight + 15) * tanMax);
  }

  // --- streets and terrain ----------------------------------------------------------------------
  void layStreets() {
    for (int axis = 0; axis < 2; ++axis) {
      double pos = -margin_ - uniform(rng_, 0, 40);
      while (pos <= opt_.size + margin_ + 40) {
        Street s;
        s.axis = axis;
        s.center = pos;
        s.halfWidth = uniform(rng_, 5.0, 8.0);
        s.carriageHalfWidth = s.halfWidth - uniform(rng_, 2.0, 3.0);
        m_.streets.push_back(s);
        pos += uniform(rng_, 60, 95);
      }
    }
  }

  void makeTerrain() {
    const Rect& e = m_.extent;
    struct Bump { double x, y, sigma, amplitude; };
    const int count = std::max(3, int(std::lround(5 * e.area() / (260.0 * 260.0))));
    std::vector<Bump> bumps;
    for (int i = 0; i < count; ++i)
      bumps.push_back({uniform(rng_, e.x0 - 50, e.x1 + 50), uniform(rng_, e.y0 - 50, e.y1 + 50),
                       uniform(rng_, 40, 110), opt_.relief * uniform(rng_, -2.5, 3.5)});
    const double gx = opt_.relief * uniform(rng_, -0.012, 0.012), gy = opt_.relief * uniform(rng_, -0.012, 0.012);
    const double azimuth = opt_.slopeAzimuth * kPi / 180;
    const double tx = opt_.slope * std::cos(azimuth), ty = opt_.slope * std::sin(azimuth);
    const double cell = 2.0;
    const int nx = int(std::lround(e.width() / cell)) + 1, ny = int(std::lround(e.height() / cell)) + 1;
    std::vector<double> relief(std::size_t(nx) * ny);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = e.x0 + i * cell, y = e.y0 + j * cell;
        double h = opt_.groundElevation + gx * (x - 0.5 * opt_.size) + gy * (y - 0.5 * opt_.size);
        if (opt_.slope > 0) h += tx * (x - 0.5 * opt_.size) + ty * (y - 0.5 * opt_.size);
        for (const Bump& b : bumps) {
          const double d2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y);
          if (d2 < 16 * b.sigma * b.sigma) h += b.amplitude * std::exp(-0.5 * d2 / (b.sigma * b.sigma));
        }
        relief[std::size_t(j) * nx + i] = h;
      }
    m_.terrain = Terrain(e, cell, std::move(relief), m_.streets);
  }

  // --- blocks and parcels -------------------------------------------------------------------------
  void layParcels() {
    std::vector<const Street*> sx, sy;
    for (const Street& s : m_.streets) (s.axis == 0 ? sx : sy).push_back(&s);
    for (std::size_t i = 0; i + 1 < sx.size(); ++i)
      for (std::size_t j = 0; j + 1 < sy.size(); ++j) {
        const Rect block{sx[i]->center + sx[i]->halfWidth, sy[j]->center + sy[j]->halfWidth,
                         sx[i + 1]->center - sx[i + 1]->halfWidth, sy[j + 1]->center - sy[j + 1]->halfWidth};
        if (!block.overlaps(m_.extent)) continue;
        if (chance(rng_, 0.1)) {
          parcels_.push_back({block, ParcelUse::Park});
          continue;
        }
        if (opt_.courtyardShare > 0 && std::min(block.width(), block.height()) >= 40 &&
            chance(styleRng_, opt_.courtyardShare)) {
          layCourtyardBlock(block);
          continue;
        }
        std::vector<Rect> lots;
        split(block, lots);
        for (const Rect& r : lots) parcels_.push_back({r, chooseUse(r)});
      }
  }

  void split(const Rect& r, std::vector<Rect>& out) {
    const double longSide = std::max(r.width(), r.height());
    if (longSide <= opt_.parcelSize || (longSide <= 1.5 * opt_.parcelSize && chance(rng_, 0.4))) {
      out.push_back(r);
      return;
    }
    const double f = uniform(rng_, 0.38, 0.62);
    if (r.width() >= r.height()) {
      const double x = r.x0 + f * r.width();
      split({r.x0, r.y0, x, r.y1}, out);
      split({x, r.y0, r.x1, r.y1}, out);
    } else {
      const double y = r.y0 + f * r.height();
      split({r.x0, r.y0, r.x1, y}, out);
      split({r.x0, y, r.x1, r.y1}, out);
    }
  }

  ParcelUse chooseUse(const Rect& r) {
    if (std::min(r.width(), r.height()) < 9) return ParcelUse::Garden;
    const double u = uniform01(rng_);
    return u < 0.6 ? ParcelUse::Building : u < 0.8 ? ParcelUse::Garden : u < 0.9 ? ParcelUse::Lot
                                                                                 : ParcelUse::Parking;
  }

  // New buildings rise on parcels that are empty in epoch 1 and lie inside the tile.
  void chooseConstructionSites() {
    const Rect inner = m_.tile.expanded(-3);
    int buildingsInTile = 0;
    std::vector<std::size_t> open, built;
    for (std::size_t i = 0; i < parcels_.size(); ++i) {
      const Parcel& p = parcels_[i];
      const bool building = p.use == ParcelUse::Building || p.use == ParcelUse::Courtyard;
      if (building && m_.tile.contains(p.rect.cx(), p.rect.cy())) ++buildingsInTile;
      if (!p.rect.within(inner) || std::min(p.rect.width(), p.rect.height()) < 10) continue;
      if (p.use == ParcelUse::Building) built.push_back(i);
      else if (!building && p.use != ParcelUse::Park) open.push_back(i);
    }
    shuffle(open, changeRng_);
    shuffle(built, changeRng_);
    open.insert(open.end(), built.begin(), built.end());
    const int wanted = instancesWanted(opt_.buildingChangeRate, buildingsInTile, opt_.minChangeInstances);
    std::vector<std::size_t> partly;  // parcels centred in the tile that reach out of it
    for (std::size_t i = 0; i < parcels_.size(); ++i) {
      const Parcel& p = parcels_[i];
      if (p.use != ParcelUse::Park && p.use != ParcelUse::Courtyard && !p.rect.within(inner) &&
          m_.tile.contains(p.rect.cx(), p.rect.cy()) && std::min(p.rect.width(), p.rect.height()) >= 10)
        partly.push_back(i);
    }
    appendIfShort(open, partly, wanted);
    for (int k = 0; k < wanted && k < int(open.size()); ++k) parcels_[open[k]].use = ParcelUse::Site;
  }

  void populate(const Parcel& p) {
    switch (p.use) {
      case ParcelUse::Building: addBuilding(p.rect, true); break;
      case ParcelUse::Site: addBuilding(p.rect, false); break;
      case ParcelUse::Garden:
        plantTrees(p.rect, 1 + int(uniformIndex(rng_, 3)), rng_, true);
        if (chance(rng_, 0.5)) addHedge(p.rect, rng_, true);
        break;
      case ParcelUse::Park:
        plantTrees(p.rect, std::max(3, int(p.rect.area() / 150)), rng_, true);
        for (int k = 0; k < 2; ++k) addHedge(p.rect, rng_, true);
        break;
      case ParcelUse::Lot:
        if (chance(rng_, 0.3)) plantTrees(p.rect, 1, rng_, true);
        break;
      case ParcelUse::Parking: addParkingSlots(p.rect); break;
      case ParcelUse::Courtyard: addCourtyardBuilding(p.rect); break;
    }
  }

  // --- buildings --------------------------------------------------------------------------------
  void addBuilding(const Rect& parcel, bool existsInEpoch1) {
    Rect fp{parcel.x0 + uniform(rng_, 0.5, 3), parcel.y0 + uniform(rng_, 0.5, 3),
            parcel.x1 - uniform(rng_, 0.5, 3), parcel.y1 - uniform(rng_, 0.5, 3)};
    Building b;
    b.reflectance = uniform(rng_, 0.12, 0.45);
    b.present[0] = existsInEpoch1;
    const double eave = drawEave(uniform01(rng_));
    if (std::min(fp.width(), fp.height()) >= 14 && chance(rng_, opt_.lShapeShare)) {
      // L-shape: a main wing along the long side, a perpendicular wing touching it.
      const bool alongX = fp.width() >= fp.height();
      const double depth = uniform(rng_, 0.45, 0.6) * (alongX ? fp.height() : fp.width());
      const double wing = uniform(rng_, 0.35, 0.5) * (alongX ? fp.width() : fp.height());
      const bool low = chance(rng_, 0.5), left = chance(rng_, 0.5);
      Rect main = fp, side = fp;
      if (alongX) {
        if (low) { main.y1 = fp.y0 + depth; side.y0 = main.y1; } else { main.y0 = fp.y1 - depth; side.y1 = main.y0; }
        if (left) side.x1 = fp.x0 + wing; else side.x0 = fp.x1 - wing;
      } else {
        if (low) { main.x1 = fp.x0 + depth; side.x0 = main.x1; } else { main.x0 = fp.x1 - depth; side.x1 = main.x0; }
        if (left) side.y1 = fp.y0 + wing; else side.y0 = fp.y1 - wing;
      }
      b.parts.push_back(makePart(main, eave));
      b.parts.push_back(makePart(side, std::max(3.0, eave - uniform(rng_, 0, 3))));
    } else {
      b.parts.push_back(makePart(fp, eave));
    }
    m_.buildings.push_back(std::move(b));
  }

  // Most buildings low, a few up to the tallest asked.
  double drawEave(double u) const { return 3 + (opt_.maxBuildingHeight - 3) * std::pow(u, 1.8); }

  // A perimeter block: the block's edge (less a margin) is built as four wings of one depth and
  // one roof around a courtyard garden.
  void layCourtyardBlock(const Rect& block) {
    const double margin = uniform(styleRng_, 0.5, 2.0), depth = uniform(styleRng_, 9, 14);
    const Rect ring = block.expanded(-margin);
    parcels_.push_back({ring, ParcelUse::Courtyard});
    courtyardDepth_.push_back(depth);
    parcels_.push_back({ring.expanded(-depth - 1.0), ParcelUse::Garden});
  }

  void addCourtyardBuilding(const Rect& r) {
    const double d = courtyardDepth_.at(courtyards_++);
    Building b;
    b.reflectance = uniform(rng_, 0.12, 0.45);
    const double eave = std::min(drawEave(uniform01(rng_)), 25.0);  // perimeter blocks are mid-rise
    const Rect wings[4] = {{r.x0, r.y0, r.x1, r.y0 + d},
                           {r.x0, r.y1 - d, r.x1, r.y1},
                           {r.x0, r.y0 + d, r.x0 + d, r.y1 - d},
                           {r.x1 - d, r.y0 + d, r.x1, r.y1 - d}};
    for (const Rect& w : wings) {
      b.parts.push_back(makePart(w, eave));
      b.parts.back().roof = b.parts[0].roof;
      b.parts.back().slope = b.parts[0].slope;
    }
    m_.buildings.push_back(std::move(b));
  }

  BuildingPart makePart(const Rect& fp, double eaveHeight) {
    BuildingPart p;
    p.footprint = fp;
    double lo = 1e300, hi = -1e300;
    for (double x : {fp.x0, fp.x1})
      for (double y : {fp.y0, fp.y1}) {
        const double h = m_.terrain.height(x, y);
        lo = std::min(lo, h);
        hi = std::max(hi, h);
      }
    p.groundZ = lo;
    p.baseZ = lo - 1.0;  // foundations below ground: no gap on sloping terrain
    p.eaveZ = hi + eaveHeight;
    const double shortSide = std::min(fp.width(), fp.height());
    const double u = uniform01(rng_);
    const double flat = opt_.flatRoofShare, wideFlat = 1 - (1 - flat) / 3, gableUpTo = flat + opt_.gableRoofShare * (1 - flat);
    p.roof = (shortSide > 20 && u < wideFlat) || u < flat ? RoofShape::Flat : u < gableUpTo ? RoofShape::Gable : RoofShape::Hip;
    p.slope = std::tan(uniform(rng_, 25, 45) * kPi / 180);
    p.ridgeAxis = fp.width() >= fp.height() ? 0 : 1;
    return p;
  }

  // --- vegetation -------------------------------------------------------------------------------
  VegetationVolume treeCrown(double x, double y, double ground, double maxRadius, Rng& rng) {
    VegetationVolume v;
    double radius, base, height;
    const double size = opt_.crownSize;
    if (chance(rng, opt_.coniferShare) && maxRadius >= 1.3) {
      v.shape = VolumeShape::Cone;  // conifer
      radius = uniform(rng, 1.3, std::max(1.3, std::min(3.0 * size, maxRadius)));
      base = uniform(rng, 0.8, 2.5);
      height = uniform(rng, 5 * size, 11 * size);
    } else {
      v.shape = VolumeShape::Ellipsoid;
      radius = uniform(rng, std::min(1.8 * size, maxRadius), std::min(5.0 * size, maxRadius));
      base = uniform(rng, 1.8, 4);
      height = 2 * radius * uniform(rng, 0.75, 1.2) * opt_.crownAspect;
    }
    v.lo = {x - radius, y - radius, ground + base};
    v.hi = {x + radius, y + radius, ground + base + height};
    return v;
  }

  // Whether a new crown (disc in `footprint`) or hedge (the rectangle) would overlap a plant.
  bool conflicts(const Rect& footprint, bool hedge) const {
    return index_.anyNear(footprint.expanded(0.5), [&](int id) {
      const Plant& o = m_.plants[id];
      for (const auto& c : o.crown) {
        const Rect r = c.footprint();
        if (o.hedge || hedge) {
          if (r.overlaps(footprint)) return true;
        } else if (std::hypot(r.cx() - footprint.cx(), r.cy() - footprint.cy()) <
                   0.85 * 0.5 * (r.width() + footprint.width())) {
          return true;  // crowns may touch a little, as in a real park
        }
      }
      return false;
    });
  }

  // Tries to plant a tree at (x, y); returns its index or -1 if it would overlap another plant.
  int tryTree(double x, double y, double maxRadius, Rng& rng, bool existsInEpoch1) {
    if (maxRadius < 1.3) return -1;
    Plant t;
    t.groundZ = m_.terrain.height(x, y);
    t.crown[0] = t.crown[1] = treeCrown(x, y, t.groundZ, maxRadius, rng);
    if (conflicts(t.crown[0].footprint(), false)) return -1;
    t.trunkRadius = 0.1 + 0.04 * 0.5 * t.crown[0].footprint().width();
    t.present[0] = existsInEpoch1;
    return addPlant(std::move(t));
  }

  int addPlant(Plant p) {
    const int id = int(m_.plants.size());
    Rect fp = p.crown[0].footprint();
    const Rect fp1 = p.crown[1].footprint();
    fp = {std::min(fp.x0, fp1.x0), std::min(fp.y0, fp1.y0), std::max(fp.x1, fp1.x1), std::max(fp.y1, fp1.y1)};
    index_.add(fp, id);
    m_.plants.push_back(std::move(p));
    return id;
  }

  int plantTrees(const Rect& r, int count, Rng& rng, bool existsInEpoch1) {
    int planted = 0;
    for (int attempt = 0; attempt < 6 * count && planted < count; ++attempt) {
      const double x = uniform(rng, r.x0 + 1.5, r.x1 - 1.5), y = uniform(rng, r.y0 + 1.5, r.y1 - 1.5);
      // Crowns stay inside the parcel (half a metre off its edge): no crown inside a house.
      const double room = std::min({x - r.x0, r.x1 - x, y - r.y0, r.y1 - y}) - 0.5;
      if (tryTree(x, y, room, rng, existsInEpoch1) >= 0) ++planted;
    }
    return planted;
  }

  // A hedge along one edge of a parcel, just inside it.
  int addHedge(const Rect& r, Rng& rng, bool existsInEpoch1) {
    const int edge = int(uniformIndex(rng, 4));
    const double thick = uniform(rng, 0.8, 1.4), height = uniform(rng, 1.0, 2.2), inset = 0.3;
    Rect fp = r;
    if (edge == 0) fp = {r.x0 + 1, r.y0 + inset, r.x1 - 1, r.y0 + inset + thick};
    if (edge == 1) fp = {r.x0 + 1, r.y1 - inset - thick, r.x1 - 1, r.y1 - inset};
    if (edge == 2) fp = {r.x0 + inset, r.y0 + 1, r.x0 + inset + thick, r.y1 - 1};
    if (edge == 3) fp = {r.x1 - inset - thick, r.y0 + 1, r.x1 - inset, r.y1 - 1};
    if (fp.area() <= 0 || conflicts(fp, true)) return -1;
    double lo = 1e300, hi = -1e300;
    for (double x : {fp.x0, fp.cx(), fp.x1})
      for (double y : {fp.y0, fp.cy(), fp.y1}) {
        lo = std::min(lo, m_.terrain.height(x, y));
        hi = std::max(hi, m_.terrain.height(x, y));
      }
    Plant h;
    h.hedge = true;
    h.groundZ = lo;
    h.crown[0].shape = VolumeShape::Box;
    h.crown[0].lo = {fp.x0, fp.y0, lo - 0.2};
    h.crown[0].hi = {fp.x1, fp.y1, hi + height};
    h.crown[1] = h.crown[0];
    h.present[0] = existsInEpoch1;
    return addPlant(std::move(h));
  }

  // --- streets: trees on sidewalks, parking lanes, traffic -----------------------------------
  bool nearCrossing(const Street& s, double along, double clearance) const {
    for (const Street& o : m_.streets)
      if (o.axis != s.axis && std::fabs(along - o.center) < o.halfWidth + clearance) return true;
    return false;
  }

  Eigen::Vector2d onStreet(const Street& s, double along, double offset) const {
    return s.axis == 0 ? Eigen::Vector2d(s.center + offset, along) : Eigen::Vector2d(along, s.center + offset);
  }

  void furnishStreets() {
    const double lo = m_.extent.x0, hi = m_.extent.x1;  // the extent is square
    for (const Street& s : m_.streets) {
      const int carAxis = 1 - s.axis;
      if (chance(rng_, opt_.streetTreeShare)) {
        const double sidewalk = 0.5 * (s.halfWidth + s.carriageHalfWidth);
        for (double side : {-1.0, 1.0})
          for (double a = lo + uniform(rng_, 0, 10); a < hi; a += uniform(rng_, 8, 12)) {
            if (nearCrossing(s, a, 3)) continue;
            const Eigen::Vector2d p = onStreet(s, a, side * sidewalk);
            const int id = tryTree(p.x(), p.y(), uniform(rng_, 1.8, 3.2), rng_, true);
            if (id >= 0) pruneHigh(m_.plants[id]);
          }
      }
      for (double side : {-1.0, 1.0})
        for (double a = lo + uniform(rng_, 0, 6); a < hi; a += 6.0) {
          if (nearCrossing(s, a, 4)) continue;
          const Eigen::Vector2d p = onStreet(s, a, side * (s.carriageHalfWidth - 1.1));
          slots_.push_back({p.x(), p.y(), carAxis, false});
        }
      // Traffic: driving cars are never the same in two epochs (mobile objects in epoch 2); about
      // one per 300 m of street at the default turnover.
      for (int epoch = 0; epoch < 2; ++epoch) {
        const double perMetre = opt_.mobileObjectRate / 0.3 / 300.0 * opt_.carDensity;
        const int count = int(std::lround((hi - lo) * perMetre * uniform(rng_, 0.5, 1.5)));
        for (int k = 0; k < count; ++k) {
          const double a = uniform(rng_, lo, hi);
          if (nearCrossing(s, a, 2)) continue;
          const Eigen::Vector2d p = onStreet(s, a, (chance(rng_, 0.5) ? -1.0 : 1.0) * 1.6);
          Car c = makeCar(p.x(), p.y(), carAxis, rng_);
          c.present[0] = epoch == 0;
          c.present[1] = epoch == 1;
          m_.cars.push_back(c);
        }
      }
    }
  }

  // Street trees are pruned high, above the parked cars (broad-leaved ones: conifers stay).
  static void pruneHigh(Plant& tree) {
    if (tree.crown[0].shape != VolumeShape::Ellipsoid) return;
    auto& c = tree.crown;
    const double lift = std::max(0.0, tree.groundZ + 3.0 - c[0].lo.z());
    c[0].lo.z() += lift;
    c[0].hi.z() += lift;
    c[1] = c[0];
  }

  void addParkingSlots(const Rect& parcel) {
    const Rect r = parcel.expanded(-1.0);
    const bool rowsAlongX = r.width() >= r.height();
    const double along0 = rowsAlongX ? r.x0 : r.y0, along1 = rowsAlongX ? r.x1 : r.y1;
    const double across0 = rowsAlongX ? r.y0 : r.x0, across1 = rowsAlongX ? r.y1 : r.x1;
    for (double row = across0; row + 5.2 <= across1; row += 5.2 + 6.0)
      for (double a = along0; a + 2.6 <= along1; a += 2.6) {
        const double u = a + 1.3, v = row + 2.6;
        slots_.push_back({rowsAlongX ? u : v, rowsAlongX ? v : u, rowsAlongX ? 1 : 0, true});
      }
  }

  Car makeCar(double x, double y, int axis, Rng& rng) {
    const bool van = chance(rng, 0.1);
    const double length = van ? uniform(rng, 4.8, 5.4) : uniform(rng, 3.9, 4.8);
    const double width = van ? 1.95 : uniform(rng, 1.7, 1.85);
    Car c;
    c.groundZ = m_.terrain.height(x, y) - 0.05;
    c.bodyHeight = van ? uniform(rng, 1.8, 2.1) : uniform(rng, 0.75, 0.95);
    c.cabinHeight = van ? 0.0 : uniform(rng, 0.45, 0.65);
    c.reflectance = uniform(rng, 0.1, 0.6);
    const double cabinLength = length * uniform(rng, 0.45, 0.6), shift = uniform(rng, -0.3, 0.1) * length;
    const double hl = 0.5 * length, hw = 0.5 * width, cl = 0.5 * cabinLength, cw = hw - 0.1;
    if (axis == 0) {
      c.body = {x - hl, y - hw, x + hl, y + hw};
      c.cabin = {x + shift - cl, y - cw, x + shift + cl, y + cw};
    } else {
      c.body = {x - hw, y - hl, x + hw, y + hl};
      c.cabin = {x - cw, y + shift - cl, x + cw, y + shift + cl};
    }
    return c;
  }

  // --- changes ------------------------------------------------------------------------------------
  // With edgeChanges, when the candidates wholly inside the tile are fewer than wanted (a small
  // tile, big parcels), the next best ones are drawn too (shuffled).
  void appendIfShort(std::vector<std::size_t>& candidates, std::vector<std::size_t>& fallback, int wanted) {
    if (!opt_.edgeChanges || int(candidates.size()) >= wanted) return;
    shuffle(fallback, changeRng_);
    candidates.insert(candidates.end(), fallback.begin(), fallback.end());
  }

  void demolishBuildings() {
    const Rect inner = m_.tile.expanded(-2);
    int inTile = 0;
    std::vector<std::size_t> candidates, partly;  // wholly inside the tile; centred in it
    for (std::size_t i = 0; i < m_.buildings.size(); ++i) {
      const Building& b = m_.buildings[i];
      if (!b.present[0]) continue;
      const bool centred = m_.tile.contains(b.parts[0].footprint.cx(), b.parts[0].footprint.cy());
      inTile += centred;
      bool inside = true;
      for (const auto& p : b.parts) inside = inside && p.footprint.within(inner);
      if (inside) candidates.push_back(i);
      else if (centred) partly.push_back(i);
    }
    shuffle(candidates, changeRng_);
    const int wanted = instancesWanted(opt_.buildingChangeRate, inTile, opt_.minChangeInstances);
    appendIfShort(candidates, partly, wanted);
    for (int k = 0; k < wanted && k < int(candidates.size()); ++k) m_.buildings[candidates[k]].present[1] = false;
  }

  void changeVegetation() {
    const Rect inner = m_.tile.expanded(-1);
    std::vector<std::size_t> trees, hedges, partlyTrees;
    for (std::size_t i = 0; i < m_.plants.size(); ++i) {
      const Plant& p = m_.plants[i];
      const Rect f = p.crown[0].footprint();
      if (f.within(inner)) (p.hedge ? hedges : trees).push_back(i);
      else if (!p.hedge && m_.tile.contains(f.cx(), f.cy())) partlyTrees.push_back(i);
    }
    shuffle(trees, changeRng_);
    shuffle(hedges, changeRng_);
    // Growth is the commonest vegetation change: twice as many trees grow as vanish.
    const int n = instancesWanted(opt_.vegetationChangeRate, int(trees.size()), opt_.minChangeInstances);
    appendIfShort(trees, partlyTrees, 3 * n);
    const int nRemoved = std::min<int>(n, int(trees.size()));
    const int nGrown = std::min<int>(2 * n, int(trees.size()) - nRemoved);
    for (int k = 0; k < nRemoved; ++k) m_.plants[trees[k]].present[1] = false;
    for (int k = nRemoved; k < nRemoved + nGrown; ++k) grow(m_.plants[trees[k]]);

    std::vector<Rect> room;  // where new vegetation may grow: gardens, parks, empty lots
    for (const Parcel& p : parcels_)
      if ((p.use == ParcelUse::Garden || p.use == ParcelUse::Park || p.use == ParcelUse::Lot) &&
          p.rect.within(inner) && std::min(p.rect.width(), p.rect.height()) >= 5)
        room.push_back(p.rect);
    int planted = 0;
    if (!room.empty()) {
      for (int attempt = 0; attempt < 200 * std::max(1, n) && planted < n; ++attempt)
        planted += plantTrees(room[uniformIndex(changeRng_, room.size())], 1, changeRng_, false);

      const int hedgeChanges = instancesWanted(opt_.vegetationChangeRate, int(hedges.size()),
                                               opt_.minChangeInstances > 0 ? 1 : 0);
      for (int k = 0; k < hedgeChanges && k < int(hedges.size()); ++k) m_.plants[hedges[k]].present[1] = false;
      int newHedges = 0;
      for (int attempt = 0; attempt < 50 * std::max(1, hedgeChanges) && newHedges < hedgeChanges; ++attempt)
        newHedges += addHedge(room[uniformIndex(changeRng_, room.size())], changeRng_, false) >= 0;
    }
    if (opt_.edgeChanges && planted < n) plantWhereRoomIsShort(n - planted);
  }

  // New trees when the gardens, parks and lots wholly inside the tile had too little room: in
  // the parts of the others inside it, then on the sidewalks (new street trees).
  void plantWhereRoomIsShort(int count) {
    const Rect inner = m_.tile.expanded(-1);
    std::vector<Rect> room;
    for (const Parcel& p : parcels_) {
      const Rect r = p.rect.clippedTo(inner);
      if ((p.use == ParcelUse::Garden || p.use == ParcelUse::Park || p.use == ParcelUse::Lot) && !p.rect.within(inner) &&
          std::min(r.width(), r.height()) >= 5)
        room.push_back(r);
    }
    int planted = 0;
    for (int attempt = 0; !room.empty() && attempt < 200 * count && planted < count; ++attempt)
      planted += plantTrees(room[uniformIndex(changeRng_, room.size())], 1, changeRng_, false);
    for (int attempt = 0; attempt < 200 * count && planted < count; ++attempt) {
      const Street& s = m_.streets[uniformIndex(changeRng_, m_.streets.size())];
      const double along = uniform(changeRng_, inner.x0, inner.x1);  // the tile is square
      if (nearCrossing(s, along, 3)) continue;
      const double side = chance(changeRng_, 0.5) ? -1.0 : 1.0;
      const Eigen::Vector2d p = onStreet(s, along, side * 0.5 * (s.halfWidth + s.carriageHalfWidth));
      const double room = std::min({p.x() - inner.x0, inner.x1 - p.x(), p.y() - inner.y0, inner.y1 - p.y()});
      const int id = tryTree(p.x(), p.y(), std::min(room, uniform(changeRng_, 1.8, 3.2)), changeRng_, false);
      if (id < 0) continue;
      pruneHigh(m_.plants[id]);
      ++planted;
    }
  }

  void grow(Plant& tree) {
    tree.grown = true;
    VegetationVolume& c = tree.crown[1];
    const double f = uniform(changeRng_, 1.2, 1.4), up = uniform(changeRng_, 2.0, 3.5);
    const double r = 0.5 * (c.hi.x() - c.lo.x()) * f, x = 0.5 * (c.lo.x() + c.hi.x()), y = 0.5 * (c.lo.y() + c.hi.y());
    c.lo.head<2>() = Eigen::Vector2d(x - r, y - r);
    c.hi = {x + r, y + r, c.hi.z() + up};
  }

  // Parking turnover: a share of the epoch-1 cars leave, as many arrive in free slots, so that
  // the occupancy stays the same; a car that arrived or moved is a mobile object.
  void parkCars() {
    const double q = opt_.mobileObjectRate;
    int arrivalsInTile = 0;
    std::vector<std::size_t> freeInTile;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      const CarSlot& s = slots_[i];
      const double occupancy = std::min(0.95, (s.lot ? 0.6 : 0.35) * opt_.carDensity);
      const double arrival = occupancy * q / (1 - occupancy + occupancy * q);
      bool free2 = true;
      if (chance(changeRng_, occupancy)) {
        Car c = makeCar(s.x, s.y, s.axis, changeRng_);
        free2 = chance(changeRng_, q);
        c.present[1] = !free2;
        m_.cars.push_back(c);
      }
      const bool inTile = m_.tile.expanded(-3).contains(s.x, s.y);
      if (free2 && chance(changeRng_, arrival)) {
        arrive(s);
        arrivalsInTile += inTile;
      } else if (free2 && inTile) {
        freeInTile.push_back(i);
      }
    }
    shuffle(freeInTile, changeRng_);
    for (std::size_t k = 0; arrivalsInTile < opt_.minChangeInstances && k < freeInTile.size(); ++k, ++arrivalsInTile)
      arrive(slots_[freeInTile[k]]);
  }

  void arrive(const CarSlot& s) {
    Car c = makeCar(s.x, s.y, s.axis, changeRng_);
    c.present[0] = false;
    m_.cars.push_back(c);
  }

  // --- summary ------------------------------------------------------------------------------------
  void summarize() {
    CitySimSummary& s = m_.summary;
    const Rect& tile = m_.tile;
    for (const Building& b : m_.buildings) {
      if (!tile.contains(b.parts[0].footprint.cx(), b.parts[0].footprint.cy())) continue;
      s.buildings1 += b.present[0];
      s.buildings2 += b.present[1];
      s.changeInstances[1] += !b.present[0] && b.present[1];
      s.changeInstances[2] += b.present[0] && !b.present[1];
    }
    for (const Building& b : m_.buildings) {
      if (!b.present[0]) continue;
      for (const BuildingPart& p : b.parts) {
        const Rect& f = p.footprint;
        s.roofArea1 += f.clippedTo(tile).area();
        const double wall = p.eaveZ - p.groundZ;
        const double inX = std::max(0.0, std::min(f.x1, tile.x1) - std::max(f.x0, tile.x0));
        const double inY = std::max(0.0, std::min(f.y1, tile.y1) - std::max(f.y0, tile.y0));
        for (double y : {f.y0, f.y1}) s.facadeArea1 += (y >= 0 && y <= tile.y1 ? inX : 0.0) * wall;
        for (double x : {f.x0, f.x1}) s.facadeArea1 += (x >= 0 && x <= tile.x1 ? inY : 0.0) * wall;
      }
    }
    for (const Plant& p : m_.plants) {
      const Rect f = p.crown[0].footprint();
      if (!tile.contains(f.cx(), f.cy())) continue;
      (p.hedge ? s.hedges1 : s.trees1) += p.present[0];
      (p.hedge ? s.hedges2 : s.trees2) += p.present[1];
      s.changeInstances[3] += !p.present[0] && p.present[1];
      s.changeInstances[4] += p.present[0] && p.present[1] && p.grown;
      s.changeInstances[5] += p.present[0] && !p.present[1];
    }
    for (const Car& c : m_.cars) {
      if (!tile.contains(c.body.cx(), c.body.cy())) continue;
      s.cars1 += c.present[0];
      s.cars2 += c.present[1];
      s.changeInstances[6] += !c.present[0] && c.present[1];
    }
  }

  const CitySimOptions& opt_;
  Rng rng_, changeRng_;  // the layout's stream and the changes' stream
  Rng styleRng_;         // choices that only options off their defaults make (courtyards)
  double margin_;
  CityModel m_;
  std::vector<double> courtyardDepth_;  // per courtyard parcel, in order
  std::size_t courtyards_ = 0;
  std::vector<Parcel> parcels_;
  std::vector<CarSlot> slots_;
  PlantIndex index_;
};

}  // namespace

CityModel buildCityModel(const CitySimOptions& options) { return CityBuilder(options).build(); }

}  // namespace dc3dcd::sim
