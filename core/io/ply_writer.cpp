// writePly: one element (options.plyElement, else the source's, else "vertex") with x y z and one
// property per attribute channel, binary little endian or ASCII, written in blocks through an
// AtomicFile.
//
// Choices:
// - x y z are float when every absolute coordinate is exactly a float32 (float32 sources,
//   simulated data near zero: no loss and the usual mesh-tool type), double otherwise (UTM
//   coordinates need it: float32 has a 0.5 m step at 4.8e6 m).
// - Each attribute keeps its own type (uint8 -> uchar, uint16 -> ushort, ...). Colour is NOT
//   rescaled: LAS colour is 16-bit and stays ushort, PLY's usual uchar colour stays uchar —
//   rescaling would be a silent, lossy guess about the range.
// - A channel with a scale/offset (LAS extra bytes) is written as its physical value in double (PLY
//   has no place for a scale); 64-bit integers as double (PLY has no 64-bit type; exact below 2^53).
#include <algorithm>
#include <cstring>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "io/ply.h"
#include "io/ply_header.h"
#include "io/text_format.h"

namespace dc3dcd {

namespace {

struct OutColumn {
  std::string name;
  ScalarType type;  // in the file
  const AttributeChannel* channel;
  bool copyRaw;     // the file type is the channel's type: bytes are copied
};

std::vector<OutColumn> columnsOf(const PointCloud& cloud) {
  std::vector<OutColumn> out;
  std::set<std::string> used{"x", "y", "z"};
  for (const auto& a : cloud.attributes()) {
    std::string name = textfmt::tokenName(a.name());
    for (int k = 2; used.count(name); ++k) name = textfmt::tokenName(a.name()) + "_" + std::to_string(k);
    used.insert(name);
    const bool wide = a.type() == ScalarType::UInt64 || a.type() == ScalarType::Int64;
    const bool raw = textfmt::isUnscaled(a) && !wide;
    out.push_back({name, raw ? a.type() : ScalarType::Float64, &a, raw});
  }
  return out;
}

std::string headerText(const PointCloud& cloud, const std::string& element, bool binary,
                       ScalarType coordType, const std::vector<OutColumn>& columns) {
  std::string h = "ply\nformat ";
  h += binary ? "binary_little_endian" : "ascii";
  h += " 1.0\ncomment written by dc3dcd\n";
  h += "element " + element + " " + std::to_string(cloud.size()) + "\n";
  for (const char* axis : {"x", "y", "z"})
    h += std::string("property ") + ply::typeName(coordType) + " " + axis + "\n";
  for (const auto& c : columns) h += std::string("property ") + ply::typeName(c.type) + " " + c.name + "\n";
  h += "end_header\n";
  return h;
}

template <class T>
void put(std::byte* dst, T v, bool swap) {
  std::memcpy(dst, &v, sizeof(T));
  if (swap) std::reverse(dst, dst + sizeof(T));
}

void writeBinaryBody(const PointCloud& cloud, ScalarType coordType,
                     const std::vector<OutColumn>& columns, std::ostream& out, Progress& progress,
                     const std::string& path) {
  const bool swap = ply::hostIsBigEndian();
  const std::size_t cs = scalarSize(coordType);
  std::size_t stride = 3 * cs;
  for (const auto& c : columns) stride += scalarSize(c.type);
  const std::size_t chunk = std::max<std::size_t>(1, (std::size_t(4) << 20) / stride);
  std::vector<std::byte> buffer(chunk * stride);
  const Eigen::Vector3d& o = cloud.origin();
  for (std::size_t first = 0; first < cloud.size(); first += chunk) {
    const std::size_t n = std::min(chunk, cloud.size() - first);
    for (std::size_t i = 0; i < n; ++i) {
      const float* p = cloud.positions() + 3 * (first + i);
      std::byte* rec = buffer.data() + i * stride;
      for (int d = 0; d < 3; ++d) {
        const double a = o[d] + double(p[d]);
        if (coordType == ScalarType::Float32) put(rec + d * cs, float(a), swap);
        else put(rec + d * cs, a, swap);
      }
    }
    std::size_t offset = 3 * cs;
    for (const auto& c : columns) {
      const std::size_t s = scalarSize(c.type);
      for (std::size_t i = 0; i < n; ++i) {
        std::byte* dst = buffer.data() + i * stride + offset;
        if (c.copyRaw) {
          std::memcpy(dst, c.channel->bytes() + (first + i) * s, s);
          if (swap) std::reverse(dst, dst + s);
        } else {
          put(dst, c.channel->value(first + i), swap);
        }
      }
      offset += s;
    }
    out.write(reinterpret_cast<const char*>(buffer.data()), std::streamsize(n * stride));
    if (!out) throwFileError(path, "write failed (disk full?)");
    progress.checkCancel();
    progress.report(double(first + n) / double(cloud.size()), "writing " + path);
  }
}

void writeAsciiBody(const PointCloud& cloud, const std::vector<OutColumn>& columns,
                    std::ostream& out, Progress& progress, const std::string& path) {
  const textfmt::CoordinateFormat coords(cloud, /*shortestDoubles=*/true);
  const Eigen::Vector3d& o = cloud.origin();
  std::string text;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.positions() + 3 * i;
    for (int d = 0; d < 3; ++d) {
      if (d) text += ' ';
      coords.append(text, o[d] + double(p[d]), d);
    }
    for (const auto& c : columns) {
      text += ' ';
      textfmt::appendValue(text, *c.channel, i);
    }
    text += '\n';
    if (text.size() > (std::size_t(1) << 20) || i + 1 == cloud.size()) {
      out.write(text.data(), std::streamsize(text.size()));
      if (!out) throwFileError(path, "write failed (disk full?)");
      text.clear();
      progress.checkCancel();
      progress.report(double(i + 1) / double(cloud.size()), "writing " + path);
    }
  }
}

}  // namespace

void writePly(const PointCloud& cloud, const std::string& path, const WriteOptions& options,
              Progress& progress) {
  const std::string element = !options.plyElement.empty()        ? options.plyElement
                              : !cloud.header().plyElement.empty() ? cloud.header().plyElement
                                                                   : std::string("vertex");
  if (element.find_first_of(" \t\r\n") != std::string::npos)
    throw UsageError(path + ": PLY element name '" + element + "' contains white space");
  const ScalarType coordType =
      textfmt::CoordinateFormat(cloud, true).exactFloat32() ? ScalarType::Float32 : ScalarType::Float64;
  const std::vector<OutColumn> columns = columnsOf(cloud);
  AtomicFile file(path);
  std::ostream& out = file.stream();
  const std::string header = headerText(cloud, element, options.plyBinary, coordType, columns);
  out.write(header.data(), std::streamsize(header.size()));
  if (options.plyBinary) writeBinaryBody(cloud, coordType, columns, out, progress, path);
  else writeAsciiBody(cloud, columns, out, progress, path);
  file.commit();
  progress.report(1.0, "wrote " + path);
}

}  // namespace dc3dcd
