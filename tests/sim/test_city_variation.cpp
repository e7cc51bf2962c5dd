// The simulator's variety: each survey and city option changes what it should (measured on the
// clouds or on the city model), --vary draws them deterministically within their ranges and keeps
// every change class, --target-points sizes the tile, out-of-range values are refused by name.
#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "common/error.h"
#include "sim/als_survey.h"
#include "sim/city_model.h"
#include "sim/city_simulator.h"
#include "sim_checks.h"
#include "testing.h"

using namespace dc3dcd;
using namespace dc3dcd::test;

namespace {

constexpr double kPi = 3.14159265358979323846;

CitySimOptions options(std::uint64_t seed, double size) {
  CitySimOptions o;
  o.seed = seed;
  o.size = size;
  o.surfaceAttribute = true;
  return o;
}

bool sameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// The points of one pulse-return: GPS time and return number (unique in a cloud).
std::map<std::pair<double, int>, std::size_t> byPulse(const PointCloud& c) {
  std::map<std::pair<double, int>, std::size_t> index;
  const auto* gps = channel<double>(c, attr::GpsTime);
  const auto* rn = channel<std::uint8_t>(c, attr::ReturnNumber);
  for (std::size_t i = 0; i < c.size(); ++i) index[{gps[i], rn[i]}] = i;
  return index;
}

// Plan shift of every point of `moved` that `reference` holds too (same pulse, same return).
struct Shift {
  std::size_t moved, reference;
  double dx, dy, dz;
  int line;
};
std::vector<Shift> shifts(const PointCloud& reference, const PointCloud& moved) {
  const auto index = byPulse(reference);
  const auto* gps = channel<double>(moved, attr::GpsTime);
  const auto* rn = channel<std::uint8_t>(moved, attr::ReturnNumber);
  const auto* line = channel<std::uint16_t>(moved, attr::PointSourceId);
  const float *a = reference.positions(), *b = moved.positions();
  std::vector<Shift> out;
  for (std::size_t i = 0; i < moved.size(); ++i) {
    auto it = index.find({gps[i], rn[i]});
    if (it == index.end()) continue;
    const std::size_t j = it->second;
    out.push_back({i, j, double(b[3 * i]) - a[3 * j], double(b[3 * i + 1]) - a[3 * j + 1],
                   double(b[3 * i + 2]) - a[3 * j + 2], line[i]});
  }
  return out;
}

// Direction of flight of each line (degrees in [0, 180)), from its nadir points' plan positions
// against GPS time (the aircraft moves at 60 m/s; the nadir points lie under its track).
std::map<int, double> lineDirections(const PointCloud& c) {
  struct Sums { double n = 0, t = 0, tt = 0, x = 0, tx = 0, y = 0, ty = 0; };
  std::map<int, Sums> sums;
  const auto* gps = channel<double>(c, attr::GpsTime);
  const auto* line = channel<std::uint16_t>(c, attr::PointSourceId);
  const auto* angle = channel<std::int8_t>(c, attr::ScanAngle);
  const float* p = c.positions();
  const double t0 = gps[0];
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (angle[i] != 0) continue;
    Sums& s = sums[line[i]];
    const double t = gps[i] - t0;
    s.n += 1; s.t += t; s.tt += t * t; s.x += p[3 * i]; s.tx += t * p[3 * i]; s.y += p[3 * i + 1]; s.ty += t * p[3 * i + 1];
  }
  std::map<int, double> out;
  for (const auto& [id, s] : sums) {
    if (s.n < 200) continue;
    const double var = s.tt - s.t * s.t / s.n;
    const double vx = (s.tx - s.t * s.x / s.n) / var, vy = (s.ty - s.t * s.y / s.n) / var;
    double a = std::atan2(vy, vx) * 180 / kPi;
    while (a < 0) a += 180;
    while (a >= 180) a -= 180;
    out[id] = a;
  }
  return out;
}

double angleGap(double a, double b) {  // between two directions, modulo 180 degrees
  const double d = std::fmod(std::fabs(a - b), 180.0);
  return std::min(d, 180 - d);
}

std::size_t countSurface(const PointCloud& c, int surface) {
  const auto* s = channel<std::uint8_t>(c, "sim_surface");
  return std::size_t(std::count(s, s + c.size(), std::uint8_t(surface)));
}

}  // namespace

