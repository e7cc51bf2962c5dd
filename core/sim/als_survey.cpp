#include "sim/als_survey.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "common/parallel_chunks.h"
#include "common/rng.h"

namespace dc3dcd::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxReturns = 5;         // LAS point formats 0-5 carry at most 5 returns
constexpr double kDeadZone = 1.2;      // metres: two echoes closer than this merge into one
constexpr double kContinue = 0.5;      // chance a pulse keeps enough energy after a canopy echo
constexpr double kJitter = 0.8;        // of the pulse spacing: irregular but even pattern
constexpr double kLineTurnSeconds = 120;

// The channels of the cloud, filled pulse by pulse.
struct Columns {
  std::vector<float> xyz;
  std::vector<std::uint16_t> intensity, lineId;
  std::vector<std::uint8_t> returnNumber, numberOfReturns, classification, surface;
  std::vector<std::int8_t> scanAngle;
  std::vector<double> gpsTime;
  std::vector<std::int32_t> label;
};

struct Echo {
  double t;
  SurfaceInfo info;
  double energy;
};

// The echoes of one pulse: vegetation interactions drawn as a turbid medium (exponential free
// path with the volume's extinction), then the solid or ground where the ray stops, if the pulse
// still has energy and that surface is out of the dead zone of the previous echo.
int traceEchoes(const Scene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d, const RayStop& stop,
                const std::vector<VegetationSpan>& spans, Rng& rng, Echo* echoes) {
  auto freePath = [&] { return -std::log(1.0 - uniform01(rng)); };
  int n = 0;
  double tFree = 0, energy = 1.0;
  double optical = freePath();
  bool spent = false;
  for (const VegetationSpan& s : spans) {
    const double k = scene.extinction(s.volume);
    double a = std::max(s.tIn, tFree);
    while (!spent && a < s.tOut) {
      const double reach = a + optical / k;
      if (reach >= s.tOut) {
        optical -= (s.tOut - a) * k;
        break;
      }
      SurfaceInfo info = scene.vegetationAt(s.volume, o + reach * d);
      info.cosIncidence = float(0.3 + 0.7 * uniform01(rng));  // leaves face every way
      echoes[n++] = {reach, info, 0.5 * energy};
      energy *= 0.5;
      spent = n == kMaxReturns || uniform01(rng) >= kContinue;
      tFree = a = reach + kDeadZone;
      optical = freePath();
    }
    if (spent) break;
  }
  if (!spent && (n == 0 || stop.t - echoes[n - 1].t >= kDeadZone)) echoes[n++] = {stop.t, stop.info, energy};
  return n;
}

// The flight lines of one set in their frame (s along, c across the lines, both from the tile
// centre): lines k in [firstLine, endLine), centred every `spacing`, each covering `swath`.
struct LinePattern {
  Eigen::Vector2d along, across, centre;
  double swath, spacing, half;
  int firstLine, endLine;

  LinePattern(const SurveyParams& p, const Rect& tile) {
    swath = 2 * p.flightHeight * std::tan(p.maxScanAngleDeg * kPi / 180);
    spacing = swath * (1 - p.sideLap);
    const double h = p.headingDeg * kPi / 180;
    along = {std::cos(h), std::sin(h)};
    across = {-std::sin(h), std::cos(h)};
    centre = {tile.cx(), tile.cy()};
    half = 0.5 * tile.width() * (std::fabs(along.x()) + std::fabs(along.y()));  // the tile in line frame
    // The lines of the pattern that reach the tile, and with side-lap those beyond them whose
    // swath still does.
    const int extra = p.sideLap > 0 ? int(std::ceil(0.5 * (swath - spacing) / spacing)) : 0;
    firstLine = -extra;
    endLine = int(std::ceil((2 * half - p.lineOffset * spacing) / spacing)) + 1 + extra;
  }
  int lines() const { return endLine - firstLine; }
  // Centre of the n-th line flown (n from 0).
  double lineCentre(const SurveyParams& p, int n) const {
    return -half + (p.lineOffset - 0.5) * spacing + (n + firstLine) * spacing;
  }
};

