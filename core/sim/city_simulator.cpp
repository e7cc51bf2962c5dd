#include "sim/city_simulator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.h"
#include "sim/als_survey.h"
#include "sim/city_model.h"
#include "sim/scene.h"

namespace dc3dcd {

namespace {

using O = CitySimOptions;

// Epoch-2 points per pulse over the tile, to size a tile from a target before any simulation:
// canopies give a few more returns (1.01-1.09 over 12 varied pairs, 1.04 the default pair).
constexpr double kPointsPerPulse = 1.04;

std::string formatNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

void requireRange(const std::string& name, double value, double lo, double hi, bool openLow = false) {
  const bool ok = std::isfinite(value) && (openLow ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    std::ostringstream s;
    s << "city simulator: " << name << " must be in " << (openLow ? "(" : "[") << lo << ", " << hi << "], got "
      << value;
    throw UsageError(s.str());
  }
}

}  // namespace

const std::vector<CitySimParameter>& citySimParameters() {
  static const std::vector<CitySimParameter> table = {
      {"size", "size_m", &O::size, 20, 4000, false, nullptr, "Side of the square tile, metres"},
      {"target-points", "target_points2", &O::targetPoints2, 0, 4e8, false, nullptr,
       "Choose the size for about this many epoch-2 points (0: use --size)"},
      {"density1", "density1", &O::density1, 0, 100, true, nullptr, "Epoch-1 pulses per m² on open ground (per strip)"},
      {"density2", "density2", &O::density2, 0, 100, true, nullptr, "Epoch-2 pulses per m² on open ground (per strip)"},
      {"noise1", "noise1_m", &O::noise1, 0, 1, false, nullptr, "Epoch-1 range noise, metres (1 sigma)"},
      {"noise2", "noise2_m", &O::noise2, 0, 1, false, nullptr, "Epoch-2 range noise, metres (1 sigma)"},
      {"altitude1", "altitude1_m", &O::altitude1, 50, 6000, false, nullptr, "Epoch-1 flying height above ground, metres"},
      {"altitude2", "altitude2_m", &O::altitude2, 50, 6000, false, nullptr, "Epoch-2 flying height above ground, metres"},
      {"scan-angle1", "scan_angle1_deg", &O::scanAngle1, 5, 40, false, nullptr, "Epoch-1 half field of view, degrees"},
      {"scan-angle2", "scan_angle2_deg", &O::scanAngle2, 5, 40, false, nullptr, "Epoch-2 half field of view, degrees"},
      {"side-lap1", "side_lap1", &O::sideLap1, 0, 0.8, false, nullptr,
       "Epoch-1 share of a swath flown again by the next line (twice the density there)"},
      {"side-lap2", "side_lap2", &O::sideLap2, 0, 0.8, false, nullptr,
       "Epoch-2 share of a swath flown again by the next line (twice the density there)"},
      {"heading1", "heading1_deg", &O::heading1, -360, 360, false, "seed",
       "Epoch-1 flight line heading, degrees from +x (default: seed, drawn from --seed)"},
      {"heading2", "heading2_deg", &O::heading2, -360, 360, false, "seed",
       "Epoch-2 flight line heading, degrees from +x (default: seed, 25-65 off epoch 1)"},
      {"cross-heading1", "cross_heading1_deg", &O::crossHeading1, -360, 360, false, "none",
       "Epoch-1 cross strips at this heading, each set at half the density (default: none)"},
      {"cross-heading2", "cross_heading2_deg", &O::crossHeading2, -360, 360, false, "none",
       "Epoch-2 cross strips at this heading, each set at half the density (default: none)"},
      {"jitter1", "jitter1_m", &O::jitter1, 0, 1, false, nullptr, "Epoch-1 planimetric error per pulse, metres (1 sigma per axis)"},
      {"jitter2", "jitter2_m", &O::jitter2, 0, 1, false, nullptr, "Epoch-2 planimetric error per pulse, metres (1 sigma per axis)"},
      {"strip-offset1", "strip_offset1_m", &O::stripOffset1, 0, 2, false, nullptr,
       "Epoch-1 plan shift of each flight line, metres (its own direction)"},
      {"strip-offset2", "strip_offset2_m", &O::stripOffset2, 0, 2, false, nullptr,
       "Epoch-2 plan shift of each flight line, metres (its own direction)"},
      {"foliage1", "foliage1", &O::foliage1, 0.05, 1, false, nullptr, "Epoch-1 broad-leaved foliage: 1 leaf-on, 0.3 leaf-off"},
      {"foliage2", "foliage2", &O::foliage2, 0.05, 1, false, nullptr, "Epoch-2 broad-leaved foliage: 1 leaf-on, 0.3 leaf-off"},
      {"max-building-height", "max_building_height_m", &O::maxBuildingHeight, 6, 150, false, nullptr,
       "Eaves of the tallest buildings above ground, metres (most are much lower)"},
      {"flat-roof-share", "flat_roof_share", &O::flatRoofShare, 0, 1, false, nullptr,
       "Share of flat roofs on buildings under 20 m wide (wider: more)"},
      {"gable-roof-share", "gable_roof_share", &O::gableRoofShare, 0, 1, false, nullptr,
       "Share of gables among pitched roofs (the rest hipped)"},
      {"l-shape-share", "l_shape_share", &O::lShapeShare, 0, 1, false, nullptr, "Share of L-shaped buildings (of those 14 m wide or more)"},
      {"parcel-size", "parcel_size_m", &O::parcelSize, 10, 80, false, nullptr,
       "Long side of a parcel, metres (some up to 1.5 times): the footprint sizes"},
      {"courtyard-share", "courtyard_share", &O::courtyardShare, 0, 1, false, nullptr,
       "Share of blocks built as one perimeter building around a courtyard"},
      {"relief", "relief", &O::relief, 0, 3, false, nullptr, "Amplitude factor of the smooth relief (bumps of -2.5..3.5 m)"},
      {"slope", "slope", &O::slope, 0, 0.15, false, nullptr, "Gradient of a tilted plane added to the terrain, m/m"},
      {"slope-azimuth", "slope_azimuth_deg", &O::slopeAzimuth, -360, 360, false, nullptr,
       "Direction the terrain rises towards, degrees from +x"},
      {"conifer-share", "conifer_share", &O::coniferShare, 0, 1, false, nullptr, "Share of conifers among the trees"},
      {"crown-size", "crown_size", &O::crownSize, 0.5, 2.5, false, nullptr, "Factor on crown radii and conifer heights"},
      {"crown-aspect", "crown_aspect", &O::crownAspect, 0.3, 3, false, nullptr,
       "Factor on the height / diameter of broad-leaved crowns (0.75-1.2)"},
      {"street-tree-share", "street_tree_share", &O::streetTreeShare, 0, 1, false, nullptr, "Share of streets lined with trees"},
      {"car-density", "car_density", &O::carDensity, 0, 2.5, false, nullptr, "Factor on parked cars and traffic"},
      {"building-change-rate", "building_change_rate", &O::buildingChangeRate, 0, 0.5, false, nullptr,
       "Fraction of buildings demolished (as many new)"},
      {"vegetation-change-rate", "vegetation_change_rate", &O::vegetationChangeRate, 0, 0.5, false, nullptr,
       "Fraction of trees removed / grown / new"},
      {"mobile-object-rate", "mobile_object_rate", &O::mobileObjectRate, 0, 1, false, nullptr,
       "Fraction of parked cars that change"},
  };
  return table;
}

namespace {

const CitySimParameter& parameter(double O::*field) {
  for (const CitySimParameter& p : citySimParameters())
    if (p.field == field) return p;
  throw std::logic_error("city simulator: a field without its parameter");
}

std::string optionValue(const O& o, double O::*field) {
  const CitySimParameter& p = parameter(field);
  const double v = o.*field;
  return std::string("--") + p.name + " " + (std::isnan(v) ? std::string(p.nanWord) : formatNumber(v));
}

// Pulses per m^2 that reach open ground on average: overlaps get the pulses of both lines.
double meanDensity(double density, double sideLap) { return density / (1 - sideLap); }

// The two surveys differ as two real campaigns do: altitude (so line spacing), heading (so which
// facades are seen), line placement, density and noise, a few years apart in GPS time. The
// draws from the seed are made whatever the options, so that an option changes only itself.
std::array<sim::SurveyParams, 2> surveysOf(const O& o) {
  Rng rng(deriveSeed(o.seed, 3));
  const double drawn1 = 180 * uniform01(rng);
  const double heading1 = std::isnan(o.heading1) ? drawn1 : o.heading1;
  std::array<sim::SurveyParams, 2> surveys;
  for (int epoch = 0; epoch < 2; ++epoch) {
    sim::SurveyParams& p = surveys[epoch];
    const bool e1 = epoch == 0;
    p.seed = deriveSeed(o.seed, 10 + std::uint64_t(epoch));
    p.density = e1 ? o.density1 : o.density2;
    p.rangeNoise = e1 ? o.noise1 : o.noise2;
    p.flightHeight = e1 ? o.altitude1 : o.altitude2;
    p.maxScanAngleDeg = e1 ? o.scanAngle1 : o.scanAngle2;
    p.sideLap = e1 ? o.sideLap1 : o.sideLap2;
    const double drawn = e1 ? heading1 : std::fmod(heading1 + 25 + 40 * uniform01(rng), 180.0);
    const double heading = e1 ? o.heading1 : o.heading2;
    p.headingDeg = std::isnan(heading) ? drawn : heading;
    p.crossHeadingDeg = e1 ? o.crossHeading1 : o.crossHeading2;
    p.lineOffset = 0.15 + 0.7 * uniform01(rng);
    p.jitter = e1 ? o.jitter1 : o.jitter2;
    p.stripOffset = e1 ? o.stripOffset1 : o.stripOffset2;
    const double year = 365.25 * 86400;
    p.gpsStart = 1.9e8 + (e1 ? 0.0 : 3 * year) + 86400 * 30 * uniform01(rng);
    p.firstLineId = std::uint16_t(e1 ? 101 : 201);
  }
  return surveys;
}

std::string describe(const O& o, const SimulatedPair& pair) {
  static const char* names[7] = {"unchanged", "new building", "demolition", "new vegetation",
                                 "vegetation growth", "missing vegetation", "mobile object"};
  const CitySimSummary& s = pair.summary;
  std::ostringstream d;
  d.setf(std::ios::fixed);
  d.precision(1);
  d << "Synthetic bi-temporal city (Urb3DCD-like ALS), seed " << o.seed << ", tile " << o.size << " m x "
    << o.size << " m at (" << o.origin.x() << ", " << o.origin.y() << ")\n";
  if (o.varied) d << "survey and city drawn by --vary " << o.varySeed << " (options given explicitly kept)\n";
  d.precision(2);
  d << "epoch 1: " << pair.epoch1.size() << " points, " << s.flightLines1 << " flight lines; " << s.buildings1 << " buildings, " << s.trees1 << " trees, "
    << s.hedges1 << " hedges, " << s.cars1 << " cars\n";
  d << "epoch 2: " << pair.epoch2.size() << " points, " << s.flightLines2 << " flight lines; " << s.buildings2 << " buildings, " << s.trees2 << " trees, "
    << s.hedges2 << " hedges, " << s.cars2 << " cars\n";
  // Every survey and city parameter, as the options that give it.
  const char* groups[3] = {"survey 1:", "survey 2:", "city:"};
  const std::vector<double O::*> fields[3] = {
      {&O::density1, &O::noise1, &O::altitude1, &O::scanAngle1, &O::sideLap1, &O::heading1, &O::crossHeading1,
       &O::jitter1, &O::stripOffset1, &O::foliage1},
      {&O::density2, &O::noise2, &O::altitude2, &O::scanAngle2, &O::sideLap2, &O::heading2, &O::crossHeading2,
       &O::jitter2, &O::stripOffset2, &O::foliage2},
      {&O::maxBuildingHeight, &O::flatRoofShare, &O::gableRoofShare, &O::lShapeShare, &O::parcelSize,
       &O::courtyardShare, &O::relief, &O::slope, &O::slopeAzimuth, &O::coniferShare, &O::crownSize,
       &O::crownAspect, &O::streetTreeShare, &O::carDensity, &O::buildingChangeRate, &O::vegetationChangeRate,
       &O::mobileObjectRate}};
  for (int g = 0; g < 3; ++g) {
    d << groups[g];
    for (double O::*f : fields[g]) d << " " << optionValue(o, f);
    if (g == 2 && o.edgeChanges) d << " --edge-changes";
    d << "\n";
  }
  d << "changes:";
  for (int c = 1; c <= 6; ++c) d << (c > 1 ? "," : "") << " " << s.changeInstances[c] << " " << names[c];
  std::size_t counts[7] = {0, 0, 0, 0, 0, 0, 0};
  const std::int32_t* label = pair.epoch2.attribute(attr::ChangeLabel).data<std::int32_t>();
  for (std::size_t i = 0; i < pair.epoch2.size(); ++i) ++counts[label[i]];
  d << "\nepoch-2 points per label_ch:";
  d.precision(2);
  for (int c = 0; c <= 6; ++c)
    d << (c > 0 ? "," : "") << " " << names[c] << " " << 100.0 * counts[c] / std::max<std::size_t>(1, pair.epoch2.size())
      << " %";
  return d.str();
}

// One simulation of the options as they are (size given).
SimulatedPair simulateOnce(const O& options, Progress& progress) {
  progress.report(0.0, "laying out the city");
  const sim::CityModel model = sim::buildCityModel(options);
  progress.checkCancel();

  SimulatedPair pair;
  pair.summary = model.summary;
  pair.options = options;
  std::array<sim::SurveyParams, 2> surveys = surveysOf(options);
  for (int epoch = 0; epoch < 2; ++epoch) {
    const sim::Scene scene(model, epoch);
    SubProgress sub(progress, 0.05 + 0.475 * epoch, 0.05 + 0.475 * (epoch + 1));
    sim::SurveyResult scan = sim::scanEpoch(scene, model, surveys[epoch], options.origin, options.surfaceAttribute, sub);
    scan.cloud.header().systemIdentifier = "dc3dcd city simulator";
    scan.cloud.header().generatingSoftware = "dc3dcd";
    // Epoch 2's ids start at 201, or at the next hundred when epoch 1 flew more than 100 lines.
    if (epoch == 0) surveys[1].firstLineId = std::uint16_t(100 * ((scan.nextLineId - 2) / 100 + 1) + 1);
    (epoch == 0 ? pair.summary.flightLines1 : pair.summary.flightLines2) = scan.flightLines;
    (epoch == 0 ? pair.epoch1 : pair.epoch2) = std::move(scan.cloud);
  }
  pair.options.heading1 = surveys[0].headingDeg;
  pair.options.heading2 = surveys[1].headingDeg;
  pair.description = describe(pair.options, pair);
  return pair;
}

// The tile side whose epoch-2 survey sends `points` / pointsPerPulse pulses over it.
double sizeForPoints(O o, double points, double pointsPerPulse) {
  const double target = points / pointsPerPulse;
  auto pulses = [&](double size) { return sim::pulsesOverTile(surveysOf(o)[1], size); };
  double lo = 20, hi = 4000;
  if (pulses(lo) > target || pulses(hi) < target) {
    const double mean = meanDensity(o.density2, o.sideLap2);
    throw UsageError("city simulator: --target-points " + formatNumber(points) + " asks for a tile outside 20..4000 m at " +
                     formatNumber(mean) + " epoch-2 pulses/m2");
  }
  for (int k = 0; k < 60 && hi - lo > 0.01; ++k) {
    const double mid = 0.5 * (lo + hi);
    (pulses(mid) < target ? lo : hi) = mid;
  }
  return std::round(0.5 * (lo + hi) * 10) / 10;  // a tidy size, 0.1 m
}

}  // namespace

CitySimOptions variedCitySimOptions(std::uint64_t varySeed, CitySimOptions o) {
  // One stream, drawn in a fixed order (append new parameters at the end, so that a vary seed
  // keeps giving the same campaign for the parameters it had).
  Rng rng(deriveSeed(varySeed, 0x7661727953696dULL));
  auto uniform = [&](double a, double b) { return a + (b - a) * uniform01(rng); };
  auto logUniform = [&](double a, double b) { return a * std::pow(b / a, uniform01(rng)); };
  auto chance = [&](double p) { return uniform01(rng) < p; };
  // Density: 1-20 pulses/m2 per strip (log-uniform: as many sparse national surveys as dense
  // city ones), epoch 2 0.5-2 times epoch 1, both inside 1-20.
  o.density1 = logUniform(1, 20);
  o.density2 = o.density1 * logUniform(std::max(0.5, 1 / o.density1), std::min(2.0, 20 / o.density1));
  for (int e = 0; e < 2; ++e) {
    const bool e1 = e == 0;
    (e1 ? o.noise1 : o.noise2) = uniform(0.01, 0.05);
    (e1 ? o.altitude1 : o.altitude2) = uniform(400, 1200);
    (e1 ? o.scanAngle1 : o.scanAngle2) = uniform(10, 30);
    (e1 ? o.sideLap1 : o.sideLap2) = uniform(0, 0.5);
    const double heading = uniform(0, 180);
    (e1 ? o.heading1 : o.heading2) = heading;
    (e1 ? o.crossHeading1 : o.crossHeading2) = chance(0.3) ? std::fmod(heading + uniform(45, 90), 180.0) : kNone;
    // Planimetric error up to 10 cm in all, shared between the pulses' jitter and the strips' shifts.
    const double error = uniform(0, 0.1), pulseShare = uniform01(rng);
    (e1 ? o.jitter1 : o.jitter2) = error * std::sqrt(pulseShare);
    (e1 ? o.stripOffset1 : o.stripOffset2) = error * std::sqrt(1 - pulseShare);
    // A third of the campaigns fly in winter.
    (e1 ? o.foliage1 : o.foliage2) = chance(0.35) ? uniform(0.2, 0.4) : uniform(0.85, 1.0);
  }
  o.maxBuildingHeight = uniform(12, 50);
  o.flatRoofShare = uniform(0.1, 0.9);
  o.gableRoofShare = uniform(0.2, 0.9);
  o.lShapeShare = uniform(0, 0.6);
  o.parcelSize = logUniform(14, 45);
  o.courtyardShare = chance(0.5) ? uniform(0, 0.4) : 0.0;
  o.relief = uniform(0, 3);
  o.slope = chance(0.5) ? uniform(0, 0.08) : 0.0;
  o.slopeAzimuth = uniform(0, 360);
  o.coniferShare = uniform(0, 0.6);
  o.crownSize = uniform(0.7, 1.4);
  o.crownAspect = uniform(0.7, 1.5);
  o.streetTreeShare = uniform(0, 0.8);
  o.carDensity = uniform(0.4, 1.8);
  o.buildingChangeRate = uniform(0.03, 0.12);
  o.vegetationChangeRate = uniform(0.05, 0.2);
  o.mobileObjectRate = uniform(0.15, 0.6);
  o.edgeChanges = true;  // small tiles at high density keep every change class
  o.varied = true;
  o.varySeed = varySeed;
  return o;
}

void validateCitySimOptions(const CitySimOptions& o) {
  for (const CitySimParameter& p : citySimParameters()) {
    const double v = o.*p.field;
    if (std::isnan(v) && p.nanWord) continue;
    requireRange(std::string("--") + p.name, v, p.lo, p.hi, p.openLow);
  }
  requireRange("minChangeInstances", o.minChangeInstances, 0, 100);
  requireRange("groundElevation (m)", o.groundElevation, -500, 9000);
  for (int a = 0; a < 3; ++a) requireRange("origin", o.origin[a], -1e8, 1e8);
  // Each point costs ~30 bytes; refuse a request that cannot fit rather than fail half-way.
  const double density = std::max(meanDensity(o.density1, o.sideLap1), meanDensity(o.density2, o.sideLap2));
  const double points = o.targetPoints2 > 0 ? 2 * o.targetPoints2 : o.size * o.size * density * 1.2;
  if (points > 4e8)
    throw UsageError("city simulator: size and density ask for ~" + std::to_string(std::llround(points / 1e6)) +
                     " M points per epoch; at most 400 M (lower size or density)");
}

SimulatedPair simulateCityPair(const CitySimOptions& options, Progress& progress) {
  validateCitySimOptions(options);
  if (options.targetPoints2 <= 0) {
    SimulatedPair pair = simulateOnce(options, progress);
    progress.report(1.0, "simulated");
    return pair;
  }
  // A size from the survey's pulses over the tile; when the points per pulse of this city miss
  // the guess by over 10 %, again with this city's.
  O o = options;
  o.targetPoints2 = 0;
  const double target = options.targetPoints2;
  double pointsPerPulse = kPointsPerPulse;
  SimulatedPair best;
  double bestMiss = 1e300;
  const double stepStart[3] = {0.0, 0.8, 0.95}, stepEnd[3] = {0.8, 0.95, 1.0};
  int simulations = 0;
  while (simulations < 3 && bestMiss > 0.1) {
    o.size = sizeForPoints(o, target, pointsPerPulse);
    SubProgress step(progress, stepStart[simulations], stepEnd[simulations]);
    SimulatedPair pair = simulateOnce(o, step);
    ++simulations;
    const double miss = std::fabs(pair.epoch2.size() / target - 1);
    pointsPerPulse = pair.epoch2.size() / sim::pulsesOverTile(surveysOf(o)[1], o.size);
    if (miss < bestMiss) {
      bestMiss = miss;
      best = std::move(pair);
    }
  }
  best.description += "\nsize chosen for --target-points " + formatNumber(target) + " (" +
                      std::to_string(simulations) + (simulations == 1 ? " simulation)" : " simulations)");
  progress.report(1.0, "simulated");
  return best;
}

}  // namespace dc3dcd