TEST_CASE("--vary: deterministic, another seed another campaign, the pair's own fields kept") {
  CitySimOptions base = options(3, 90);
  base.origin = {1000, 2000, 0};
  const CitySimOptions a = variedCitySimOptions(7, base), b = variedCitySimOptions(7, base);
  const CitySimOptions c = variedCitySimOptions(8, base);
  int differ = 0;
  for (const CitySimParameter& p : citySimParameters()) {
    CHECK(sameValue(a.*p.field, b.*p.field));
    differ += !sameValue(a.*p.field, c.*p.field);
  }
  std::printf("  vary 7 and 8 differ in %d of %zu parameters\n", differ, citySimParameters().size());
  CHECK(differ >= 30);
  CHECK_EQ(a.seed, std::uint64_t(3));
  CHECK_EQ(a.size, 90.0);
  CHECK(a.origin == base.origin);
  CHECK(a.varied && a.varySeed == 7 && a.edgeChanges);

  const SimulatedPair pa = simulateCityPair(a), pb = simulateCityPair(b), pc = simulateCityPair(c);
  CHECK(identical(pa.epoch1, pb.epoch1));
  CHECK(identical(pa.epoch2, pb.epoch2));
  CHECK_EQ(pa.description, pb.description);
  CHECK(!identical(pa.epoch2, pc.epoch2));
  // The city is laid out by the pair's seed: the vary seed changes the survey and the styles.
  CHECK(pa.description.find("drawn by --vary 7") != std::string::npos);
}

TEST_CASE("--vary draws every parameter inside its range, and spreads over it") {
  double dMin = 1e9, dMax = 0, ratioMin = 1e9, ratioMax = 0;
  int cross = 0, leafOff = 0, courtyards = 0, sloped = 0;
  for (std::uint64_t v = 1; v <= 300; ++v) {
    const CitySimOptions o = variedCitySimOptions(v, CitySimOptions());
    validateCitySimOptions(o);  // throws if out of range
    for (double d : {o.density1, o.density2}) {
      CHECK(d >= 1 && d <= 20);
      dMin = std::min(dMin, d);
      dMax = std::max(dMax, d);
    }
    const double ratio = o.density2 / o.density1;
    CHECK(ratio >= 0.5 - 1e-12 && ratio <= 2 + 1e-12);
    ratioMin = std::min(ratioMin, ratio);
    ratioMax = std::max(ratioMax, ratio);
    for (double n : {o.noise1, o.noise2}) CHECK(n >= 0.01 && n <= 0.05);
    for (double a : {o.scanAngle1, o.scanAngle2}) CHECK(a >= 10 && a <= 30);
    for (double s : {o.sideLap1, o.sideLap2}) CHECK(s >= 0 && s <= 0.5);
    CHECK(std::hypot(o.jitter1, o.stripOffset1) <= 0.1 + 1e-12);
    CHECK(std::hypot(o.jitter2, o.stripOffset2) <= 0.1 + 1e-12);
    for (double f : {o.foliage1, o.foliage2}) {
      CHECK((f >= 0.2 && f <= 0.4) || (f >= 0.85 && f <= 1));
      leafOff += f < 0.5;
    }
    cross += !std::isnan(o.crossHeading1) + !std::isnan(o.crossHeading2);
    courtyards += o.courtyardShare > 0;
    sloped += o.slope > 0;
    CHECK(!std::isnan(o.heading1) && !std::isnan(o.heading2));
  }
  std::printf("  density %.2f-%.2f, ratio %.2f-%.2f; of 600 epochs %d with cross strips, %d leaf-off; of 300 "
              "cities %d with courtyards, %d tilted\n",
              dMin, dMax, ratioMin, ratioMax, cross, leafOff, courtyards, sloped);
  CHECK(dMin < 1.2);
  CHECK(dMax > 17);
  CHECK(ratioMin < 0.55);
  CHECK(ratioMax > 1.8);
  CHECK(cross > 120 && cross < 240);
  CHECK(leafOff > 150 && leafOff < 270);
  CHECK(courtyards > 100 && courtyards < 200);
  CHECK(sloped > 100 && sloped < 200);
}

TEST_CASE("every change class on a 150 m tile for vary seeds 1-8") {
  for (std::uint64_t v = 1; v <= 8; ++v) {
    const SimulatedPair p = simulateCityPair(variedCitySimOptions(v, options(kDefaultSeed, 150)));
    const auto counts = labelCounts(p.epoch2);
    std::printf("  vary %llu: %zu points;", (unsigned long long)v, p.epoch2.size());
    for (int k = 1; k <= 6; ++k) {
      std::printf(" %d:%d/%zu", k, p.summary.changeInstances[k], counts[k]);
      CHECK(p.summary.changeInstances[k] >= 2);
      CHECK(counts[k] >= 10);
    }
    std::printf("\n");
    CHECK(counts[0] > 0.6 * p.epoch2.size());
  }
}

