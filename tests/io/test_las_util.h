// Helpers shared by the LAS tests: the shared/data/io manifest, whole-file bytes, patching header
// fields, and comparing two clouds channel by channel.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "cloud/point_cloud.h"
#include "io_manifest.h"
#include "testing.h"

namespace lastest {

// The corruption tests run under a 2 GiB address-space cap, so a reader that believes a lying
// count and allocates for it gets std::bad_alloc and fails (ASan reserves far more: no cap there).
struct AddressSpaceCap {
  AddressSpaceCap() {
#if !defined(__SANITIZE_ADDRESS__)
    rlimit r{};
    getrlimit(RLIMIT_AS, &r);
    const rlim_t cap = rlim_t(2) << 30;
    if (r.rlim_cur == RLIM_INFINITY || r.rlim_cur > cap) {
      r.rlim_cur = cap;
      setrlimit(RLIMIT_AS, &r);
    }
#endif
  }
};

using Row = iotest::ManifestRow;
using iotest::ioDir;

inline std::vector<Row> lasManifest() { return iotest::manifest("LAS"); }

inline std::vector<std::uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

inline void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

template <class T>
T get(const std::vector<std::uint8_t>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}
template <class T>
void put(std::vector<std::uint8_t>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}

// Bounds decoded straight from the record bytes (an independent check of the reader).
inline dc3dcd::Box3d recordBounds(const std::string& path) {
  const auto b = readBytes(path);
  const std::uint32_t offset = get<std::uint32_t>(b, 96);
  const std::uint16_t length = get<std::uint16_t>(b, 105);
  const std::uint64_t n = b[25] >= 4 ? get<std::uint64_t>(b, 247) : get<std::uint32_t>(b, 107);
  dc3dcd::Box3d box;
  for (std::uint64_t i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    for (int d = 0; d < 3; ++d)
      p[d] = double(get<std::int32_t>(b, offset + i * length + 4 * d)) * get<double>(b, 131 + 8 * d) +
             get<double>(b, 155 + 8 * d);
    box.extend(p);
  }
  return box;
}

// Absolute bounds of the points in double precision.
inline dc3dcd::Box3d pointBounds(const dc3dcd::PointCloud& c) {
  dc3dcd::Box3d box;
  for (std::size_t i = 0; i < c.size(); ++i) box.extend(c.position(i));
  return box;
}

// The coarser of half a LAS step and the float32 resolution of offsets from the origin.
inline double positionTolerance(const dc3dcd::PointCloud& c, double scale) {
  const dc3dcd::Box3d b = pointBounds(c);
  double reach = 1;
  if (!b.empty())
    reach = std::max((b.max - c.origin()).cwiseAbs().maxCoeff(), (b.min - c.origin()).cwiseAbs().maxCoeff());
  return std::max(std::fabs(scale) / 2, reach * 1.2e-7) + 1e-9;
}

// Same attribute names, types, infos and raw bytes; positions within `tol`.
// With `sameChannelSet` false, `b` may have more channels (standard ones a reader adds).
inline void checkSameCloud(const dc3dcd::PointCloud& a, const dc3dcd::PointCloud& b, double tol,
                           const std::string& what, bool sameChannelSet = true) {
  CHECK_EQ(a.size(), b.size());
  if (a.size() != b.size()) return;
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, (a.position(i) - b.position(i)).cwiseAbs().maxCoeff());
  if (!(worst <= tol))
    dc3dcd::test::recordFailure(__FILE__, __LINE__, what + ": positions differ by " +
                                                        std::to_string(worst) + " > " + std::to_string(tol));
  if (sameChannelSet) CHECK_EQ(a.attributes().size(), b.attributes().size());
  for (const auto& ca : a.attributes()) {
    const dc3dcd::AttributeChannel* cb = b.find(ca.name());
    if (!cb) {
      dc3dcd::test::recordFailure(__FILE__, __LINE__, what + ": attribute " + ca.name() + " lost");
      continue;
    }
    CHECK_EQ(int(ca.type()), int(cb->type()));
    CHECK_EQ(ca.info().scale, cb->info().scale);
    CHECK_EQ(ca.info().offset, cb->info().offset);
    CHECK_EQ(ca.info().noData.has_value(), cb->info().noData.has_value());
    if (ca.info().noData && cb->info().noData) CHECK_EQ(*ca.info().noData, *cb->info().noData);
    if (ca.type() == cb->type() && ca.size() > 0 &&  // memcmp of an empty cloud's null: UB
        std::memcmp(ca.bytes(), cb->bytes(), ca.size() * dc3dcd::scalarSize(ca.type())) != 0)
      dc3dcd::test::recordFailure(__FILE__, __LINE__, what + ": values of " + ca.name() + " differ");
  }
}

}  // namespace lastest
