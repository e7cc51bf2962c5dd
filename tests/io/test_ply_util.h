// Helpers shared by the PLY, XYZ and cloud_io tests: the shared/data/io manifest, whole-file
// bytes, and comparing two clouds point by point and channel by channel.
#pragma once

#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"
#include "io_manifest.h"
#include "testing.h"

namespace plytest {

using Row = iotest::ManifestRow;
using iotest::ioDir;
inline std::string tmp(const std::string& name) { return dc3dcd::test::tempDir() + "/" + name; }

inline std::vector<Row> manifest(const std::string& format) { return iotest::manifest(format); }

// The property names the manifest notes list for an element: "elements: vertex 4 {x,y,z,red}".
inline std::vector<std::string> notedProperties(const std::string& notes, const std::string& element) {
  const std::string key = "elements: " + element + " ";
  const std::size_t at = notes.find(key);
  std::vector<std::string> out;
  if (at == std::string::npos) return out;
  const std::size_t open = notes.find('{', at), close = notes.find('}', at);
  if (open == std::string::npos || close == std::string::npos) return out;
  std::stringstream s(notes.substr(open + 1, close - open - 1));
  std::string p;
  while (std::getline(s, p, ',')) out.push_back(p);
  return out;
}

inline std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// Largest |difference| of the absolute positions (infinity when the sizes differ).
inline double maxPositionDifference(const dc3dcd::PointCloud& a, const dc3dcd::PointCloud& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, (a.position(i) - b.position(i)).cwiseAbs().maxCoeff());
  return m;
}

// Same channel names in the same order, and the same values (types too when `sameTypes`).
inline bool sameAttributes(const dc3dcd::PointCloud& a, const dc3dcd::PointCloud& b, bool sameTypes,
                           std::string* why = nullptr) {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (a.attributes().size() != b.attributes().size())
    return fail("channel counts " + std::to_string(a.attributes().size()) + " vs " +
                std::to_string(b.attributes().size()));
  for (std::size_t k = 0; k < a.attributes().size(); ++k) {
    const auto& ca = a.attributes()[k];
    const auto& cb = b.attributes()[k];
    if (ca.name() != cb.name()) return fail("channel " + ca.name() + " vs " + cb.name());
    if (sameTypes && ca.type() != cb.type()) return fail("type of " + ca.name());
    if (ca.size() != cb.size()) return fail("size of " + ca.name());
    for (std::size_t i = 0; i < ca.size(); ++i) {
      const double va = ca.value(i), vb = cb.value(i);
      if (!(va == vb) && !(std::isnan(va) && std::isnan(vb)))
        return fail(ca.name() + "[" + std::to_string(i) + "] " + std::to_string(va) + " vs " + std::to_string(vb));
    }
  }
  return true;
}

}  // namespace plytest
