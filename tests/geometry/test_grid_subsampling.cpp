// Grid subsampling against a brute-force reference: rounded keys on absolute coordinates,
// barycentres, mean of real attributes, majority of labels (ties → smallest), voxel map.
#include <array>
#include <cmath>
#include <map>

#include "common/rng.h"
#include "geometry/grid_subsampling.h"
#include "testing.h"

using namespace dc3dcd;

namespace {
using Key = std::array<std::int64_t, 3>;

PointCloud randomLabelledCloud(Rng& rng, std::size_t n) {
  PointCloud c;
  c.setOrigin({500000.0, 4000000.0, 20.0});
  float* f = nullptr;
  std::int32_t* label = nullptr;
  std::uint16_t* intensity = nullptr;
  c.resize(n);
  f = c.add<float>("f3", "linearity");
  label = c.add<std::int32_t>(attr::ChangeLabel);
  intensity = c.add<std::uint16_t>(attr::Intensity);
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) c.positions()[3 * i + d] = float(12 * uniform01(rng) - 6);
    f[i] = float(uniform01(rng));
    label[i] = std::int32_t(uniformIndex(rng, 4));  // few labels: many ties in small voxels
    intensity[i] = std::uint16_t(uniformIndex(rng, 1000));
  }
  return c;
}
}  // namespace

TEST_CASE("gridSubsample equals brute force") {
  Rng rng(21);
  const PointCloud c = randomLabelledCloud(rng, 4000);
  for (double voxel : {0.7, 2.0, 5.0}) {
    const GridSubsampling g = gridSubsample(c, voxel);
    // Brute force: std::map orders keys lexicographically, as the implementation does.
    std::map<Key, std::vector<std::size_t>> voxels;
    for (std::size_t i = 0; i < c.size(); ++i) {
      Key k;
      for (int d = 0; d < 3; ++d) k[d] = std::llround((c.origin()[d] + double(c.positions()[3 * i + d])) / voxel);
      voxels[k].push_back(i);
    }
    REQUIRE(g.cloud.size() == voxels.size());
    CHECK(g.cloud.origin() == c.origin());
    const float* f = c.attribute("f3").data<float>();
    const std::int32_t* label = c.attribute(attr::ChangeLabel).data<std::int32_t>();
    const std::uint16_t* intensity = c.attribute(attr::Intensity).data<std::uint16_t>();
    std::size_t v = 0;
    for (const auto& [key, members] : voxels) {
      double s[3] = {0, 0, 0}, sf = 0, si = 0;
      std::map<std::int32_t, int> votes;
      for (std::size_t i : members) {
        for (int d = 0; d < 3; ++d) s[d] += c.positions()[3 * i + d];
        sf += f[i];
        si += intensity[i];
        ++votes[label[i]];
        CHECK_EQ(g.voxelOf[i], std::uint32_t(v));
      }
      const double m = double(members.size());
      for (int d = 0; d < 3; ++d) CHECK_NEAR(g.cloud.positions()[3 * v + d], s[d] / m, 1e-5);
      CHECK_NEAR(g.cloud.attribute("f3").data<float>()[v], sf / m, 1e-6);
      CHECK_NEAR(g.cloud.attribute(attr::Intensity).data<std::uint16_t>()[v], std::round(si / m), 0.5 + 1e-9);
      int best = -1, bestCount = 0;
      for (const auto& [l, n] : votes)  // ascending labels: strict > keeps the smallest on ties
        if (n > bestCount) best = l, bestCount = n;
      CHECK_EQ(g.cloud.attribute(attr::ChangeLabel).data<std::int32_t>()[v], best);
      ++v;
    }
    CHECK_EQ(g.cloud.attribute("f3").info().description, std::string("linearity"));
  }
}

