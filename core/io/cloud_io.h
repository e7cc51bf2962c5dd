// Reading and writing point clouds, whatever the format. The format is sniffed from the file's
// first bytes (LAS "LASF", PLY "ply\n"), the extension only deciding between text formats and
// naming the output format. Every reader validates every header field against the file size and
// throws dc3dcd::Error with one line: "<path>: <problem> (field, byte offset, expected vs found)".
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cloud/point_cloud.h"
#include "common/progress.h"
#include "io/file_kind.h"

namespace dc3dcd {

// From the content first, then the extension (file_kind.h). Throws Error if the file cannot be
// opened.
FileFormat sniffFormat(const std::string& path);

// Reads the whole cloud. Positions are rebased on an origin near the data (LAS: the header's
// offset or min corner rounded to the metre), header() keeps what the file said.
PointCloud readCloud(const std::string& path, Progress& progress = noProgress());

struct WriteOptions {
  std::optional<FileFormat> format;   // default: from the extension
  // LAS: chosen from content when unset (1.2 with PF 0-3, or 1.4 with PF 6-8 when a class is
  // >= 32, NIR is present, or the overlap flag / scanner channel is used — as CloudCompare does).
  std::optional<int> lasMinorVersion;
  std::optional<int> lasPointFormat;
  std::optional<std::array<double, 3>> lasScale;   // default: the source header's, else 0.001
  // PLY
  bool plyBinary = true;                 // binary_little_endian; false: ascii
  std::string plyElement;                // default: the source's, else "vertex"
  // XYZ: column separator and whether to write a header line of attribute names.
  char xyzSeparator = ' ';
  bool xyzHeader = true;
};

// Writes atomically (temporary file + rename). Throws Error naming the file on failure.
void writeCloud(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {},
                Progress& progress = noProgress());

// What `dc3dcd info` shows; read from the header alone where the format has one (LAS), otherwise
// from the whole file.
struct AttributeSummary {
  std::string name;
  std::string type;  // scalarTypeName
  bool extra = false;
  std::string description;
};
struct CloudInfo {
  std::string path;
  FileFormat format = FileFormat::Unknown;
  std::string version;       // LAS "1.4", PLY storage "binary_little_endian"
  int pointFormat = -1;      // LAS point data record format
  int pointRecordLength = 0;
  std::uint64_t pointCount = 0;
  Box3d bounds;
  std::array<double, 3> scale{0, 0, 0}, offset{0, 0, 0};
  bool hasScaleOffset = false;
  std::vector<AttributeSummary> attributes;
  std::string crs;
  std::string generatingSoftware, systemIdentifier;
  std::string plyElement;
  std::vector<std::string> vlrs;  // "userId:recordId description"
  std::vector<std::string> warnings;
};
CloudInfo inspectCloud(const std::string& path);
// The number of points, from the header where the format has one (LAS, LAZ, PLY), otherwise
// from the whole file.
std::uint64_t pointCountOf(const std::string& path);
std::string toText(const CloudInfo& info);
std::string toJson(const CloudInfo& info);  // one JSON object

}  // namespace dc3dcd
