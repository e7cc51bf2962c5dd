// Local PCA against an SVD of the centred points, including flat and nearly degenerate
// neighbourhoods (where the closed-form solver falls back to the iterative one).
#include <Eigen/SVD>
#include <cmath>

#include "common/rng.h"
#include "geometry/local_shape.h"
#include "testing.h"

using namespace dc3dcd;

TEST_CASE("eigenvalues and normal equal an SVD, from well-shaped to flat neighbourhoods") {
  Rng rng(61);
  for (int t = 0; t < 3000; ++t) {
    // Anisotropic Gaussian blobs at large offsets; every third one nearly flat, every fifth
    // one with two nearly equal small axes.
    const double sx = std::exp(standardNormal(rng)), sy = t % 5 == 0 ? 0.01 : std::exp(standardNormal(rng));
    const double sz = t % 3 == 0 ? 1e-5 : t % 5 == 0 ? 0.0100001 : std::exp(standardNormal(rng));
    std::vector<float> pts;
    const int n = 9 + t % 4;
    for (int i = 0; i < n; ++i)
      pts.insert(pts.end(), {float(1200 + sx * standardNormal(rng)), float(-300 + sy * standardNormal(rng)),
                             float(40 + sz * standardNormal(rng))});
    std::vector<std::uint32_t> idx(n);
    for (int i = 0; i < n; ++i) idx[i] = std::uint32_t(i);
    const LocalShape s = analyseNeighbourhood(pts.data(), idx.data(), n);
    const LocalShape e = analyseNeighbourhood(pts.data(), idx.data(), n, false);
    Eigen::MatrixXd m(n, 3);
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) m(i, a) = pts[3 * i + a];
    m.rowwise() -= m.colwise().mean();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeFullV);
    const Eigen::Vector3d l = svd.singularValues().cwiseProduct(svd.singularValues()) / double(n - 1);
    REQUIRE(s.valid && e.valid);
    CHECK_EQ(s.count, std::size_t(n));
    for (int k = 0; k < 3; ++k) {
      // Relative to λ1 everywhere, and relative to λ3 itself for the smallest one.
      CHECK_NEAR(s.eigenvalues[k], l[k], 1e-9 * l[0]);
      CHECK_NEAR(e.eigenvalues[k], s.eigenvalues[k], 1e-12 * l[0]);
    }
    CHECK_NEAR(s.eigenvalues[2], l[2], 1e-4 * l[2] + 1e-12 * l[0]);
    if (l[1] - l[2] > 1e-3 * l[0]) CHECK_NEAR(std::fabs(s.normal.dot(svd.matrixV().col(2))), 1.0, 1e-6);
    CHECK_NEAR(s.normal.norm(), 1.0, 1e-9);
  }
}

TEST_CASE("fewer than 3 points, coincident points and padding") {
  const std::vector<float> pts = {1, 2, 3, 1, 2, 3, 1, 2, 3, 5, 5, 5};
  const std::uint32_t two[] = {0, 3};
  CHECK(!analyseNeighbourhood(pts.data(), two, 2).valid);
  const std::uint32_t same[] = {0, 1, 2};
  const LocalShape s = analyseNeighbourhood(pts.data(), same, 3);
  CHECK(!s.valid);
  CHECK_EQ(s.normal.z(), 1.0);
  CHECK_EQ(s.eigenvalues[0], 0.0);
  const std::uint32_t padded[] = {0, 0xffffffffu, 3, 1};
  const LocalShape p = analyseNeighbourhood(pts.data(), padded, 4);
  CHECK_EQ(p.count, std::size_t(3));
  CHECK_NEAR(p.centroid.x(), 7.0 / 3.0, 1e-9);
}
