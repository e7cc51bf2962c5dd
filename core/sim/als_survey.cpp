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

// The geometry of one survey in the frame of its flight lines (s along, c across the lines,
// both from the tile centre).
struct Survey {
  const Scene& scene;
  const SurveyParams& par;
  Rect tile, reach;
  Eigen::Vector2d along, across, centre;
  double zRef, spacing, margin, half, step, scanPeriod;
  int lines, scanLines, pulsesPerScan;

  Survey(const Scene& sc, const CityModel& model, const SurveyParams& p) : scene(sc), par(p), tile(model.tile) {
    zRef = 0.5 * (model.terrain.minHeight() + model.terrain.maxHeight());
    const double tanMax = std::tan(p.maxScanAngleDeg * kPi / 180);
    spacing = 2 * p.flightHeight * tanMax;                         // strips just touch
    margin = (sc.top() - sc.bottom()) * tanMax * 1.2 + 1.0;       // reach of an oblique ray
    const double h = p.headingDeg * kPi / 180;
    along = {std::cos(h), std::sin(h)};
    across = {-std::sin(h), std::cos(h)};
    centre = {tile.cx(), tile.cy()};
    half = 0.5 * tile.width() * (std::fabs(along.x()) + std::fabs(along.y()));  // the tile in line frame
    step = 1.0 / std::sqrt(p.density);
    reach = tile.expanded(margin);
    lines = int(std::ceil((2 * half - p.lineOffset * spacing) / spacing)) + 1;
    scanLines = int(std::ceil(2 * half / step));
    pulsesPerScan = int(std::ceil((spacing + 2 * margin) / step));
    scanPeriod = step / p.speed;
  }
  double lineCentre(int k) const { return -half + (par.lineOffset - 0.5) * spacing + k * spacing; }
  double lineStart(int k) const { return par.gpsStart + k * (scanLines * scanPeriod + kLineTurnSeconds); }
};

constexpr int kRowsPerBlock = 32;  // scan lines per work item (each has its own random stream)

// Scans rows [i0, i1) of flight line k (in flight order) into `col`.
void scanBlock(const Survey& sv, int k, int i0, int i1, Columns& col) {
  const SurveyParams& par = sv.par;
  Rng rng(deriveSeed(deriveSeed(par.seed, std::uint64_t(k)), std::uint64_t(i0)));
  RayScratch scratch;
  Echo echoes[kMaxReturns];
  const double cLine = sv.lineCentre(k);
  const bool forward = k % 2 == 0;  // lines are flown back and forth
  const std::uint16_t lineId = std::uint16_t(par.firstLineId + k);
  for (int i = i0; i < i1; ++i) {
    const int row = forward ? i : sv.scanLines - 1 - i;
    const double scanTime = sv.lineStart(k) + i * sv.scanPeriod;
    for (int j = 0; j < sv.pulsesPerScan; ++j) {
      const double s = -sv.half + (row + 0.5 + kJitter * (uniform01(rng) - 0.5)) * sv.step;
      const double c = cLine - 0.5 * sv.spacing - sv.margin + (j + 0.5 + kJitter * (uniform01(rng) - 0.5)) * sv.step;
      const Eigen::Vector2d target = sv.centre + s * sv.along + c * sv.across;
      if (!sv.reach.contains(target.x(), target.y())) continue;
      // Across-track scanning: the ray lies in the vertical plane through the line, normal to it.
      const double offset = c - cLine;
      const Eigen::Vector3d d =
          Eigen::Vector3d(offset * sv.across.x(), offset * sv.across.y(), -par.flightHeight).normalized();
      const Eigen::Vector3d o =
          Eigen::Vector3d(target.x(), target.y(), sv.zRef) - d * ((sv.scene.top() - sv.zRef) / -d.z());
      const RayStop stop = sv.scene.cast(o, d, scratch);
      const int n = traceEchoes(sv.scene, o, d, stop, scratch.spans, rng, echoes);
      if (n == 0) continue;
      const Eigen::Vector3d first = o + echoes[0].t * d;
      if (std::fabs((first.head<2>() - sv.centre).dot(sv.across) - cLine) > 0.5 * sv.spacing) continue;  // another line's
      const double gps = scanTime + (double(j) / sv.pulsesPerScan) * sv.scanPeriod;
      const std::int8_t angle = std::int8_t(std::lround(std::atan2(offset, par.flightHeight) * 180 / kPi));
      for (int e = 0; e < n; ++e) {
        const Echo& echo = echoes[e];
        const Eigen::Vector3d p = o + (echo.t + par.rangeNoise * standardNormal(rng)) * d;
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

}  // namespace

SurveyResult scanEpoch(const Scene& scene, const CityModel& model, const SurveyParams& par,
                       const Eigen::Vector3d& origin, bool surfaceAttribute, Progress& progress) {
  const Survey sv(scene, model, par);
  struct Block {
    int line, i0, i1;
  };
  std::vector<Block> blocks;
  for (int k = 0; k < sv.lines; ++k)
    for (int i = 0; i < sv.scanLines; i += kRowsPerBlock) blocks.push_back({k, i, std::min(sv.scanLines, i + kRowsPerBlock)});

  // Blocks run in parallel, each on its own random stream, and are joined in flight order: the
  // result does not depend on the number of threads.
  std::vector<Columns> parts(blocks.size());
  std::atomic<std::size_t> done{0};
  parallelForChunks(blocks.size(), progress, [&](std::size_t b, NoChunkState&) {
    scanBlock(sv, blocks[b].line, blocks[b].i0, blocks[b].i1, parts[b]);
    progress.report(double(++done) / blocks.size(), "scanning flight line " + std::to_string(par.firstLineId + blocks[b].line));
  });

  Columns col;
  std::size_t total = 0;
  for (const Columns& p : parts) total += p.gpsTime.size();
  col.xyz.reserve(3 * total);
  std::vector<bool> lineUsed(sv.lines, false);
  for (std::size_t b = 0; b < parts.size(); ++b) {
    Columns& p = parts[b];
    if (!p.gpsTime.empty()) lineUsed[blocks[b].line] = true;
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
