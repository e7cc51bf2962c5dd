// Format sniffing and dispatch to the LAS, PLY and XYZ readers and writers, and `info`
// (inspectCloud, toText, toJson).
#include "io/cloud_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "io/crs.h"
#include "io/las.h"
#include "io/ply.h"
#include "io/ply_header.h"
#include "io/text_format.h"
#include "io/text_scan.h"
#include "io/xyz.h"

namespace dc3dcd {

namespace {

std::string firstBytes(const std::string& path, std::size_t n) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throwFileError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string s(n, '\0');
  s.resize(std::fread(s.data(), 1, n, f));
  std::fclose(f);
  return s;
}

bool looksLikeText(std::string_view s) {
  std::size_t odd = 0;
  for (unsigned char c : s) {
    if (c == 0) return false;
    if (c < 32 && c != '\n' && c != '\r' && c != '\t') ++odd;
  }
  return odd * 100 <= s.size();
}

// Text whose rows (after an optional header line and comments) are mostly 3+ numbers.
bool looksLikeTextCloud(std::string_view s, bool wholeFile) {
  if (!looksLikeText(s)) return false;
  if (!wholeFile) s = s.substr(0, s.rfind('\n') == std::string_view::npos ? 0 : s.rfind('\n'));
  std::vector<std::string_view> f;
  int content = 0, numericRows = 0;
  std::size_t begin = 0;
  while (begin < s.size() && content < 50) {
    std::size_t end = s.find('\n', begin);
    if (end == std::string_view::npos) end = s.size();
    std::string_view line = s.substr(begin, end - begin);
    begin = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (textio::isBlank(line) || textio::isComment(line)) continue;
    ++content;
    textio::splitFields(line, textio::detectSeparator(line), f);
    bool numeric = f.size() >= 3;
    for (auto t : f) numeric = numeric && textio::isNumber(t);
    numericRows += numeric;
  }
  // The first content line may be a header or a PTS point count.
  return numericRows > 0 && numericRows * 2 >= content - 1;
}

AttributeSummary summaryOf(const AttributeChannel& a, std::string description = {}) {
  AttributeSummary s;
  s.name = a.name();
  s.type = scalarTypeName(a.type());
  s.extra = !isStandardLasField(a.name());
  s.description = description.empty() ? a.info().description : description;
  return s;
}

// Bounds as the text writers would spell them (no float32 noise such as 634500.0000153).
Box3d displayBounds(const PointCloud& cloud) {
  Box3d b = cloud.bounds();
  if (b.empty()) return b;
  const textfmt::CoordinateFormat f(cloud, false);
  for (int d = 0; d < 3; ++d) {
    b.min[d] = f.asWritten(b.min[d], d);
    b.max[d] = f.asWritten(b.max[d], d);
  }
  return b;
}

CloudInfo inspectPly(const std::string& path) {
  const ply::Header h = ply::readHeader(path);
  const PointCloud cloud = readPly(path);
  CloudInfo info;
  info.path = path;
  info.format = FileFormat::Ply;
  info.version = ply::storageName(h.storage);
  info.plyElement = h.points().name;
  info.pointCount = h.points().count;
  info.warnings = h.warnings;
  if (h.storage != ply::Storage::Ascii && !h.points().hasLists())
    info.pointRecordLength = int(h.points().minRecordBytes());
  info.bounds = displayBounds(cloud);
  // The channels come in the order of the element's scalar properties other than x, y, z.
  std::size_t k = 0;
  for (std::size_t p = 0; p < h.points().properties.size(); ++p) {
    const ply::Property& prop = h.points().properties[p];
    if (prop.isList) {
      info.warnings.push_back("list property '" + prop.name + "' of element '" + h.points().name + "' ignored");
      continue;
    }
    if (int(p) == h.axis[0] || int(p) == h.axis[1] || int(p) == h.axis[2]) continue;
    const AttributeChannel& a = cloud.attributes()[k++];
    info.attributes.push_back(summaryOf(a, a.name() != prop.name ? "PLY property '" + prop.name + "'" : ""));
  }
  for (const auto& e : h.elements)
    if (&e != &h.points())
      info.warnings.push_back("element '" + e.name + "' (" + std::to_string(e.count) + " records) ignored");
  return info;
}

CloudInfo inspectXyz(const std::string& path) {
  const PointCloud cloud = readXyz(path);
  CloudInfo info;
  info.path = path;
  info.format = FileFormat::Xyz;
  info.pointCount = cloud.size();
  info.bounds = displayBounds(cloud);
  for (const auto& a : cloud.attributes()) info.attributes.push_back(summaryOf(a));
  return info;
}

std::string fixed3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::string shortest(double v) {
  std::string s;
  textfmt::appendNumber(s, v);
  return s;
}

std::string line(const std::string& label, const std::string& value) {
  std::string s = label;
  s.resize(std::max<std::size_t>(s.size() + 1, 21), ' ');
  return s + value + "\n";
}

}  // namespace

