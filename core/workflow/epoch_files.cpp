#include "workflow/epoch_files.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "io/cloud_io.h"
#include "io/crs.h"

namespace dc3dcd {

EpochPair loadEpochPair(const std::string& path1, const std::string& path2, Progress& progress,
                        bool reprojectEpoch2) {
  SubProgress p1(progress, 0.0, 0.5), p2(progress, 0.5, 1.0);
  PointCloud e1 = readCloud(path1, p1);
  e1.checkFinite(path1);
  PointCloud e2 = readCloud(path2, p2);
  e2.checkFinite(path2);
  reconcileEpochCrs(e1, e2, path1, path2, reprojectEpoch2);
  return EpochPair(std::move(e1), std::move(e2), path1, path2);
}

namespace {

std::vector<std::int32_t> readTextColumn(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, "cannot open");
  std::vector<std::int32_t> values;
  std::string line;
  for (std::size_t lineNo = 1; std::getline(in, line); ++lineNo) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    std::int32_t v = 0;
    const char* b = line.data() + first;
    const char* e = line.data() + last + 1;
    auto [ptr, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || ptr != e)
      throwFileError(path, "line " + std::to_string(lineNo) + ": expected one integer, found '" +
                               line.substr(first, last - first + 1) + "'");
    values.push_back(v);
  }
  return values;
}

}  // namespace

std::vector<std::int32_t> integerValues(const PointCloud& cloud, const std::string& name) {
  const AttributeChannel& a = cloud.attribute(name);
  std::vector<std::int32_t> values(cloud.size());
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::int32_t(a.value(i));
  return values;
}

std::vector<std::int32_t> readPerPointValues(const std::string& path, const std::string& attribute) {
  const FileFormat format = sniffFormat(path);
  if (format == FileFormat::Xyz) {
    // A single integer column is a label file; anything with more columns is a cloud.
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
    }
    std::istringstream tokens(line);
    std::string a, b;
    tokens >> a >> b;
    if (b.empty()) return readTextColumn(path);
  }
  const PointCloud cloud = readCloud(path);
  std::vector<std::string> candidates;
  if (!attribute.empty()) candidates = {attribute};
  else candidates = {"label_ch", "cluster_id", "change_class", "classification"};
  for (const auto& name : candidates) {
    if (cloud.has(name)) return integerValues(cloud, name);
  }
  throwFileError(path, "no per-point attribute '" + candidates.front() + "'" +
                           (attribute.empty() ? " (nor cluster_id, change_class, classification)" : ""));
}

namespace {
template <class T>
void writeColumn(const std::string& path, const std::vector<T>& values) {
  AtomicFile file(path);
  std::string buffer;
  buffer.reserve(values.size() * 8);
  char tmp[32];
  for (T v : values) {
    auto [ptr, ec] = std::to_chars(tmp, tmp + sizeof tmp, v);
    buffer.append(tmp, ptr);
    buffer.push_back('\n');
  }
  file.stream().write(buffer.data(), std::streamsize(buffer.size()));
  file.commit();
}
}  // namespace

void writePerPointValues(const std::string& path, const std::vector<std::int32_t>& values) {
  writeColumn(path, values);
}

void writePerPointValues(const std::string& path, const std::vector<float>& values) {
  writeColumn(path, values);
}

void writeEpochResult(const PointCloud& epoch2WithResult, const std::vector<std::int32_t>& column,
                      const ResultOutputs& outputs, Progress& progress) {
  if (!outputs.cloudPath.empty()) writeCloud(epoch2WithResult, outputs.cloudPath, {}, progress);
  if (!outputs.textPath.empty()) writePerPointValues(outputs.textPath, column);
}

std::string outputPath(const std::string& dir, const std::string& name) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throwFileError(dir, "cannot create the output folder: " + ec.message());
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace dc3dcd
