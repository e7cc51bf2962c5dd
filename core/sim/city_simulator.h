// The embedded default data: a deterministic synthetic bi-temporal city tile, scanned twice by a
// simulated airborne LiDAR, standing in for Urb3DCD-V2 (simulated ALS over a city model, change
// labels on every epoch-2 point). Same options and seed -> bit-identical clouds, whatever the
// number of threads (the scan runs in parallel blocks, each on its own random stream).
//
// How it is made (sim/city_model.h, sim/scene.h, sim/als_survey.h): a street grid on smooth
// relief, blocks split into parcels (buildings with flat / gable / hip roofs and L-shapes,
// gardens and parks with broad-leaved and conifer trees and hedges, empty lots, parking lots),
// street trees, parked and driving cars; epoch 2 demolishes and builds, removes, grows and plants
// vegetation, and turns the cars over. Each epoch is scanned from its own flight lines (heading,
// altitude, density, noise, line placement differ): pulses on a jittered grid, across-track rays
// within +-15 deg, first solid or ground hit, vegetation as a porous medium with multiple returns.
//
// Both epochs carry `label_ch` (int32, as Urb3DCD where both files have it: all 0 in epoch 1) with
// Urb3DCD's classes (reference-method.md §1.2) on epoch 2:
//   0 unchanged, 1 new building, 2 demolition (epoch-2 GROUND points inside a vanished building's
//   footprint), 3 new vegetation (new trees / hedges), 4 vegetation growth (points of a grown crown
//   that lie OUTSIDE its epoch-1 crown; the points inside it stay 0), 5 missing vegetation (ground
//   points under a vanished crown or hedge), 6 mobile object (cars of epoch 2 that were not parked
//   there in epoch 1: arrived, moved or driving). The ground where a car left stays 0.
// Plus LAS-like channels: intensity (uint16), return_number / number_of_returns (uint8, several
// returns in canopies), classification (ASPRS: 2 ground, 4 hedges, 5 trees, 6 buildings,
// 1 cars), scan_angle (int8 degrees), gps_time (double, increasing along each flight line and in
// point order), point_source_id (uint16 flight line: 101.. in epoch 1, 201.. in epoch 2).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "common/rng.h"

namespace dc3dcd {

struct CitySimOptions {
  std::uint64_t seed = kDefaultSeed;
  // Side of the square tile in metres. 200 m gives ~200 k points per epoch (a demo in seconds);
  // 1000 m gives ~5-6 M (benchmarks). Accepted: 20..4000 m.
  double size = 200;
  // Pulse density on open horizontal ground (pulses / m^2 = points / m^2 there). Urb3DCD-V2's
  // low-density "Lidar05" sub-dataset is sparser (0.5 pt/m^2 by its name; not checked here); 5-6
  // keep a 200 m tile meaningful at the reference's 1 m subsampling while staying small (the
  // reference's r = 50 m cylinders then hold ~40 k raw points). Accepted: (0, 100].
  double density1 = 5.0, density2 = 6.0;
  // Range noise (1 sigma, metres, along the laser ray). Accepted: [0, 1].
  double noise1 = 0.03, noise2 = 0.05;
  // Fraction of buildings demolished; as many new buildings rise on empty lots. [0, 0.5].
  double buildingChangeRate = 0.06;
  // Fraction of trees removed (twice as many grow), and new trees per existing tree. [0, 0.5].
  double vegetationChangeRate = 0.1;
  // Fraction of epoch-1 parked cars gone in epoch 2 (as many arrive in other slots); the traffic
  // on the streets scales with it too (0: no mobile objects at all). [0, 1].
  double mobileObjectRate = 0.3;
  // Every change class gets at least this many instances when the tile has room (a 200 m tile
  // always has), so tests and the demo can evaluate all six change classes. [0, 100].
  int minChangeInstances = 2;
  // Lower-left corner of the tile in absolute coordinates (Lambert-93, Lyon: Urb3DCD's city);
  // the ground lies around `groundElevation` metres. A point's absolute position is origin +
  // (x, y, z) with x, y in [0, size) and z its elevation: the clouds' origin is `origin`.
  Eigen::Vector3d origin{842000.0, 6519000.0, 0.0};
  double groundElevation = 170.0;
  // Adds "sim_surface" (uint8: 0 ground, 1 roof, 2 facade, 3 tree crown, 4 hedge, 5 trunk, 6 car)
  // to both clouds: ground truth of what each pulse hit, for tests and inspection.
  bool surfaceAttribute = false;
};

// What the generator put in the tile, for descriptions and tests.
struct CitySimSummary {
  int buildings1 = 0, buildings2 = 0, trees1 = 0, trees2 = 0, hedges1 = 0, hedges2 = 0;
  int cars1 = 0, cars2 = 0;
  // Change instances, by class: [1] new buildings, [2] demolitions, [3] new trees and hedges,
  // [4] grown trees, [5] removed trees and hedges, [6] cars new in epoch 2.
  int changeInstances[7] = {0, 0, 0, 0, 0, 0, 0};
  // Epoch 1, inside the tile: roof area in plan and facade area (m^2), flight lines.
  double roofArea1 = 0, facadeArea1 = 0;
  int flightLines1 = 0, flightLines2 = 0;
};

struct SimulatedPair {
  PointCloud epoch1, epoch2;
  std::string description;  // a few lines: seed, tile, densities, counts of objects and changes
  CitySimSummary summary;
};

// Throws UsageError naming the option when a value is out of its accepted range.
void validateCitySimOptions(const CitySimOptions& options);

SimulatedPair simulateCityPair(const CitySimOptions& options, Progress& progress = noProgress());

}  // namespace dc3dcd