FileFormat sniffFormat(const std::string& path) {
  constexpr std::size_t kProbe = 64 << 10;
  const std::string head = firstBytes(path, kProbe);
  const FileFormat byExtension = formatFromExtension(path);
  if (head.compare(0, 4, "LASF") == 0) {
    // LASzip marks compression in the two high bits of the point data format byte.
    const bool compressed = head.size() > 104 && (static_cast<unsigned char>(head[104]) & 0xC0) != 0;
    return compressed || byExtension == FileFormat::Laz ? FileFormat::Laz : FileFormat::Las;
  }
  if (head.compare(0, 4, "ply\n") == 0 || head.compare(0, 5, "ply\r\n") == 0 || head.compare(0, 4, "ply ") == 0)
    return FileFormat::Ply;
  if (looksLikeTextCloud(head, head.size() < kProbe)) return FileFormat::Xyz;
  // Nothing recognisable: the extension decides, except that binary bytes are no text cloud.
  if (byExtension == FileFormat::Xyz && !head.empty() && !looksLikeText(head)) return FileFormat::Unknown;
  return byExtension;
}

PointCloud readCloud(const std::string& path, Progress& progress) {
  if (textio::fileSizeOf(path) == 0) throwFileError(path, "empty file");
  switch (sniffFormat(path)) {
    case FileFormat::Las:
    case FileFormat::Laz: return readLas(path, progress);
    case FileFormat::Ply: return readPly(path, progress);
    case FileFormat::Xyz: return readXyz(path, progress);
    case FileFormat::Unknown: break;
  }
  throwFileError(path, "not a LAS, PLY or text point cloud (first bytes '" +
                           textio::quoteForMessage(firstBytes(path, 16), 16) + "')");
}

void writeCloud(const PointCloud& cloud, const std::string& path, const WriteOptions& options,
                Progress& progress) {
  const FileFormat format = options.format.value_or(formatFromExtension(path));
  switch (format) {
    case FileFormat::Las: return writeLas(cloud, path, options, progress);
    case FileFormat::Ply: return writePly(cloud, path, options, progress);
    case FileFormat::Xyz: return writeXyz(cloud, path, options, progress);
    case FileFormat::Laz: return writeLas(cloud, path, options, progress);
    case FileFormat::Unknown: break;
  }
  const std::string ext = lowerExtension(path);
  throw UsageError(path + ": cannot tell the output format from " +
                   (ext.empty() ? std::string("a name without extension") : "the extension '" + ext + "'") +
                   " (supported: " + kSupportedExtensions + ")");
}

CloudInfo inspectCloud(const std::string& path) {
  if (textio::fileSizeOf(path) == 0) throwFileError(path, "empty file");
  switch (sniffFormat(path)) {
    case FileFormat::Las:
    case FileFormat::Laz: return inspectLas(path);
    case FileFormat::Ply: return inspectPly(path);
    case FileFormat::Xyz: return inspectXyz(path);
    case FileFormat::Unknown: break;
  }
  throwFileError(path, "not a LAS, PLY or text point cloud");
}

std::uint64_t pointCountOf(const std::string& path) {
  if (textio::fileSizeOf(path) == 0) throwFileError(path, "empty file");
  switch (sniffFormat(path)) {
    case FileFormat::Las:
    case FileFormat::Laz: return inspectLas(path).pointCount;
    case FileFormat::Ply: return ply::readHeader(path).points().count;
    case FileFormat::Xyz: return readXyz(path).size();
    case FileFormat::Unknown: break;
  }
  throwFileError(path, "not a LAS, PLY or text point cloud");
}

