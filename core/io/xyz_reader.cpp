// readXyz: the layout (separator, header, columns) is decided from the first lines, then the file
// is streamed line by line into the cloud — never held whole in memory.
//
// Layout rules:
// - blank lines and comment lines ("//", "#") are skipped anywhere;
// - the first other line is a header when one of its fields is not a number; a comment line just
//   before the first row with as many non-numeric fields as the row has columns is a header too
//   (CloudCompare writes "//X,Y,Z,R,G,B");
// - a first line holding a single integer followed by rows of 3+ columns is a point count (PTS);
// - the separator is ';' if the first row has one, else ',' if it has one, else spaces/tabs;
//   commas and blanks may mix, in a row and from row to row (one layout, not an error);
// - x y z are the columns the header names x, y, z (any case), else the first three columns;
// - other columns keep their header name, mapped to the dc3dcd::attr name where it stands for a
//   standard field (readers::standardFieldName); without a header they are "scalar_<column>",
//   columns numbered from 1 as in error messages;
// - a standard integer field (classification, intensity, return_number, ...) gets its LAS integer
//   type while every value is an integer of that range, else float32; gps_time is float64 (needs
//   microseconds at 1e9 s); all other columns are float32.
#include <cmath>
#include <cstring>
#include <set>

#include "common/error.h"
#include "common/log.h"
#include "io/reader_support.h"
#include "io/text_scan.h"
#include "io/xyz.h"

namespace dc3dcd {

namespace {

struct Column {
  std::string name;
  std::size_t channel = 0;  // index in cloud.attributes()
  bool integer = false;     // still stored in an integer type
};

class XyzReader {
 public:
  XyzReader(const std::string& path, Progress& progress)
      : path_(path), progress_(progress), lines_(path), tracker_(false) {}

  PointCloud read() {
    if (lines_.fileSize() == 0) throwFileError(path_, "empty file");
    std::string firstRow = readLayout();
    std::size_t capacity = estimateCount(firstRow.size());
    cloud_.resize(capacity);
    std::size_t n = 0;
    storeRow(firstRow, n++, firstRowLine_);
    std::string_view line;
    while (lines_.next(line)) {
      if (textio::isBlank(line) || textio::isComment(line)) continue;
      if (n == capacity) {
        capacity = capacity + capacity / 2 + 1024;
        cloud_.resize(capacity);
      }
      storeRow(line, n++, lines_.lineNumber());
      if ((n & 0xFFFF) == 0) {
        progress_.checkCancel();
        progress_.report(double(lines_.position()) / double(lines_.fileSize()), "reading " + path_);
      }
    }
    cloud_.resize(n);
    tracker_.finish(cloud_);
    cloud_.header().format = "XYZ";
    progress_.report(1.0, "read " + path_);
    return std::move(cloud_);
  }

 private:
  [[noreturn]] void fail(std::uint64_t line, std::size_t column, const std::string& what) const {
    throwFileError(path_, "line " + std::to_string(line) + ", column " + std::to_string(column + 1) +
                              ": " + what);
  }

  bool nextContentLine(std::string& out) {
    std::string_view line;
    while (lines_.next(line)) {
      if (textio::isBlank(line)) continue;
      if (textio::isComment(line)) {
        lastComment_ = std::string(line);
        lastCommentLine_ = lines_.lineNumber();
        continue;
      }
      out = std::string(line);
      return true;
    }
    return false;
  }

  bool allNonNumeric(const std::vector<std::string_view>& f) const {
    for (auto t : f)
      if (t.empty() || textio::isNumber(t)) return false;
    return true;
  }

  // Reads up to the first data row; sets the separator and the columns. Returns the first row.
  std::string readLayout() {
    std::string first, row;
    if (!nextContentLine(first)) throwFileError(path_, "no points (only blank or comment lines)");
    std::uint64_t firstLine = lines_.lineNumber();
    std::vector<std::string> header;
    std::vector<std::string_view> f;
    textio::splitFields(first, textio::detectSeparator(first), f);
    bool headerLine = false;
    for (auto t : f)
      if (!textio::isNumber(t)) headerLine = true;
    std::int64_t count;
    if (headerLine) {
      header.assign(f.begin(), f.end());
      if (!nextContentLine(row)) throwFileError(path_, "no points after the header line");
      firstRowLine_ = lines_.lineNumber();
    } else if (f.size() == 1 && textio::parseInteger(f[0], count)) {
      if (!nextContentLine(row))
        throwFileError(path_, "line " + std::to_string(firstLine) + ": expected at least 3 columns (x y z), found 1");
      firstRowLine_ = lines_.lineNumber();  // PTS: the first line was the point count
    } else {
      row = first;
      firstRowLine_ = firstLine;
    }
    separator_ = textio::detectSeparator(row);
    textio::splitFields(row, separator_, f);
    const std::size_t n = f.size();
    if (n < 3)
      throwFileError(path_, "line " + std::to_string(firstRowLine_) +
                                ": expected at least 3 columns (x y z), found " + std::to_string(n));
    if (headerLine) {
      textio::splitFields(first, separator_, f);
      if (f.size() != n) textio::splitFields(first, textio::detectSeparator(first), f);
      if (f.size() != n)
        throwFileError(path_, "line " + std::to_string(firstLine) + ": the header names " +
                                  std::to_string(f.size()) + " columns but line " +
                                  std::to_string(firstRowLine_) + " has " + std::to_string(n));
      header.assign(f.begin(), f.end());
    } else if (!lastComment_.empty() && lastCommentLine_ + 1 == firstRowLine_) {
      std::string_view c = lastComment_;
      while (!c.empty() && (c.front() == '/' || c.front() == '#' || c.front() == ' ')) c.remove_prefix(1);
      textio::splitFields(c, separator_, f);
      if (f.size() == n && allNonNumeric(f)) header.assign(f.begin(), f.end());
    }
    setColumns(header, n);
    return row;
  }