TEST_CASE("density1 and density2 are the open-ground densities of each epoch, their ratio too") {
  CitySimOptions o = options(2, 200);
  o.density1 = 2.0;
  o.density2 = 3.5;
  o.altitude2 = 900;
  o.scanAngle2 = 25;
  o.noise2 = 0.02;
  const SimulatedPair p = simulateCityPair(o);
  const OpenGround g1 = openGround(p.epoch1, o.size), g2 = openGround(p.epoch2, o.size);
  REQUIRE(g1.area > 400 && g2.area > 400);
  std::printf("  open ground: %.3f and %.3f points/m2 (asked 2.0 and 3.5), ratio %.3f\n", g1.density, g2.density,
              g2.density / g1.density);
  CHECK(std::fabs(g1.density / 2.0 - 1) < 0.08);
  CHECK(std::fabs(g2.density / 3.5 - 1) < 0.08);
  CHECK(std::fabs(g2.density / g1.density / 1.75 - 1) < 0.08);
}

TEST_CASE("side-lap: where two strips overlap, the ground gets both lines' pulses") {
  CitySimOptions o = options(1, 300);
  o.altitude1 = 300;  // swath 161 m, lines every 96 m: overlaps 64 m wide
  o.sideLap1 = 0.4;
  o.heading1 = 0;     // lines along x
  const SimulatedPair p = simulateCityPair(o);
  const PointCloud& c = p.epoch1;
  const Grid g(2.0, o.size);
  std::vector<std::set<int>> lines(g.n * g.n);
  std::vector<int> ground(g.n * g.n, 0), other(g.n * g.n, 0);
  const float* xyz = c.positions();
  const auto* cls = channel<std::uint8_t>(c, attr::Classification);
  const auto* id = channel<std::uint16_t>(c, attr::PointSourceId);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int k = g.index(xyz[3 * i], xyz[3 * i + 1]);
    lines[k].insert(id[i]);
    (cls[i] == 2 ? ground : other)[k]++;
  }
  double once = 0, onceCells = 0, twice = 0, twiceCells = 0, cellsTwice = 0, cellsAll = 0;
  for (int k = 0; k < g.n * g.n; ++k) {
    if (lines[k].empty()) continue;
    cellsAll += 1;
    cellsTwice += lines[k].size() >= 2;
    if (other[k] > 0) continue;  // ground only: nothing occludes
    (lines[k].size() >= 2 ? twice : once) += ground[k];
    (lines[k].size() >= 2 ? twiceCells : onceCells) += 1;
  }
  REQUIRE(onceCells > 100 && twiceCells > 100);
  const double ratio = (twice / twiceCells) / (once / onceCells);
  std::printf("  %.0f%% of the tile under two lines (side-lap 0.4: 67%% of a line spacing), ground there %.2fx as "
              "dense\n", 100 * cellsTwice / cellsAll, ratio);
  CHECK(std::fabs(ratio - 2) < 0.2);
  CHECK(std::fabs(cellsTwice / cellsAll - 0.4 / 0.6) < 0.12);
  // The pulses over the tile, as target-points counts them: the overlaps twice.
  const double open = openGround(c, o.size).density;
  CHECK(open > 1.3 * o.density1);
}

TEST_CASE("scan angle and altitude set the swath: the widest scan angle is the one asked") {
  for (double angle : {10.0, 25.0}) {
    CitySimOptions o = options(6, 300);
    o.altitude2 = 200;
    o.scanAngle2 = angle;
    const SimulatedPair p = simulateCityPair(o);
    // On the ground (first and only return), a pulse lands where it aims: within the field of
    // view. (Above the ground, pulses aimed past the swath's edge may return inside it.)
    const auto* a = channel<std::int8_t>(p.epoch2, attr::ScanAngle);
    const auto* cls = channel<std::uint8_t>(p.epoch2, attr::Classification);
    const auto* returns = channel<std::uint8_t>(p.epoch2, attr::NumberOfReturns);
    int widest = 0;
    for (std::size_t i = 0; i < p.epoch2.size(); ++i)
      if (cls[i] == 2 && returns[i] == 1) widest = std::max(widest, std::abs(int(a[i])));
    // Swath 2 * 200 * tan(angle): lines across the 300 m tile (whose diagonal is 424 m).
    const int lines = p.summary.flightLines2;
    std::printf("  scan angle %.0f: widest |scan_angle| %d, %d flight lines\n", angle, widest, lines);
    CHECK(std::abs(widest - int(angle)) <= 1);
    CHECK(lines >= int(300 / (400 * std::tan(angle * kPi / 180))));
  }
}