// The geometry of one set of lines over the scene.
struct Survey {
  const Scene& scene;
  const SurveyParams& par;
  Rect tile, reach;
  LinePattern pattern;
  double zRef, margin, step, scanPeriod;
  int scanLines, pulsesPerScan;

  Survey(const Scene& sc, const CityModel& model, const SurveyParams& p)
      : scene(sc), par(p), tile(model.tile), pattern(p, model.tile) {
    zRef = 0.5 * (model.terrain.minHeight() + model.terrain.maxHeight());
    const double tanMax = std::tan(p.maxScanAngleDeg * kPi / 180);
    margin = (sc.top() - sc.bottom()) * tanMax * 1.2 + 1.0;  // reach of an oblique ray
    step = 1.0 / std::sqrt(p.density);
    reach = tile.expanded(margin);
    scanLines = int(std::ceil(2 * pattern.half / step));
    pulsesPerScan = int(std::ceil((pattern.swath + 2 * margin) / step));
    scanPeriod = step / p.speed;
  }
  double lineStart(int n) const { return par.gpsStart + n * (scanLines * scanPeriod + kLineTurnSeconds); }
};

constexpr int kRowsPerBlock = 32;  // scan lines per work item (each has its own random stream)
constexpr std::uint64_t kJitterStream = ~0ULL, kStripStream = ~1ULL, kCrossStream = 0x63726f7373ULL;

// The plan shift of the n-th flight line: stripOffset metres in a direction of its own.
Eigen::Vector2d stripShift(const SurveyParams& par, int n) {
  if (par.stripOffset <= 0) return Eigen::Vector2d::Zero();
  Rng rng(deriveSeed(deriveSeed(par.seed, std::uint64_t(n)), kStripStream));
  const double a = 2 * kPi * uniform01(rng);
  return par.stripOffset * Eigen::Vector2d(std::cos(a), std::sin(a));
}

