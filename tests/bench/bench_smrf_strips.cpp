// SMRF's surface of a campaign-sized minimum raster, whole (smrfSurface, as an in-memory cloud
// gets it) against in strips of rows (smrfSurfaceInStrips, and smrfGroundBandInStrips: the ground
// test a streamed pair keeps, 8 bytes per cell): wall time
// and peak resident memory above the input raster, in bytes per cell (1 m cells: bytes per m²),
// and whether the strips' surface is the whole one's bit for bit. Each variant runs in a child
// process (fork) so that each has its own peak (its VmHWM at the end less its VmRSS at the start:
// the input raster, float, is the parent's and not counted; the whole variant's double copy of
// it, smrfSurface's input, is). One JSON line per variant.
// Usage: bench_smrf_strips [cols (3000)] [rows (3000)] [strip rows, comma-separated (0 = default)]
//        bench_smrf_strips CLOUD [strip rows]   (the minimum raster of a cloud file, 1 m cells)
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "bench_env.h"
#include "common/rng.h"
#include "geometry/smrf.h"
#include "io/cloud_io.h"

using namespace dc3dcd;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// /proc/self/status's "VmRSS" (resident now) or "VmHWM" (its peak), bytes.
double statusBytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) * 1024.0;
  return 0;
}

// A rolling terrain with a building every ~60 m, some vegetation, 25 % empty cells and a 150 m lake.
std::vector<float> minimumRaster(int cols, int rows) {
  Rng rng(11);
  std::vector<float> z(std::size_t(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float v = float(0.01 * c + 0.02 * r + 2 * std::sin(c / 90.0) * std::cos(r / 70.0) + 0.05 * uniform01(rng));
      if (c % 60 < 25 && r % 60 < 20) v += 8;
      if (uniform01(rng) < 0.03) v += 3 + 6 * float(uniform01(rng));
      const bool lake = std::hypot(c - cols / 2.0, r - rows / 2.0) < 75;
      if (lake || uniform01(rng) < 0.25) v = std::numeric_limits<float>::quiet_NaN();
      z[std::size_t(r) * cols + c] = v;
    }
  return z;
}

// FNV-1a over the bits of a raster.
template <class T>
std::uint64_t digest(const std::vector<T>& v, std::uint64_t h = 1469598103934665603ull) {
  for (const T d : v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &d, sizeof d);
    if (std::isnan(d)) bits = 0x7ff8000000000000ull;
    for (int k = 0; k < 8; ++k) h = (h ^ ((bits >> (8 * k)) & 0xff)) * 1099511628211ull;
  }
  return h;
}

struct Run {
  double seconds = 0, peakBytes = 0;
  std::uint64_t surface = 0, band = 0;  // digests
};

enum class Variant { Whole, Strips, Band };

// Whole: smrfSurface (and, after its peak, its band for the digest); Strips: smrfSurfaceInStrips;
// Band: smrfGroundBandInStrips (what StreamedPair keeps).
Run measure(const SmrfGrid& grid, const std::vector<float>& zMin, Variant variant, int stripRows) {
  int fd[2];
  if (pipe(fd) != 0) std::abort();
  const pid_t child = fork();
  if (child == 0) {
    close(fd[0]);
    Run r;
    const double before = statusBytes("VmRSS");
    SmrfOptions o;
    o.stripRows = stripRows;
    const double t0 = now();
    if (variant == Variant::Band) {
      const SmrfGroundBand b = smrfGroundBandInStrips(grid, zMin, o);
      r.seconds = now() - t0;
      r.peakBytes = statusBytes("VmHWM") - before;
      r.band = digest(b.hi, digest(b.lo));
    } else {
      const SmrfSurface s = variant == Variant::Whole
                                ? smrfSurface(grid, std::vector<double>(zMin.begin(), zMin.end()), o)
                                : smrfSurfaceInStrips(grid, zMin, o);
      r.seconds = now() - t0;
      r.peakBytes = statusBytes("VmHWM") - before;
      r.surface = digest(s.threshold, digest(s.provisionalDem));
      if (variant == Variant::Whole) {
        const SmrfGroundBand b = smrfGroundBand(s);
        r.band = digest(b.hi, digest(b.lo));
      }
    }
    if (write(fd[1], &r, sizeof r) != ssize_t(sizeof r)) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  Run r;
  if (read(fd[0], &r, sizeof r) != ssize_t(sizeof r)) std::fprintf(stderr, "child failed\n");
  close(fd[0]);
  int status = 0;
  waitpid(child, &status, 0);
  return r;
}

// The minimum z per 1 m cell of a cloud file (its float offsets), as StreamedPair builds it.
std::vector<float> minimumRaster(const std::string& path, SmrfGrid& grid) {
  const PointCloud cloud = readCloud(path);
  const float* p = cloud.positions();
  float lo[2] = {p[0], p[1]}, hi[2] = {p[0], p[1]};
  for (std::size_t i = 0; i < cloud.size(); ++i)
    for (int d = 0; d < 2; ++d) lo[d] = std::min(lo[d], p[3 * i + d]), hi[d] = std::max(hi[d], p[3 * i + d]);
  grid = smrfGrid(lo[0], lo[1], hi[0], hi[1]);
  std::vector<float> z(grid.size(), std::numeric_limits<float>::quiet_NaN());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    float& v = z[grid.cellOf(p[3 * i], p[3 * i + 1])];
    if (std::isnan(v) || p[3 * i + 2] < v) v = p[3 * i + 2];
  }
  return z;
}

}  // namespace

int main(int argc, char** argv) {
  const bool file = argc > 1 && !std::isdigit(static_cast<unsigned char>(argv[1][0]));
  int cols = 0, rows = 0;
  SmrfGrid grid;
  std::vector<float> zMin;
  if (file) {
    zMin = minimumRaster(argv[1], grid);
    cols = grid.cols, rows = grid.rows;
  } else {
    cols = argc > 1 ? std::stoi(argv[1]) : 3000, rows = argc > 2 ? std::stoi(argv[2]) : 3000;
    grid = smrfGrid(0, 0, cols - 0.5, rows - 0.5);
    zMin = minimumRaster(cols, rows);
  }
  const std::vector<int> strips = test::commaList<int>(argc > (file ? 2 : 3) ? argv[file ? 2 : 3] : "0");
  const double cells = double(grid.size());
  const Run whole = measure(grid, zMin, Variant::Whole, 0);
  std::printf("{\"variant\": \"whole\", \"cols\": %d, \"rows\": %d, \"seconds\": %.2f, \"peak_mb\": %.1f, \"bytes_per_cell\": %.1f}\n",
              cols, rows, whole.seconds, whole.peakBytes / 1e6, whole.peakBytes / cells);
  for (const int s : strips)
    for (const Variant v : {Variant::Strips, Variant::Band}) {
      const Run r = measure(grid, zMin, v, s);
      const bool same = v == Variant::Band ? r.band == whole.band : r.surface == whole.surface;
      std::printf("{\"variant\": \"%s\", \"strip_rows\": %d, \"halo\": %d, \"cols\": %d, \"rows\": %d, "
                  "\"seconds\": %.2f, \"peak_mb\": %.1f, \"bytes_per_cell\": %.1f, \"identical\": %s}\n",
                  v == Variant::Band ? "band" : "strips", smrfStripRows(grid, SmrfOptions{1.0, 0.15, 33.0, 0.5, 1.25, s}),
                  smrfStripHalo(SmrfOptions{}), cols, rows, r.seconds, r.peakBytes / 1e6, r.peakBytes / cells,
                  same ? "true" : "false");
    }
  return 0;
}
