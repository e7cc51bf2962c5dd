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
// Every survey and city parameter is an option (citySimParameters(): side-lap, cross strips,
// planimetric errors, leaf-off, roof mix, courtyards, relief, trees, cars...);
// variedCitySimOptions draws them all from the ranges real campaigns span, so that what is tuned
// on simulated pairs is tuned to a variety of campaigns rather than to one simulator's habits.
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
#include <limits>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "common/rng.h"

namespace dc3dcd {

// Values of an option that say "none" (cross strips) or "drawn from the seed" (headings).
constexpr double kNone = std::numeric_limits<double>::quiet_NaN(), kFromSeed = kNone;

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
  // The rest of each survey (…1: epoch 1, …2: epoch 2). Flying height above the mean ground (m)
  // and half field of view of the across-track scanner (degrees): together the swath width.
  double altitude1 = 500, altitude2 = 650;
  double scanAngle1 = 15, scanAngle2 = 15;
  // Side-lap: the share of a swath that the neighbouring line flies again; there the ground gets
  // the pulses of both lines (twice the density). 0: strips just touch.
  double sideLap1 = 0, sideLap2 = 0;
  // Heading of the flight lines, degrees counter-clockwise from +x. NaN: drawn from the seed
  // (epoch 2 then 25-65 degrees off epoch 1).
  double heading1 = kFromSeed, heading2 = kFromSeed;
  // Cross strips: a second set of lines in the same epoch at this heading, each set flying half
  // the density (so open ground still gets density1 / density2). NaN: none.
  double crossHeading1 = kNone, crossHeading2 = kNone;
  // Planimetric error (m): each pulse's points shifted in plan (1 sigma per axis), and each flight
  // line shifted as a whole by this distance in a direction of its own.
  double jitter1 = 0, jitter2 = 0, stripOffset1 = 0, stripOffset2 = 0;
  // Foliage of broad-leaved crowns: 1 leaf-on (about a third of the pulses that enter a crown
  // reach the ground), 0.3 leaf-off (bare branches: most do). Conifers and hedges keep theirs.
  double foliage1 = 1, foliage2 = 1;

  // The city. Eaves rise 3 + (H - 3) u^1.8 metres above ground, u uniform: most buildings low,
  // a few up to H = maxBuildingHeight.
  double maxBuildingHeight = 30;
  // Roofs: flat on this share of the buildings under 20 m wide (on 1 - (1 - share) / 3 of the
  // wider ones); of the pitched ones, this share gabled, the rest hipped (wide ones all hipped).
  double flatRoofShare = 0.4, gableRoofShare = 7.0 / 12;
  // L-shaped buildings, among those at least 14 m wide.
  double lShapeShare = 0.35;
  // Blocks are split into parcels whose long side is at most this (some up to 1.5 times); a
  // building fills its parcel but a 0.5-3 m margin, so this sets the footprint sizes.
  double parcelSize = 24;
  // City blocks built as one perimeter building (four wings) around a courtyard garden.
  double courtyardShare = 0;
  // Relief: the amplitude factor of the smooth bumps (-2.5..3.5 m) and the gentle gradient (up to
  // 1.2 %) of the default terrain; plus a tilted plane of gradient `slope` (m/m) rising towards
  // `slopeAzimuth` (degrees counter-clockwise from +x).
  double relief = 1, slope = 0, slopeAzimuth = 0;
  // Trees: the share of conifers; crown sizes (radii of 1.8-5 m for broad-leaved crowns, conifers
  // up to 3 m wide and 5-11 m tall) and the height / diameter of broad-leaved crowns (0.75-1.2),
  // as factors; the share of streets lined with trees.
  double coniferShare = 0.25, crownSize = 1, crownAspect = 1, streetTreeShare = 0.4;
  // Cars: a factor on parking occupancy (35 % of street slots, 60 % of lot slots; at most 95 %)
  // and on the traffic.
  double carDensity = 1;
  // > 0: the tile size is chosen so that epoch 2 holds about this many points (from the survey's
  // pulses over the tile, corrected by one or two more simulations when it misses by over 10 %);
  // `size` is then ignored. SimulatedPair::options holds the size chosen.
  double targetPoints2 = 0;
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
  // When the objects wholly inside the tile are too few for minChangeInstances (small tiles, big
  // parcels), take those centred in it too, plant new trees in the parts of gardens inside it and
  // on sidewalks. Off by default (the pairs of earlier versions stay as they were); on with --vary.
  bool edgeChanges = false;
  // Lower-left corner of the tile in absolute coordinates (Lambert-93, Lyon: Urb3DCD's city);
  // the ground lies around `groundElevation` metres. A point's absolute position is origin +
  // (x, y, z) with x, y in [0, size) and z its elevation: the clouds' origin is `origin`.
  Eigen::Vector3d origin{842000.0, 6519000.0, 0.0};
  double groundElevation = 170.0;
  // Adds "sim_surface" (uint8: 0 ground, 1 roof, 2 facade, 3 tree crown, 4 hedge, 5 trunk, 6 car)
  // to both clouds: ground truth of what each pulse hit, for tests and inspection.
  bool surfaceAttribute = false;
  // Set by variedCitySimOptions (for the description): the parameters were drawn from varySeed.
  bool varied = false;
  std::uint64_t varySeed = 0;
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
  // A few lines: seed, tile, every survey and city parameter (as options), counts of objects and
  // changes.
  std::string description;
  CitySimSummary summary;
  // The options as simulated: the size a target chose, the headings drawn from the seed.
  // Simulating them again gives the same pair.
  CitySimOptions options;
};

// One numeric option of the simulation, for validation, the command line, records and
// descriptions alike: its name (`--name` on the command line), its JSON key, its field, the
// range it accepts and a line of help. Where NaN is accepted (kNone, kFromSeed), `nanWord` is
// how the command line and the description spell it.
struct CitySimParameter {
  const char* name;
  const char* jsonKey;
  double CitySimOptions::*field;
  double lo, hi;
  bool openLow;         // (lo, hi] rather than [lo, hi]
  const char* nanWord;  // nullptr: NaN refused
  const char* help;
};
const std::vector<CitySimParameter>& citySimParameters();

// The options of `base` with every survey and city parameter drawn from broad ranges, as real
// campaigns vary (deterministic in varySeed; base keeps its seed, which still lays out the
// city, its size or target, origin and other fields). The ranges are in city_simulator.cpp.
CitySimOptions variedCitySimOptions(std::uint64_t varySeed, CitySimOptions base);

// Throws UsageError naming the option when a value is out of its accepted range.
void validateCitySimOptions(const CitySimOptions& options);

SimulatedPair simulateCityPair(const CitySimOptions& options, Progress& progress = noProgress());

}  // namespace dc3dcd