TEST_CASE("headings and cross strips: the lines fly where they are told, the second set after the first") {
  CitySimOptions o = options(2, 200);
  o.heading1 = 30;
  o.crossHeading1 = 120;
  o.altitude1 = 250;  // several lines per set
  const SimulatedPair p = simulateCityPair(o);
  const auto dirs = lineDirections(p.epoch1);
  int first = 0, second = 0, lastFirstId = 0, firstSecondId = 1 << 30;
  for (const auto& [id, angle] : dirs) {
    const bool isFirst = angleGap(angle, 30) < 1.5, isSecond = angleGap(angle, 120) < 1.5;
    CHECK(isFirst || isSecond);
    if (isFirst) { ++first; lastFirstId = std::max(lastFirstId, id); }
    if (isSecond) { ++second; firstSecondId = std::min(firstSecondId, id); }
  }
  std::printf("  epoch 1: %d lines at 30 deg, %d at 120 deg\n", first, second);
  CHECK(first >= 2 && second >= 2);
  CHECK(lastFirstId < firstSecondId);
  const auto* gps = channel<double>(p.epoch1, attr::GpsTime);
  CHECK(std::is_sorted(gps, gps + p.epoch1.size()));
  // Each set flies half the density: open ground still gets density1.
  CHECK(std::fabs(openGround(p.epoch1, o.size).density / o.density1 - 1) < 0.08);
  CHECK(std::fabs(p.options.heading1 - 30) < 1e-12);
}

TEST_CASE("jitter: each pulse's points shifted in plan by N(0, sigma), the pulses themselves unchanged") {
  CitySimOptions o = options(3, 120);
  const SimulatedPair reference = simulateCityPair(o);
  o.jitter2 = 0.08;
  const SimulatedPair p = simulateCityPair(o);
  CHECK(identical(reference.epoch1, p.epoch1));  // per epoch
  const std::vector<Shift> s = shifts(reference.epoch2, p.epoch2);
  REQUIRE(s.size() > 0.99 * p.epoch2.size());
  double sx = 0, sy = 0, sxx = 0, syy = 0, dzMax = 0;
  for (const Shift& d : s) {
    sx += d.dx; sy += d.dy; sxx += d.dx * d.dx; syy += d.dy * d.dy;
    dzMax = std::max(dzMax, std::fabs(d.dz));
  }
  const double n = double(s.size());
  const double mx = sx / n, my = sy / n, sdx = std::sqrt(sxx / n - mx * mx), sdy = std::sqrt(syy / n - my * my);
  std::printf("  shift x %.4f +- %.4f, y %.4f +- %.4f m (asked 0.08), |dz| <= %.2g\n", mx, sdx, my, sdy, dzMax);
  CHECK(std::fabs(sdx / 0.08 - 1) < 0.05);
  CHECK(std::fabs(sdy / 0.08 - 1) < 0.05);
  CHECK(std::fabs(mx) < 0.003 && std::fabs(my) < 0.003);
  CHECK(dzMax == 0);
  // The returns of one pulse share the shift (one beam, one position error).
  const auto* gps = channel<double>(p.epoch2, attr::GpsTime);
  std::map<double, std::pair<double, double>> ofPulse;
  bool shared = true;
  for (const Shift& d : s) {
    auto [it, fresh] = ofPulse.emplace(gps[d.moved], std::make_pair(d.dx, d.dy));
    if (!fresh) shared = shared && std::fabs(it->second.first - d.dx) < 1e-4 && std::fabs(it->second.second - d.dy) < 1e-4;
  }
  CHECK(shared);
}