TEST_CASE("keys round (voxels centred on multiples of d) on absolute coordinates") {
  PointCloud c;
  c.setOrigin({100.0, 0, 0});
  c.appendPoint({100.49, 0, 0});  // round(100.49) = 100
  c.appendPoint({99.51, 0, 0});   // round(99.51) = 100: same voxel, although floor differs
  c.appendPoint({100.51, 0, 0});  // 101
  const GridSubsampling g = gridSubsample(c, 1.0);
  REQUIRE(g.cloud.size() == 2);
  CHECK_EQ(g.voxelOf[0], 0u);
  CHECK_EQ(g.voxelOf[1], 0u);
  CHECK_EQ(g.voxelOf[2], 1u);
  CHECK_NEAR(g.cloud.position(0).x(), 100.0, 1e-5);
}

TEST_CASE("positions-only subsampling and voxelMajority agree with gridSubsample") {
  Rng rng(22);
  const PointCloud c = randomLabelledCloud(rng, 2000);
  const GridSubsampling g = gridSubsample(c, 1.5);
  std::vector<std::uint32_t> voxelOf;
  const std::vector<float> xyz = gridSubsamplePositions(c.positions(), c.size(), 1.5, c.origin(), &voxelOf);
  CHECK(voxelOf == g.voxelOf);
  CHECK(xyz == g.cloud.positionVector());
  const std::vector<std::int32_t> maj =
      voxelMajority(voxelOf, g.cloud.size(), c.attribute(attr::ChangeLabel).data<std::int32_t>());
  const std::int32_t* ref = g.cloud.attribute(attr::ChangeLabel).data<std::int32_t>();
  for (std::size_t v = 0; v < maj.size(); ++v) CHECK_EQ(maj[v], ref[v]);
  CHECK_THROWS_WITH(gridSubsample(c, 0.0), "voxel size");
  CHECK_THROWS_WITH(voxelMajority({5}, 2, ref), "out of range");
}

TEST_CASE("points alone, then channels one at a time from the voxel map, equal gridSubsample bit for bit") {
  Rng rng(23);
  const PointCloud c = randomLabelledCloud(rng, 3000);
  for (double voxel : {0.7, 2.0}) {
    const GridSubsampling g = gridSubsample(c, voxel);
    const GridSubsampling p = gridSubsamplePoints(c, voxel);
    CHECK(p.voxelOf == g.voxelOf);
    CHECK(p.cloud.positionVector() == g.cloud.positionVector());
    CHECK(p.cloud.attributes().empty());
    const std::vector<std::string> names = {attr::Intensity, "absent", "f3", attr::ChangeLabel};
    std::vector<std::size_t> seen;
    reduceChannelsOverVoxels(c, p.voxelOf, p.cloud.size(), names, [&](std::size_t k, const AttributeChannel* a) {
      seen.push_back(k);
      if (names[k] == "absent") {
        CHECK(a == nullptr);
        return;
      }
      REQUIRE(a != nullptr);
      const AttributeChannel& ref = g.cloud.attribute(names[k]);
      REQUIRE(a->size() == ref.size());
      CHECK(a->type() == ref.type());
      std::size_t differ = 0;
      for (std::size_t v = 0; v < ref.size(); ++v) differ += a->raw(v) != ref.raw(v);
      CHECK_EQ(differ, std::size_t(0));
    });
    CHECK((seen == std::vector<std::size_t>{0, 1, 2, 3}));
  }
  CHECK_THROWS_WITH(reduceChannelsOverVoxels(c, {0, 1}, 2, {"f3"}, {}), "another cloud");
}

TEST_CASE("real-valued vs categorical attributes") {
  CHECK(isRealValuedAttribute({"f0", ScalarType::Float32}));
  CHECK(isRealValuedAttribute({attr::Intensity, ScalarType::UInt16}));
  CHECK(!isRealValuedAttribute({attr::Classification, ScalarType::UInt8}));
  CHECK(!isRealValuedAttribute({attr::ChangeLabel, ScalarType::Int32}));
}