// Scans rows [i0, i1) of the line-th flight line flown (from 0) into `col`.
void scanBlock(const Survey& sv, int line, int i0, int i1, Columns& col) {
  const SurveyParams& par = sv.par;
  const LinePattern& lp = sv.pattern;
  const std::uint64_t blockSeed = deriveSeed(deriveSeed(par.seed, std::uint64_t(line)), std::uint64_t(i0));
  Rng rng(blockSeed);
  Rng jitterRng(deriveSeed(blockSeed, kJitterStream));  // apart: jitter leaves the pulses as they are
  const Eigen::Vector2d lineShift = stripShift(par, line);
  RayScratch scratch;
  Echo echoes[kMaxReturns];
  const double cLine = lp.lineCentre(par, line);
  const bool forward = line % 2 == 0;  // lines are flown back and forth
  const std::uint16_t lineId = std::uint16_t(par.firstLineId + line);
  for (int i = i0; i < i1; ++i) {
    const int row = forward ? i : sv.scanLines - 1 - i;
    const double scanTime = sv.lineStart(line) + i * sv.scanPeriod;
    for (int j = 0; j < sv.pulsesPerScan; ++j) {
      const double s = -lp.half + (row + 0.5 + kJitter * (uniform01(rng) - 0.5)) * sv.step;
      const double c = cLine - 0.5 * lp.swath - sv.margin + (j + 0.5 + kJitter * (uniform01(rng) - 0.5)) * sv.step;
      const Eigen::Vector2d target = lp.centre + s * lp.along + c * lp.across;
      if (!sv.reach.contains(target.x(), target.y())) continue;
      // Across-track scanning: the ray lies in the vertical plane through the line, normal to it.
      const double offset = c - cLine;
      const Eigen::Vector3d d =
          Eigen::Vector3d(offset * lp.across.x(), offset * lp.across.y(), -par.flightHeight).normalized();
      const Eigen::Vector3d o =
          Eigen::Vector3d(target.x(), target.y(), sv.zRef) - d * ((sv.scene.top() - sv.zRef) / -d.z());
      const RayStop stop = sv.scene.cast(o, d, scratch);
      const int n = traceEchoes(sv.scene, o, d, stop, scratch.spans, rng, echoes);
      if (n == 0) continue;
      const Eigen::Vector3d first = o + echoes[0].t * d;
      if (std::fabs((first.head<2>() - lp.centre).dot(lp.across) - cLine) > 0.5 * lp.swath) continue;  // another line's
      const double gps = scanTime + (double(j) / sv.pulsesPerScan) * sv.scanPeriod;
      const std::int8_t angle = std::int8_t(std::lround(std::atan2(offset, par.flightHeight) * 180 / kPi));
      // Where the system believes the pulse went: off by the line's shift and the pulse's jitter.
      Eigen::Vector2d shift = lineShift;
      if (par.jitter > 0) shift += par.jitter * Eigen::Vector2d(standardNormal(jitterRng), standardNormal(jitterRng));
      const bool shifted = shift.x() != 0 || shift.y() != 0;
      for (int e = 0; e < n; ++e) {
        const Echo& echo = echoes[e];
        Eigen::Vector3d p = o + (echo.t + par.rangeNoise * standardNormal(rng)) * d;
        if (shifted) p.head<2>() += shift;
        const double gain = 1.0 + 0.06 * standardNormal(rng);
        if (!(p.x() >= sv.tile.x0 && p.x() < sv.tile.x1 && p.y() >= sv.tile.y0 && p.y() < sv.tile.y1)) continue;
        col.xyz.insert(col.xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
        const double raw = 65535.0 * echo.info.reflectance * echo.info.cosIncidence * echo.energy * gain;
        col.intensity.push_back(std::uint16_t(std::clamp(raw, 0.0, 65535.0)));
        col.returnNumber.push_back(std::uint8_t(e + 1));
        col.numberOfReturns.push_back(std::uint8_t(n));
        col.classification.push_back(echo.info.classification);
        col.surface.push_back(std::uint8_t(echo.info.surface));
        col.scanAngle.push_back(angle);
        col.gpsTime.push_back(gps);
        col.lineId.push_back(lineId);
        col.label.push_back(echo.info.label);
      }
    }
  }
}

template <class T>
void append(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

// The sets of lines an epoch flies: one, or with cross strips two at half the density each (the
// second's ids and GPS time are set when the first is laid out).
std::vector<SurveyParams> lineSets(const SurveyParams& par) {
  if (std::isnan(par.crossHeadingDeg)) return {par};
  SurveyParams first = par;
  first.density = 0.5 * par.density;
  SurveyParams cross = first;
  cross.headingDeg = par.crossHeadingDeg;
  cross.seed = deriveSeed(par.seed, kCrossStream);
  return {first, cross};
}

// Share of the square [0, S]^2 whose coordinate (p - centre) . across is at most t, where
// w1 = S |across.x| and w2 = S |across.y|: the coordinate is the sum of two uniform variables.
double squareShareBelow(double t, double w1, double w2) {
  if (w1 < w2) std::swap(w1, w2);
  if (w2 < 1e-9 * w1) return std::clamp((t + 0.5 * w1) / w1, 0.0, 1.0);
  auto ramp = [w1](double y) {  // the integral of clamp(y, 0, w1)
    return y <= 0 ? 0.0 : y <= w1 ? 0.5 * y * y : 0.5 * w1 * w1 + w1 * (y - w1);
  };
  return (ramp(t + 0.5 * (w1 + w2)) - ramp(t + 0.5 * (w1 - w2))) / (w1 * w2);
}

}  // namespace

double pulsesOverTile(const SurveyParams& par, double size) {
  const Rect tile{0, 0, size, size};
  double pulses = 0;
  for (const SurveyParams& set : lineSets(par)) {
    const LinePattern lp(set, tile);
    const double w1 = size * std::fabs(lp.across.x()), w2 = size * std::fabs(lp.across.y());
    for (int n = 0; n < lp.lines(); ++n) {
      const double c = lp.lineCentre(set, n);
      const double share = squareShareBelow(c + 0.5 * lp.swath, w1, w2) - squareShareBelow(c - 0.5 * lp.swath, w1, w2);
      pulses += set.density * size * size * share;
    }
  }
  return pulses;
}

SurveyResult scanEpoch(const Scene& scene, const CityModel& model, const SurveyParams& par,
                       const Eigen::Vector3d& origin, bool surfaceAttribute, Progress& progress) {
  std::vector<SurveyParams> sets = lineSets(par);
  std::vector<Survey> surveys;
  surveys.reserve(sets.size());  // each survey refers to its set
  for (std::size_t k = 0; k < sets.size(); ++k) {
    if (k > 0) {
      const Survey& before = surveys.back();
      sets[k].gpsStart = before.lineStart(before.pattern.lines());
      sets[k].firstLineId = std::uint16_t(sets[k - 1].firstLineId + before.pattern.lines());
    }
    surveys.emplace_back(scene, model, sets[k]);
  }
  struct Block {
    int set, line, i0, i1;
  };
  std::vector<Block> blocks;
  std::vector<int> firstLineOfSet;  // index of the set's first line in lineUsed
  int lineCount = 0;
  for (int k = 0; k < int(surveys.size()); ++k) {
    const Survey& sv = surveys[k];
    firstLineOfSet.push_back(lineCount);
    lineCount += sv.pattern.lines();
    for (int n = 0; n < sv.pattern.lines(); ++n)
      for (int i = 0; i < sv.scanLines; i += kRowsPerBlock)
        blocks.push_back({k, n, i, std::min(sv.scanLines, i + kRowsPerBlock)});
  }

  // Blocks run in parallel, each on its own random stream, and are joined in flight order: the
  // result does not depend on the number of threads.
  std::vector<Columns> parts(blocks.size());
  std::atomic<std::size_t> done{0};
  parallelForChunks(blocks.size(), progress, [&](std::size_t b, NoChunkState&) {
    const Block& block = blocks[b];
    scanBlock(surveys[block.set], block.line, block.i0, block.i1, parts[b]);
    progress.report(double(++done) / blocks.size(),
                    "scanning flight line " + std::to_string(sets[block.set].firstLineId + block.line));
  });

  Columns col;
  std::size_t total = 0;
  for (const Columns& p : parts) total += p.gpsTime.size();
  col.xyz.reserve(3 * total);
  std::vector<bool> lineUsed(lineCount, false);
  for (std::size_t b = 0; b < parts.size(); ++b) {
    Columns& p = parts[b];
    if (!p.gpsTime.empty()) lineUsed[firstLineOfSet[blocks[b].set] + blocks[b].line] = true;
    append(col.xyz, p.xyz);
    append(col.intensity, p.intensity);
    append(col.lineId, p.lineId);
    append(col.returnNumber, p.returnNumber);
    append(col.numberOfReturns, p.numberOfReturns);
    append(col.classification, p.classification);
    append(col.surface, p.surface);
    append(col.scanAngle, p.scanAngle);
    append(col.gpsTime, p.gpsTime);
    append(col.label, p.label);
    p = Columns();  // free as we go: the 1000 m tile has millions of points
  }

  SurveyResult out;
  out.flightLines = int(std::count(lineUsed.begin(), lineUsed.end(), true));
  out.nextLineId = std::uint16_t(sets.back().firstLineId + surveys.back().pattern.lines());
  PointCloud& cloud = out.cloud;
  cloud.setOrigin(origin);
  cloud.positionVector() = std::move(col.xyz);
  cloud.add(attr::Intensity, col.intensity, "");
  cloud.add(attr::ReturnNumber, col.returnNumber, "");
  cloud.add(attr::NumberOfReturns, col.numberOfReturns, "");
  cloud.add(attr::Classification, col.classification, "");
  cloud.add(attr::ScanAngle, col.scanAngle, "");
  cloud.add(attr::PointSourceId, col.lineId, "");
  cloud.add(attr::GpsTime, col.gpsTime, "");
  cloud.add(attr::ChangeLabel, col.label, "Urb3DCD change class");
  if (surfaceAttribute) cloud.add("sim_surface", col.surface, "simulated surface hit");
  progress.report(1.0, "scanned");
  return out;
}

}  // namespace dc3dcd::sim