  void setColumns(const std::vector<std::string>& header, std::size_t n) {
    columns_ = n;
    for (int d = 0; d < 3; ++d) axis_[d] = d;
    if (!header.empty()) {
      int found[3] = {-1, -1, -1};
      for (std::size_t k = 0; k < n; ++k) {
        const int a = readers::coordinateAxis(header[k]);
        if (a >= 0 && found[a] < 0) found[a] = int(k);
      }
      if (found[0] >= 0 && found[1] >= 0 && found[2] >= 0)
        for (int d = 0; d < 3; ++d) axis_[d] = found[d];
    }
    std::set<std::string> used{"x", "y", "z"};
    role_.assign(n, -1);
    for (int d = 0; d < 3; ++d) role_[std::size_t(axis_[d])] = -2 - d;
    for (std::size_t k = 0; k < n; ++k) {
      if (role_[k] != -1) continue;
      std::string name = header.empty() ? "" : readers::standardFieldName(header[k]);
      const std::string given = header.empty() || header[k].empty() ? "scalar_" + std::to_string(k + 1) : header[k];
      if (name.empty() || used.count(name)) name = given;
      for (int j = 2; used.count(name); ++j) name = given + "_" + std::to_string(j);
      used.insert(name);
      Column c;
      c.name = name;
      c.channel = cloud_.attributes().size();
      const auto integerType = readers::integerFieldType(name);
      c.integer = integerType.has_value();
      const ScalarType t = integerType ? *integerType
                           : name == attr::GpsTime ? ScalarType::Float64 : ScalarType::Float32;
      cloud_.addAttribute(readers::plainAttribute(name, t));
      role_[k] = int(extra_.size());
      extra_.push_back(c);
    }
  }

  // Rows of about the first one's length: reserving for them avoids most regrowth.
  std::size_t estimateCount(std::size_t firstRowBytes) const {
    const std::uint64_t left = lines_.fileSize() - std::min(lines_.fileSize(), lines_.position());
    return std::size_t(double(left) / double(firstRowBytes + 1) * 1.02) + 16;
  }

  void storeRow(std::string_view line, std::size_t i, std::uint64_t lineNo) {
    textio::splitRow(line, separator_, fields_);
    if (fields_.size() != columns_)
      throwFileError(path_, "line " + std::to_string(lineNo) + ": expected " + std::to_string(columns_) +
                                " columns, found " + std::to_string(fields_.size()));
    double xyz[3];
    for (std::size_t k = 0; k < columns_; ++k) {
      const std::string_view t = fields_[k];
      const int role = role_[k];
      if (role >= 0 && extra_[std::size_t(role)].integer) {
        storeInteger(extra_[std::size_t(role)], t, i, lineNo, k);
        continue;
      }
      double v;
      if (!textio::parseDouble(t, v))
        fail(lineNo, k, "expected a number, found '" + textio::quoteForMessage(t) + "'");
      if (role < 0) {
        if (!std::isfinite(v))
          fail(lineNo, k, std::string("the ") + "xyz"[-2 - role] + " coordinate is not finite ('" +
                              textio::quoteForMessage(t) + "')");
        xyz[-2 - role] = v;
      } else {
        AttributeChannel& c = cloud_.attributes()[extra_[std::size_t(role)].channel];
        if (c.type() == ScalarType::Float32) c.data<float>()[i] = float(v);
        else c.setRaw(i, v);
      }
    }
    const Eigen::Vector3d p(xyz[0], xyz[1], xyz[2]);
    const Eigen::Vector3d& o = tracker_.origin(p);
    tracker_.extend(p);
    float* out = cloud_.positions() + 3 * i;
    for (int d = 0; d < 3; ++d) out[d] = float(p[d] - o[d]);
  }

  void storeInteger(Column& col, std::string_view t, std::size_t i, std::uint64_t lineNo, std::size_t k) {
    AttributeChannel& c = cloud_.attributes()[col.channel];
    std::int64_t iv;
    if (textio::parseInteger(t, iv) && readers::fitsExactly(c.type(), double(iv))) {
      c.setRaw(i, double(iv));
      return;
    }
    double v;
    if (!textio::parseDouble(t, v))
      fail(lineNo, k, "expected a number, found '" + textio::quoteForMessage(t) + "'");
    // Not an integer of the field's LAS type: the column becomes float32, values so far kept.
    logInfo(path_ + ": line " + std::to_string(lineNo) + ": column '" + col.name + "' holds '" +
            textio::quoteForMessage(t) + "', read as float32 instead of " + scalarTypeName(c.type()));
    AttributeChannel f(readers::plainAttribute(c.name(), ScalarType::Float32), c.size());
    for (std::size_t j = 0; j < i; ++j) f.data<float>()[j] = float(c.raw(j));
    f.data<float>()[i] = float(v);
    c = std::move(f);
    col.integer = false;
  }

  std::string path_;
  Progress& progress_;
  textio::LineReader lines_;
  readers::OriginTracker tracker_;
  PointCloud cloud_;
  char separator_ = ' ';
  std::size_t columns_ = 0;
  int axis_[3] = {0, 1, 2};
  std::vector<int> role_;  // per column: -2, -3, -4 for x, y, z; else index in extra_
  std::vector<Column> extra_;
  std::vector<std::string_view> fields_;
  std::string lastComment_;
  std::uint64_t lastCommentLine_ = 0, firstRowLine_ = 0;
};

}  // namespace

PointCloud readXyz(const std::string& path, Progress& progress) { return XyzReader(path, progress).read(); }

}  // namespace dc3dcd