TEST_CASE("strip offset: every flight line shifted as a whole by the distance asked, each its own way") {
  CitySimOptions o = options(4, 200);
  o.altitude1 = 200;  // several lines
  const SimulatedPair reference = simulateCityPair(o);
  o.stripOffset1 = 0.07;
  const SimulatedPair p = simulateCityPair(o);
  const std::vector<Shift> s = shifts(reference.epoch1, p.epoch1);
  REQUIRE(s.size() > 0.99 * p.epoch1.size());
  std::map<int, std::vector<const Shift*>> perLine;
  for (const Shift& d : s) perLine[d.line].push_back(&d);
  std::vector<double> directions;
  for (const auto& [line, list] : perLine) {
    const Shift& a = *list.front();
    bool rigid = true;
    for (const Shift* d : list) rigid = rigid && std::fabs(d->dx - a.dx) < 2e-4 && std::fabs(d->dy - a.dy) < 2e-4;
    CHECK(rigid);
    CHECK_NEAR(std::hypot(a.dx, a.dy), 0.07, 5e-4);
    directions.push_back(std::atan2(a.dy, a.dx));
  }
  std::printf("  %zu lines shifted by 0.07 m\n", perLine.size());
  REQUIRE(directions.size() >= 3);
  std::sort(directions.begin(), directions.end());
  CHECK(directions.back() - directions.front() > 0.1);  // not one common direction
}

TEST_CASE("leaf-off: fewer returns from broad-leaved crowns, more ground under them, in that epoch only") {
  CitySimOptions o = options(1, 150);
  o.coniferShare = 0;
  const SimulatedPair on = simulateCityPair(o);
  o.foliage1 = 0.3;
  const SimulatedPair off = simulateCityPair(o);
  CHECK(identical(on.epoch2, off.epoch2));
  const double crownOn = double(countSurface(on.epoch1, 3)), crownOff = double(countSurface(off.epoch1, 3));
  const double groundOn = double(countSurface(on.epoch1, 0)), groundOff = double(countSurface(off.epoch1, 0));
  std::printf("  crown returns %.0f -> %.0f, ground returns %.0f -> %.0f\n", crownOn, crownOff, groundOn, groundOff);
  CHECK(crownOff < 0.65 * crownOn);
  CHECK(groundOff > groundOn + 0.1 * (crownOn - crownOff));
}

TEST_CASE("relief and slope: a tilted plane of the gradient asked, flat without relief") {
  CitySimOptions o = options(5, 200);
  o.relief = 0;
  o.slope = 0.06;
  o.slopeAzimuth = 30;
  const SimulatedPair p = simulateCityPair(o);
  // Least squares plane z = a + b x + c y through the ground points.
  const float* xyz = p.epoch1.positions();
  const auto* cls = channel<std::uint8_t>(p.epoch1, attr::Classification);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.epoch1.size(); ++i) {
    if (cls[i] != 2) continue;
    const Eigen::Vector3d q(1, xyz[3 * i], xyz[3 * i + 1]);
    A += q * q.transpose();
    r += q * double(xyz[3 * i + 2]);
  }
  const Eigen::Vector3d plane = A.ldlt().solve(r);
  const double gradient = std::hypot(plane[1], plane[2]), azimuth = std::atan2(plane[2], plane[1]) * 180 / kPi;
  std::printf("  ground plane: gradient %.4f towards %.1f deg (asked 0.06, 30)\n", gradient, azimuth);
  CHECK_NEAR(gradient, 0.06, 0.003);
  CHECK_NEAR(azimuth, 30, 3);
  // The steepest accepted, seen at the widest angle: the ground returns still lie on the ground.
  CitySimOptions steep = options(5, 150);
  steep.relief = 3;
  steep.slope = 0.15;
  steep.scanAngle1 = 40;
  steep.altitude1 = 150;
  steep.noise1 = 0;
  const SimulatedPair sp = simulateCityPair(steep);
  const sim::CityModel steepModel = sim::buildCityModel(steep);
  const auto* surface = channel<std::uint8_t>(sp.epoch1, "sim_surface");
  const float* q = sp.epoch1.positions();
  double ground = 0, off = 0;
  for (std::size_t i = 0; i < sp.epoch1.size(); ++i) {
    if (surface[i] != 0) continue;
    ground += 1;
    off += std::fabs(q[3 * i + 2] - steepModel.terrain.height(q[3 * i], q[3 * i + 1])) > 0.01;
  }
  std::printf("  steepest terrain: %.2f%% of %.0f ground returns off it by more than 1 cm\n", 100 * off / ground, ground);
  CHECK(off < 0.01 * ground);  // curbs: a ray may stop on either side
  // No relief, no slope: only the curbs are left.
  CitySimOptions flat = options(5, 120);
  flat.relief = 0;
  const sim::CityModel model = sim::buildCityModel(flat);
  CHECK(model.terrain.maxHeight() - model.terrain.minHeight() < 0.2);
  CitySimOptions hilly = flat;
  hilly.relief = 3;
  const sim::CityModel hills = sim::buildCityModel(hilly), normal = sim::buildCityModel(options(5, 120));
  CHECK(hills.terrain.maxHeight() - hills.terrain.minHeight() >
        2 * (normal.terrain.maxHeight() - normal.terrain.minHeight()));
}

