// One epoch of the simulated city as the laser sees it: convex solids (building parts, car bodies
// and cabins, tree trunks), porous vegetation volumes (crowns, hedges), ground zones that carry
// the change label of vanished objects, and the terrain. Items are binned in a 2-D grid so that a
// ray only tests the items of the cells its plan projection crosses (no brute force over objects).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/city_model.h"

namespace dc3dcd::sim {

// What a pulse hit; exported as "sim_surface" when asked.
enum class Surface : std::uint8_t { Ground = 0, Roof = 1, Facade = 2, Crown = 3, Hedge = 4, Trunk = 5, Car = 6 };

// What a return knows about the surface it came from.
struct SurfaceInfo {
  Surface surface = Surface::Ground;
  std::uint8_t classification = 2;  // ASPRS
  std::int32_t label = 0;           // Urb3DCD change class (always 0 in epoch 1)
  float reflectance = 0.3f;
  float cosIncidence = 1.0f;        // |cos| of the angle between the ray and the surface normal
};

// Where a ray ends: the first solid it enters, or the ground.
struct RayStop {
  double t = 0;
  SurfaceInfo info;
};

struct VegetationSpan {
  double tIn, tOut;
  std::uint32_t volume;
};

// Scratch space of one caller (so several threads may cast in one scene).
struct RayScratch {
  std::vector<std::uint32_t> stamp;  // per item: last ray that tested it
  std::uint32_t ray = 0;
  std::vector<std::uint32_t> zones;
  std::vector<VegetationSpan> spans;  // filled by cast(): sorted by tIn, clipped to the stop
};

class Scene {
 public:
  // epoch 0 or 1; labels are only set for epoch 1 (the second epoch).
  Scene(const CityModel& model, int epoch);

  double top() const { return top_; }        // above every object
  double bottom() const { return bottom_; }  // below the lowest ground
  const Terrain& terrain() const { return model_.terrain; }

  // Casts o + t d (d unit and downward, o.z >= top()) to the ground.
  RayStop cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, RayScratch& scratch) const;

  // The return of a pulse at p inside vegetation volume v (a grown crown labels what lies
  // outside its epoch-1 crown as vegetation growth).
  SurfaceInfo vegetationAt(std::uint32_t v, const Eigen::Vector3d& p) const;
  // Extinction coefficient of volume v (interactions per metre of path).
  double extinction(std::uint32_t v) const { return volumes_[v].extinction; }

 private:
  struct Plane {
    Eigen::Vector3d n;  // inside: n . p <= d
    double d;
    Surface face;
  };
  struct Solid {
    Plane planes[9];
    int count = 0;
    Rect box;
    SurfaceInfo info;
  };
  struct Volume {
    VegetationVolume shape;
    int before = -1;  // index in before_ of the epoch-1 crown of a grown tree
    double extinction = 0.5;
    SurfaceInfo info;
  };
  struct Zone {
    VegetationVolume area;  // only its plan: disc or rectangle (see VegetationVolume::covers)
    std::int32_t label;
  };

  void addBuilding(const Building& b, int epoch);
  void addCar(const Car& c, int epoch);
  void addPlant(const Plant& p, int epoch);
  Solid box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Surface side, Surface topFace) const;
  void binItems();
  bool hitSolid(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t, int& face) const;
  double groundHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const;
  template <class F>
  void forCellsOnSegment(double x0, double y0, double x1, double y1, F&& visit) const;

  const CityModel& model_;
  std::vector<Solid> solids_;
  std::vector<Volume> volumes_;
  std::vector<VegetationVolume> before_;
  std::vector<Zone> zones_;
  double top_ = 0, bottom_ = 0;
  // Bins: items are solids [0, S), volumes [S, S + V), zones [S + V, S + V + Z).
  double cell_ = 4.0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cellStart_, cellItems_;
};

}  // namespace dc3dcd::sim
