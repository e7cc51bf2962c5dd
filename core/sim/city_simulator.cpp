#include "sim/city_simulator.h"

#include <cmath>
#include <sstream>

#include "common/error.h"
#include "sim/als_survey.h"
#include "sim/city_model.h"
#include "sim/scene.h"

namespace dc3dcd {

namespace {

void requireRange(const char* name, double value, double lo, double hi, bool openLow = false) {
  const bool ok = std::isfinite(value) && (openLow ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    std::ostringstream s;
    s << "city simulator: " << name << " must be in " << (openLow ? "(" : "[") << lo << ", " << hi
      << "], got " << value;
    throw UsageError(s.str());
  }
}

// The two surveys differ as two real campaigns do: altitude (so line spacing), heading (so which
// facades are seen), line placement, density and noise, a few years apart in GPS time.
sim::SurveyParams surveyOf(const CitySimOptions& o, int epoch, Rng& rng, double heading1) {
  sim::SurveyParams p;
  p.seed = deriveSeed(o.seed, 10 + std::uint64_t(epoch));
  p.density = epoch == 0 ? o.density1 : o.density2;
  p.rangeNoise = epoch == 0 ? o.noise1 : o.noise2;
  p.flightHeight = epoch == 0 ? 500 : 650;
  p.maxScanAngleDeg = 15;
  p.headingDeg = epoch == 0 ? heading1 : std::fmod(heading1 + 25 + 40 * uniform01(rng), 180.0);
  p.lineOffset = 0.15 + 0.7 * uniform01(rng);
  const double year = 365.25 * 86400;
  p.gpsStart = 1.9e8 + (epoch == 0 ? 0.0 : 3 * year) + 86400 * 30 * uniform01(rng);
  p.firstLineId = std::uint16_t(epoch == 0 ? 101 : 201);
  return p;
}

std::string describe(const CitySimOptions& o, const SimulatedPair& pair) {
  static const char* names[7] = {"unchanged", "new building", "demolition", "new vegetation",
                                 "vegetation growth", "missing vegetation", "mobile object"};
  const CitySimSummary& s = pair.summary;
  std::ostringstream d;
  d.setf(std::ios::fixed);
  d.precision(1);
  d << "Synthetic bi-temporal city (Urb3DCD-like ALS), seed " << o.seed << ", tile " << o.size << " m x "
    << o.size << " m at (" << o.origin.x() << ", " << o.origin.y() << ")\n";
  d.precision(2);
  d << "epoch 1: " << pair.epoch1.size() << " points, " << o.density1 << " pulses/m2, noise " << o.noise1
    << " m, " << s.flightLines1 << " flight lines; " << s.buildings1 << " buildings, " << s.trees1 << " trees, "
    << s.hedges1 << " hedges, " << s.cars1 << " cars\n";
  d << "epoch 2: " << pair.epoch2.size() << " points, " << o.density2 << " pulses/m2, noise " << o.noise2
    << " m, " << s.flightLines2 << " flight lines; " << s.buildings2 << " buildings, " << s.trees2 << " trees, "
    << s.hedges2 << " hedges, " << s.cars2 << " cars\n";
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

}  // namespace

void validateCitySimOptions(const CitySimOptions& o) {
  requireRange("size (m)", o.size, 20, 4000);
  requireRange("density1 (pulses/m2)", o.density1, 0, 100, true);
  requireRange("density2 (pulses/m2)", o.density2, 0, 100, true);
  requireRange("noise1 (m)", o.noise1, 0, 1);
  requireRange("noise2 (m)", o.noise2, 0, 1);
  requireRange("buildingChangeRate", o.buildingChangeRate, 0, 0.5);
  requireRange("vegetationChangeRate", o.vegetationChangeRate, 0, 0.5);
  requireRange("mobileObjectRate", o.mobileObjectRate, 0, 1);
  requireRange("minChangeInstances", o.minChangeInstances, 0, 100);
  requireRange("groundElevation (m)", o.groundElevation, -500, 9000);
  for (int a = 0; a < 3; ++a) requireRange("origin", o.origin[a], -1e8, 1e8);
  // Each point costs ~30 bytes; refuse a request that cannot fit rather than fail half-way.
  const double points = o.size * o.size * std::max(o.density1, o.density2) * 1.2;
  if (points > 4e8)
    throw UsageError("city simulator: size and density ask for ~" + std::to_string(std::llround(points / 1e6)) +
                     " M points per epoch; at most 400 M (lower size or density)");
}

SimulatedPair simulateCityPair(const CitySimOptions& options, Progress& progress) {
  validateCitySimOptions(options);
  progress.report(0.0, "laying out the city");
  const sim::CityModel model = sim::buildCityModel(options);
  progress.checkCancel();

  SimulatedPair pair;
  pair.summary = model.summary;
  Rng surveyRng(deriveSeed(options.seed, 3));
  const double heading1 = 180 * uniform01(surveyRng);
  for (int epoch = 0; epoch < 2; ++epoch) {
    const sim::Scene scene(model, epoch);
    const sim::SurveyParams params = surveyOf(options, epoch, surveyRng, heading1);
    SubProgress sub(progress, 0.05 + 0.475 * epoch, 0.05 + 0.475 * (epoch + 1));
    sim::SurveyResult scan = sim::scanEpoch(scene, model, params, options.origin, options.surfaceAttribute, sub);
    scan.cloud.header().systemIdentifier = "dc3dcd city simulator";
    scan.cloud.header().generatingSoftware = "dc3dcd";
    (epoch == 0 ? pair.summary.flightLines1 : pair.summary.flightLines2) = scan.flightLines;
    (epoch == 0 ? pair.epoch1 : pair.epoch2) = std::move(scan.cloud);
  }
  pair.description = describe(options, pair);
  progress.report(1.0, "simulated");
  return pair;
}

}  // namespace dc3dcd