TEST_CASE("building styles: heights, roof mix, L-shapes, parcel size, courtyard blocks") {
  auto model = [](auto change) {
    CitySimOptions o = options(8, 400);
    change(o);
    return sim::buildCityModel(o);
  };
  auto tallest = [](const sim::CityModel& m) {
    double h = 0;
    for (const auto& b : m.buildings)
      for (const auto& p : b.parts) h = std::max(h, p.eaveZ - p.groundZ);
    return h;
  };
  const sim::CityModel low = model([](CitySimOptions& o) { o.maxBuildingHeight = 12; });
  const sim::CityModel high = model([](CitySimOptions& o) { o.maxBuildingHeight = 60; });
  std::printf("  tallest eaves %.1f m (asked 12), %.1f m (asked 60)\n", tallest(low), tallest(high));
  CHECK(tallest(low) <= 12 + 3);  // the terrain under the footprint varies a little
  CHECK(tallest(high) > 40);

  auto roofShares = [](const sim::CityModel& m, double& flat, double& gable, double& narrowFlat) {
    double n = 0, f = 0, g = 0, narrow = 0, nf = 0;
    for (const auto& b : m.buildings)
      for (const auto& p : b.parts) {
        n += 1;
        f += p.roof == sim::RoofShape::Flat;
        g += p.roof == sim::RoofShape::Gable;
        const bool isNarrow = std::min(p.footprint.width(), p.footprint.height()) <= 20;
        narrow += isNarrow;
        nf += isNarrow && p.roof == sim::RoofShape::Flat;
      }
    flat = f / n;
    gable = g / n;
    narrowFlat = nf / narrow;
  };
  double flat, gable, narrowFlat;
  roofShares(model([](CitySimOptions& o) { o.flatRoofShare = 1; }), flat, gable, narrowFlat);
  CHECK_EQ(flat, 1.0);
  roofShares(model([](CitySimOptions& o) { o.flatRoofShare = 0; o.gableRoofShare = 1; }), flat, gable, narrowFlat);
  CHECK_EQ(narrowFlat, 0.0);
  CHECK(gable > 0.5);
  roofShares(model([](CitySimOptions& o) { o.flatRoofShare = 0; o.gableRoofShare = 0; }), flat, gable, narrowFlat);
  CHECK_EQ(gable, 0.0);

  auto share = [](const sim::CityModel& m, std::size_t parts) {
    double n = 0;
    for (const auto& b : m.buildings) n += b.parts.size() == parts;
    return n / double(m.buildings.size());
  };
  CHECK_EQ(share(model([](CitySimOptions& o) { o.lShapeShare = 0; }), 2), 0.0);
  // All L-shaped: what stays one rectangle is under 14 m wide.
  const sim::CityModel ls = model([](CitySimOptions& o) { o.lShapeShare = 1; });
  for (const auto& b : ls.buildings)
    if (b.parts.size() == 1) CHECK(std::min(b.parts[0].footprint.width(), b.parts[0].footprint.height()) < 14);
  CHECK(share(ls, 2) > 2 * share(model([](CitySimOptions&) {}), 2));

  auto meanFootprint = [](const sim::CityModel& m) {
    double area = 0;
    for (const auto& b : m.buildings)
      for (const auto& p : b.parts) area += p.footprint.area();
    return area / double(m.buildings.size());
  };
  const double small = meanFootprint(model([](CitySimOptions& o) { o.parcelSize = 14; }));
  const double large = meanFootprint(model([](CitySimOptions& o) { o.parcelSize = 45; }));
  std::printf("  mean footprint %.0f m2 (parcels 14 m), %.0f m2 (45 m)\n", small, large);
  CHECK(large > 3 * small);

  // Courtyard blocks: four wings around an open middle, a garden inside.
  const sim::CityModel yards = model([](CitySimOptions& o) { o.courtyardShare = 1; });
  CHECK_EQ(share(model([](CitySimOptions& o) { o.courtyardShare = 0; }), 4), 0.0);
  int rings = 0;
  for (const auto& b : yards.buildings) {
    if (b.parts.size() != 4) continue;
    ++rings;
    sim::Rect box = b.parts[0].footprint;
    for (const auto& p : b.parts)
      box = {std::min(box.x0, p.footprint.x0), std::min(box.y0, p.footprint.y0), std::max(box.x1, p.footprint.x1),
             std::max(box.y1, p.footprint.y1)};
    bool middleOpen = true;
    for (const auto& p : b.parts) middleOpen = middleOpen && !p.footprint.contains(box.cx(), box.cy());
    CHECK(middleOpen);
    CHECK(std::min(box.width(), box.height()) >= 30);
    bool sameRoof = true;
    for (const auto& p : b.parts) sameRoof = sameRoof && p.roof == b.parts[0].roof;
    CHECK(sameRoof);
  }
  std::printf("  %d courtyard blocks in a 400 m tile\n", rings);
  CHECK(rings >= 5);
}

