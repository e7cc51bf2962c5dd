#include "sim/als_survey.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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

}  // namespace

SurveyResult scanEpoch(const Scene& scene, const CityModel& model, const SurveyParams& par,
                       const Eigen::Vector3d& origin, bool surfaceAttribute, Progress& progress) {
  const Rect& tile = model.tile;
  const double zRef = 0.5 * (model.terrain.minHeight() + model.terrain.maxHeight());
  const double tanMax = std::tan(par.maxScanAngleDeg * kPi / 180);
  const double spacing = 2 * par.flightHeight * tanMax;       // line spacing: strips just touch
  const double margin = (scene.top() - scene.bottom()) * tanMax * 1.2 + 1.0;  // oblique reach
  const double h = par.headingDeg * kPi / 180;
  const Eigen::Vector2d along(std::cos(h), std::sin(h)), across(-std::sin(h), std::cos(h));
  const Eigen::Vector2d centre(tile.cx(), tile.cy());
  const double half = 0.5 * tile.width() * (std::fabs(along.x()) + std::fabs(along.y()));  // tile in line frame
  const double step = 1.0 / std::sqrt(par.density);
  const Rect reach = tile.expanded(margin);

  const int lines = int(std::ceil((2 * half - par.lineOffset * spacing) / spacing)) + 1;
  const int scanLines = int(std::ceil(2 * half / step));
  const int pulsesPerScan = int(std::ceil((spacing + 2 * margin) / step));
  const double scanPeriod = step / par.speed;

  Columns col;
  const std::size_t expected = std::size_t(tile.area() * par.density * 1.15);
  col.xyz.reserve(3 * expected);
  RayScratch scratch;
  Echo echoes[kMaxReturns];
  double lineStart = par.gpsStart;
  int linesUsed = 0;
  for (int k = 0; k < lines; ++k) {
    const std::size_t pointsBefore = col.gpsTime.size();
    Rng rng(deriveSeed(par.seed, std::uint64_t(k)));
    const double cLine = -half + (par.lineOffset - 0.5) * spacing + k * spacing;
    const bool forward = k % 2 == 0;  // lines are flown back and forth
    const std::uint16_t lineId = std::uint16_t(par.firstLineId + k);
    for (int i = 0; i < scanLines; ++i) {
      if (i % 64 == 0) {
        progress.checkCancel();
        progress.report((k + double(i) / scanLines) / lines, "scanning flight line " + std::to_string(lineId));
      }
      const int row = forward ? i : scanLines - 1 - i;
      const double scanTime = lineStart + i * scanPeriod;
      for (int j = 0; j < pulsesPerScan; ++j) {
        const double s = -half + (row + 0.5 + kJitter * (uniform01(rng) - 0.5)) * step;
        const double c = cLine - 0.5 * spacing - margin + (j + 0.5 + kJitter * (uniform01(rng) - 0.5)) * step;
        const Eigen::Vector2d target = centre + s * along + c * across;
        if (!reach.contains(target.x(), target.y())) continue;
        // Across-track scanning: the ray lies in the vertical plane through the line, normal to it.
        const double offset = c - cLine;
        const Eigen::Vector3d d = Eigen::Vector3d(offset * across.x(), offset * across.y(), -par.flightHeight).normalized();
        const Eigen::Vector3d o = Eigen::Vector3d(target.x(), target.y(), zRef) - d * ((scene.top() - zRef) / -d.z());
        const RayStop stop = scene.cast(o, d, scratch);
        const int n = traceEchoes(scene, o, d, stop, scratch.spans, rng, echoes);
        if (n == 0) continue;
        const Eigen::Vector3d first = o + echoes[0].t * d;
        if (std::fabs((first.head<2>() - centre).dot(across) - cLine) > 0.5 * spacing) continue;  // another line's
        const double gps = scanTime + (double(j) / pulsesPerScan) * scanPeriod;
        const double angle = std::atan2(offset, par.flightHeight) * 180 / kPi;
        for (int e = 0; e < n; ++e) {
          const Echo& echo = echoes[e];
          const Eigen::Vector3d p = o + (echo.t + par.rangeNoise * standardNormal(rng)) * d;
          const double gain = 1.0 + 0.06 * standardNormal(rng);
          if (!(p.x() >= tile.x0 && p.x() < tile.x1 && p.y() >= tile.y0 && p.y() < tile.y1)) continue;
          col.xyz.insert(col.xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
          const double raw = 65535.0 * echo.info.reflectance * echo.info.cosIncidence * echo.energy * gain;
          col.intensity.push_back(std::uint16_t(std::clamp(raw, 0.0, 65535.0)));
          col.returnNumber.push_back(std::uint8_t(e + 1));
          col.numberOfReturns.push_back(std::uint8_t(n));
          col.classification.push_back(echo.info.classification);
          col.surface.push_back(std::uint8_t(echo.info.surface));
          col.scanAngle.push_back(std::int8_t(std::lround(angle)));
          col.gpsTime.push_back(gps);
          col.lineId.push_back(lineId);
          col.label.push_back(echo.info.label);
        }
      }
    }
    lineStart += scanLines * scanPeriod + kLineTurnSeconds;
    linesUsed += col.gpsTime.size() > pointsBefore;
  }

  SurveyResult out;
  out.flightLines = linesUsed;
  PointCloud& cloud = out.cloud;
  cloud.setOrigin(origin);
  cloud.positionVector() = std::move(col.xyz);
  auto fill = [&](const char* name, const char* description, auto& values) {
    using T = typename std::decay_t<decltype(values)>::value_type;
    AttributeInfo info;
    info.name = name;
    info.type = scalarTypeOf<T>();
    info.description = description;
    T* dst = cloud.addAttribute(info).template data<T>();
    std::memcpy(dst, values.data(), values.size() * sizeof(T));
  };
  fill(attr::Intensity, "", col.intensity);
  fill(attr::ReturnNumber, "", col.returnNumber);
  fill(attr::NumberOfReturns, "", col.numberOfReturns);
  fill(attr::Classification, "", col.classification);
  fill(attr::ScanAngle, "", col.scanAngle);
  fill(attr::PointSourceId, "", col.lineId);
  fill(attr::GpsTime, "", col.gpsTime);
  fill(attr::ChangeLabel, "Urb3DCD change class", col.label);
  if (surfaceAttribute) fill("sim_surface", "simulated surface hit", col.surface);
  progress.report(1.0, "scanned");
  return out;
}

}  // namespace dc3dcd::sim