std::string toText(const CloudInfo& info) {
  std::string s;
  s += line("File", info.path);
  s += line("Format", std::string(formatName(info.format)) + (info.version.empty() ? "" : " " + info.version));
  if (info.pointFormat >= 0)
    s += line("Point format", std::to_string(info.pointFormat) + " (" +
                                  std::to_string(info.pointRecordLength) + " bytes per record)");
  else if (info.pointRecordLength > 0)
    s += line("Record length", std::to_string(info.pointRecordLength) + " bytes");
  if (!info.plyElement.empty()) s += line("PLY element", info.plyElement);
  s += line("Points", std::to_string(info.pointCount));
  if (info.bounds.empty()) {
    s += line("Bounds", "(empty)");
  } else {
    const char* axes[3] = {"Bounds X", "       Y", "       Z"};
    for (int d = 0; d < 3; ++d)
      s += line(axes[d], fixed3(info.bounds.min[d]) + " .. " + fixed3(info.bounds.max[d]));
  }
  if (info.hasScaleOffset) {
    s += line("Scale", shortest(info.scale[0]) + " " + shortest(info.scale[1]) + " " + shortest(info.scale[2]));
    s += line("Offset", shortest(info.offset[0]) + " " + shortest(info.offset[1]) + " " + shortest(info.offset[2]));
  }
  if (info.format == FileFormat::Las || info.format == FileFormat::Laz || !info.crs.empty())
    s += line("CRS", info.crs.empty() ? "(none given)" : crsDisplayName(info.crs));  // --json: the whole WKT
  if (!info.generatingSoftware.empty()) s += line("Generating software", info.generatingSoftware);
  if (!info.systemIdentifier.empty()) s += line("System identifier", info.systemIdentifier);
  if (!info.vlrs.empty()) {
    s += "VLRs (" + std::to_string(info.vlrs.size()) + ")\n";
    for (const auto& v : info.vlrs) s += "  " + v + "\n";
  }
  s += "Attributes (" + std::to_string(info.attributes.size()) + ")\n";
  if (!info.attributes.empty()) {
    std::size_t w = 4;
    for (const auto& a : info.attributes) w = std::max(w, a.name.size());
    auto row = [&](const std::string& name, const std::string& type, const std::string& extra,
                   const std::string& description) {
      std::string r = "  " + name;
      r.resize(w + 4, ' ');
      std::string t = type;
      t.resize(9, ' ');
      std::string e = extra;
      e.resize(7, ' ');
      r += t + e + description;
      while (!r.empty() && r.back() == ' ') r.pop_back();
      return r + "\n";
    };
    s += row("name", "type", "extra", "description");
    for (const auto& a : info.attributes) s += row(a.name, a.type, a.extra ? "yes" : "no", a.description);
  }
  if (!info.warnings.empty()) {
    s += "Warnings (" + std::to_string(info.warnings.size()) + ")\n";
    for (const auto& w : info.warnings) s += "  " + w + "\n";
  }
  return s;
}

std::string toJson(const CloudInfo& info) {
  using nlohmann::ordered_json;
  ordered_json j;
  j["path"] = info.path;
  j["format"] = formatName(info.format);
  j["version"] = info.version;
  j["point_format"] = info.pointFormat >= 0 ? ordered_json(info.pointFormat) : ordered_json();
  j["point_record_length"] = info.pointRecordLength;
  j["point_count"] = info.pointCount;
  if (info.bounds.empty()) {
    j["bounds"] = nullptr;
  } else {
    const auto& b = info.bounds;
    j["bounds"] = {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
  }
  j["scale"] = info.hasScaleOffset ? ordered_json(info.scale) : ordered_json();
  j["offset"] = info.hasScaleOffset ? ordered_json(info.offset) : ordered_json();
  j["crs"] = info.crs;
  j["generating_software"] = info.generatingSoftware;
  j["system_identifier"] = info.systemIdentifier;
  j["ply_element"] = info.plyElement;
  j["vlrs"] = info.vlrs;
  ordered_json attrs = ordered_json::array();
  for (const auto& a : info.attributes)
    attrs.push_back({{"name", a.name}, {"type", a.type}, {"extra", a.extra}, {"description", a.description}});
  j["attributes"] = attrs;
  j["warnings"] = info.warnings;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace dc3dcd
