#include "nn/kernel_points.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/resources.h"

namespace dc3dcd {
namespace {

using Vec3 = std::array<double, 3>;

struct TryResult {
  std::vector<Vec3> points;
  double finalMaxGradient = std::numeric_limits<double>::infinity();
};

// Random start: the centre at the origin, the others uniform in the ball of radius sqrt(0.5)
// (the reference draws in the cube [-1, 1]^3 and keeps d² < 0.5).
std::vector<Vec3> randomStart(int count, Rng& rng) {
  std::vector<Vec3> p(count, Vec3{0, 0, 0});
  for (int i = 1; i < count; ++i) {
    for (;;) {
      Vec3 c{2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1, 2 * uniform01(rng) - 1};
      if (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] < 0.5) {
        p[i] = c;
        break;
      }
    }
  }
  return p;
}

// Gradient of E = Σ_{i<j} 1/‖p_i − p_j‖ + 5 Σ ‖p_i‖² (1/d repulsion, attraction 10·p).
void energyGradient(const std::vector<Vec3>& p, std::vector<Vec3>& g) {
  const std::size_t n = p.size();
  for (std::size_t j = 0; j < n; ++j) g[j] = {10 * p[j][0], 10 * p[j][1], 10 * p[j][2]};
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t i = 0; i < n; ++i) {
      if (i == j) continue;
      const double dx = p[i][0] - p[j][0], dy = p[i][1] - p[j][1], dz = p[i][2] - p[j][2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double w = 1.0 / (std::pow(d2, 1.5) + 1e-6);
      g[j][0] += dx * w;
      g[j][1] += dy * w;
      g[j][2] += dz * w;
    }
  }
}

TryResult optimiseOnce(int count, Rng& rng, const KernelOptimisation& options) {
  TryResult r;
  r.points = randomStart(count, rng);
  std::vector<Vec3> g(count);
  std::vector<double> norms(count), oldNorms(count, 0.0);
  double movingFactor = 1e-2;
  const double clip = 0.05;
  for (int iter = 0; iter < options.maxIterations; ++iter) {
    energyGradient(r.points, g);
    double maxNorm = 0, maxChange = 0;
    for (int j = 0; j < count; ++j) {
      norms[j] = std::sqrt(g[j][0] * g[j][0] + g[j][1] * g[j][1] + g[j][2] * g[j][2]);
      maxNorm = std::max(maxNorm, norms[j]);
      if (j > 0) maxChange = std::max(maxChange, std::fabs(oldNorms[j] - norms[j]));
    }
    r.finalMaxGradient = maxNorm;
    if (maxChange < options.stopThreshold) break;
    oldNorms = norms;
    for (int j = 1; j < count; ++j) {  // the centre never moves
      const double step = std::min(movingFactor * norms[j], clip) / (norms[j] + 1e-6);
      for (int a = 0; a < 3; ++a) r.points[j][a] -= step * g[j][a];
    }
    movingFactor *= 0.9995;
  }
  return r;
}

}  // namespace

std::vector<double> optimiseKernelDisposition(int kernelPoints, std::uint64_t seed,
                                              const KernelOptimisation& options) {
  if (kernelPoints < 2) throw Error("kernel points: need at least 2, got " + std::to_string(kernelPoints));
  std::vector<TryResult> tries(options.tries);
  // Each try has its own stream, so the result does not depend on the thread count.
#pragma omp parallel for schedule(dynamic, 1)
  for (int t = 0; t < options.tries; ++t) {
    Rng rng(deriveSeed(seed, std::uint64_t(t)));
    tries[t] = optimiseOnce(kernelPoints, rng, options);
  }
  // Smallest final maximal gradient norm wins (the reference's intent; its lock-step loop reads
  // a zeroed row when it stops early and so keeps try 0 — not replicated).
  std::size_t best = 0;
  for (std::size_t t = 1; t < tries.size(); ++t)
    if (tries[t].finalMaxGradient < tries[best].finalMaxGradient) best = t;
  const std::vector<Vec3>& p = tries[best].points;
  double meanRadius = 0;
  for (int i = 1; i < kernelPoints; ++i)
    meanRadius += std::sqrt(p[i][0] * p[i][0] + p[i][1] * p[i][1] + p[i][2] * p[i][2]);
  meanRadius /= double(kernelPoints - 1);
  std::vector<double> out(3 * kernelPoints);
  for (int i = 0; i < kernelPoints; ++i)
    for (int a = 0; a < 3; ++a) out[3 * i + a] = p[i][a] / meanRadius;
  return out;
}