TEST_CASE("trees and cars: conifer share, crown size and aspect, street trees, car density") {
  auto model = [](auto change) {
    CitySimOptions o = options(9, 300);
    change(o);
    return sim::buildCityModel(o);
  };
  auto crowns = [](const sim::CityModel& m, sim::VolumeShape shape) {
    std::vector<const sim::VegetationVolume*> out;
    for (const auto& p : m.plants)
      if (!p.hedge && p.crown[0].shape == shape) out.push_back(&p.crown[0]);
    return out;
  };
  CHECK(crowns(model([](CitySimOptions& o) { o.coniferShare = 1; }), sim::VolumeShape::Ellipsoid).empty());
  CHECK(crowns(model([](CitySimOptions& o) { o.coniferShare = 0; }), sim::VolumeShape::Cone).empty());

  auto meanOf = [&](const sim::CityModel& m, auto f) {
    double sum = 0;
    const auto list = crowns(m, sim::VolumeShape::Ellipsoid);
    for (const auto* c : list) sum += f(*c);
    return sum / double(list.size());
  };
  auto widest = [&](const sim::CityModel& m) {
    double r = 0;
    for (const auto* c : crowns(m, sim::VolumeShape::Ellipsoid)) r = std::max(r, 0.5 * (c->hi.x() - c->lo.x()));
    return r;
  };
  auto aspect = [](const sim::VegetationVolume& c) { return (c.hi.z() - c.lo.z()) / (c.hi.x() - c.lo.x()); };
  const sim::CityModel normal = model([](CitySimOptions&) {});
  // Broad-leaved radii are 1.8-5 m times the size where the parcel has room.
  const double r1 = widest(normal), rSmall = widest(model([](CitySimOptions& o) { o.crownSize = 0.6; }));
  const double rLarge = widest(model([](CitySimOptions& o) { o.crownSize = 1.6; }));
  // Conifers are 5-11 m tall times the size, wherever they stand.
  auto coneHeight = [&](double size) {
    const sim::CityModel m = model([size](CitySimOptions& o) { o.coniferShare = 1; o.crownSize = size; });
    double h = 0;
    const auto list = crowns(m, sim::VolumeShape::Cone);
    for (const auto* c : list) h += c->hi.z() - c->lo.z();
    return h / double(list.size());
  };
  const double a1 = meanOf(normal, aspect), a2 = meanOf(model([](CitySimOptions& o) { o.crownAspect = 2; }), aspect);
  const double h1 = coneHeight(1), h2 = coneHeight(1.5);
  std::printf("  widest crown %.2f m (x0.6: %.2f, x1.6: %.2f), conifers %.1f -> %.1f m tall (x1.5), "
              "height/diameter %.2f -> %.2f (x2)\n", r1, rSmall, rLarge, h1, h2, a1, a2);
  CHECK(rSmall <= 3.0 + 1e-9);
  CHECK(r1 > 3.2 && r1 <= 5.0 + 1e-9);
  CHECK(rLarge > 5.0);
  CHECK(std::fabs(h2 / h1 - 1.5) < 0.05);
  CHECK(std::fabs(a2 / a1 - 2) < 0.1);

  // Street trees stand on the sidewalks, inside a street's strip.
  auto onStreets = [](const sim::CityModel& m) {
    int n = 0;
    for (const auto& p : m.plants) {
      const double x = 0.5 * (p.crown[0].lo.x() + p.crown[0].hi.x()), y = 0.5 * (p.crown[0].lo.y() + p.crown[0].hi.y());
      for (const auto& s : m.streets)
        if (std::fabs((s.axis == 0 ? x : y) - s.center) <= s.halfWidth) { ++n; break; }
    }
    return n;
  };
  const int none = onStreets(model([](CitySimOptions& o) { o.streetTreeShare = 0; }));
  const int all = onStreets(model([](CitySimOptions& o) { o.streetTreeShare = 1; }));
  std::printf("  street trees: %d (share 0), %d (share 1), %d (default)\n", none, all, onStreets(normal));
  CHECK_EQ(none, 0);
  CHECK(all > 2 * onStreets(normal));

  auto cars = [](const sim::CityModel& m) { return double(m.cars.size()); };
  const double few = cars(model([](CitySimOptions& o) { o.carDensity = 0.4; }));
  const double many = cars(model([](CitySimOptions& o) { o.carDensity = 2; }));
  std::printf("  cars: %.0f (x0.4), %.0f (default), %.0f (x2)\n", few, cars(normal), many);
  CHECK(few < 0.6 * cars(normal));
  CHECK(many > 1.5 * cars(normal));
}