std::string kernelCacheBase(const std::string& directory, int kernelPoints) {
  char name[32];
  std::snprintf(name, sizeof name, "k_%03d_center", kernelPoints);
  return (std::filesystem::path(directory) / name).string();
}

std::string defaultKernelCacheDir() { return resourcePath("kernels"); }

std::vector<double> readKernelDisposition(const std::string& txtPath, int kernelPoints) {
  std::ifstream in(txtPath);
  if (!in) throwFileError(txtPath, "cannot open kernel disposition");
  std::vector<double> out;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double x, y, z;
    if (!(s >> x >> y >> z)) throwFileError(txtPath, "line " + std::to_string(lineNo) + ": expected 3 numbers");
    out.insert(out.end(), {x, y, z});
  }
  if (int(out.size() / 3) != kernelPoints)
    throwFileError(txtPath, "expected " + std::to_string(kernelPoints) + " kernel points, found " +
                                std::to_string(out.size() / 3));
  return out;
}

void writeKernelDisposition(const std::string& basePath, const std::vector<double>& points) {
  const std::size_t n = points.size() / 3;
  std::ostringstream txt, ply;
  txt.precision(17);
  ply.precision(9);
  txt << "# KPConv kernel disposition: " << n << " points, centre first, mean radius 1\n";
  ply << "ply\nformat ascii 1.0\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (std::size_t i = 0; i < n; ++i) {
    txt << points[3 * i] << ' ' << points[3 * i + 1] << ' ' << points[3 * i + 2] << '\n';
    ply << points[3 * i] << ' ' << points[3 * i + 1] << ' ' << points[3 * i + 2] << '\n';
  }
  writeTextFileAtomically(basePath + ".txt", txt.str());
  writeTextFileAtomically(basePath + ".ply", ply.str());
}

std::vector<double> unitKernelDisposition(int kernelPoints, const std::string& cacheDir) {
  const std::string txt = kernelCacheBase(cacheDir, kernelPoints) + ".txt";
  if (std::filesystem::exists(txt)) return readKernelDisposition(txt, kernelPoints);
  return optimiseKernelDisposition(kernelPoints, kKernelDispositionSeed);
}

std::vector<float> placeKernelPoints(const std::vector<double>& unit, double radius, Rng& rng,
                                     double jitter) {
  // Random orthonormal frame: Gram–Schmidt (via cross products) of two Gaussian vectors, which is
  // a uniformly distributed rotation.
  auto normalise = [](Vec3 v) {
    const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return Vec3{v[0] / n, v[1] / n, v[2] / n};
  };
  auto cross = [](const Vec3& a, const Vec3& b) {
    return Vec3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  Vec3 u, v, w;
  do {
    u = {standardNormal(rng), standardNormal(rng), standardNormal(rng)};
    v = {standardNormal(rng), standardNormal(rng), standardNormal(rng)};
    w = cross(u, v);
  } while (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] < 1e-12);
  u = normalise(u);
  w = normalise(w);
  v = cross(w, u);
  const std::size_t n = unit.size() / 3;
  std::vector<float> out(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &unit[3 * i];
    // Row vector times R whose rows are u, v, w.
    for (int a = 0; a < 3; ++a) {
      const double rotated = p[0] * u[a] + p[1] * v[a] + p[2] * w[a];
      out[3 * i + a] = float(radius * rotated + jitter * radius * standardNormal(rng));
    }
  }
  return out;
}

}  // namespace dc3dcd