TEST_CASE("--target-points: epoch 2 holds about the points asked; the options simulated give the pair again") {
  for (std::uint64_t v : {1, 2, 3}) {
    CitySimOptions o = variedCitySimOptions(v, options(kDefaultSeed, 200));
    o.targetPoints2 = 60000;
    const SimulatedPair p = simulateCityPair(o);
    std::printf("  vary %llu: %zu epoch-2 points on %.1f m\n", (unsigned long long)v, p.epoch2.size(), p.options.size);
    CHECK(std::fabs(p.epoch2.size() / 60000.0 - 1) < 0.15);
    CHECK_EQ(p.options.targetPoints2, 0.0);
    CHECK(p.description.find("--target-points 6e+04") != std::string::npos);
    if (v == 1) {
      const SimulatedPair again = simulateCityPair(p.options);
      CHECK(identical(p.epoch1, again.epoch1));
      CHECK(identical(p.epoch2, again.epoch2));
    }
  }
  // The pulse count it sizes from: one line per place without side-lap; overlaps twice.
  sim::SurveyParams s;
  s.density = 6;
  s.headingDeg = 37;
  CHECK_NEAR(sim::pulsesOverTile(s, 200) / (6 * 200.0 * 200.0), 1.0, 1e-9);
  s.sideLap = 0.4;
  s.flightHeight = 300;
  CHECK_NEAR(sim::pulsesOverTile(s, 3000) / (6 * 3000.0 * 3000.0), 1 / 0.6, 0.03);
  s.sideLap = 0;
  s.crossHeadingDeg = 127;
  CHECK_NEAR(sim::pulsesOverTile(s, 500) / (6 * 500.0 * 500.0), 1.0, 1e-9);
}

TEST_CASE("cross strips, side-lap and jitter: still the same whatever the number of threads") {
  CitySimOptions o = variedCitySimOptions(5, options(3, 80));
  o.crossHeading2 = 45;
  o.sideLap2 = 0.3;
  o.jitter2 = 0.05;
  o.stripOffset2 = 0.05;
  CHECK(sameOnAnyThreads(o));
}

TEST_CASE("the description names every survey and city parameter as the option that gives it") {
  const SimulatedPair p = simulateCityPair(variedCitySimOptions(11, options(4, 60)));
  for (const CitySimParameter& q : citySimParameters()) {
    const std::string name = q.name;
    if (name == "size" || name == "target-points") continue;  // in the tile line
    CHECK(p.description.find("--" + name + " ") != std::string::npos);
  }
  CHECK(p.description.find("--heading1 seed") == std::string::npos);  // the heading drawn, as a number
  CHECK(p.description.find("--edge-changes") != std::string::npos);
}

TEST_CASE("out-of-range values are refused, naming the option") {
  for (const CitySimParameter& q : citySimParameters()) {
    const std::string name = std::string("--") + q.name;
    for (double bad : {q.lo - 1, q.hi + 1, std::nan("")}) {
      if (std::isnan(bad) && q.nanWord) continue;
      CitySimOptions o;
      o.*q.field = bad;
      CHECK_THROWS_WITH(validateCitySimOptions(o), name + " must be in");
    }
    if (q.openLow) {
      CitySimOptions o;
      o.*q.field = q.lo;
      CHECK_THROWS_WITH(validateCitySimOptions(o), name);
    }
  }
  CitySimOptions o;
  o.heading1 = kFromSeed;
  o.crossHeading2 = kNone;
  validateCitySimOptions(o);  // NaN where it means something
  o.targetPoints2 = 50;       // under what a 20 m tile holds
  CHECK_THROWS_WITH(simulateCityPair(o), "--target-points");
  o.targetPoints2 = 1.5e8;    // over what 4000 m hold at 6 pulses/m2
  CHECK_THROWS_WITH(simulateCityPair(o), "--target-points");
}
