// readPly: the header is validated first (io/ply_header.h); the body is then streamed — binary
// records in blocks of a few MiB, text one line at a time — straight into the cloud's channels, so
// a file of 10^8 points needs no copy of itself in memory.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <set>

#include "common/error.h"
#include "common/log.h"
#include "io/ply.h"
#include "io/ply_header.h"
#include "io/reader_support.h"
#include "io/text_scan.h"

namespace dc3dcd {

namespace {

using ply::Element;
using ply::Header;
using ply::Property;
using ply::Storage;

constexpr std::size_t kBlockBytes = std::size_t(4) << 20;

template <class T>
T load(const std::byte* p, bool swap) {
  T v;
  if (!swap) {
    std::memcpy(&v, p, sizeof(T));
  } else {
    std::byte b[sizeof(T)];
    for (std::size_t k = 0; k < sizeof(T); ++k) b[k] = p[sizeof(T) - 1 - k];
    std::memcpy(&v, b, sizeof(T));
  }
  return v;
}

double loadAsDouble(ScalarType t, const std::byte* p, bool swap) {
  return visitScalarType(t, [&](auto zero) { return double(load<decltype(zero)>(p, swap)); });
}

template <class T>
void loadColumn(const std::byte* src, std::size_t stride, std::size_t n, bool swap, double* out) {
  for (std::size_t i = 0; i < n; ++i) out[3 * i] = double(load<T>(src + i * stride, swap));
}

// Decodes one coordinate of n records into out[0], out[3], ... (types switched outside the loop).
void loadAxis(ScalarType t, const std::byte* src, std::size_t stride, std::size_t n, bool swap,
              double* out) {
  visitScalarType(t, [&](auto zero) { loadColumn<decltype(zero)>(src, stride, n, swap, out); });
}

// Where the scalar properties of the point element go: x, y, z into positions, every other one
// into an attribute channel of the property's own type, named by readers::standardFieldName
// where it stands for a standard field.
class PointSink {
 public:
  PointSink(PointCloud& cloud, const Header& h, const std::string& path)
      : cloud_(cloud), path_(path), element_(h.points().name),
        tracker_(isFloat32(h)) {
    const Element& e = h.points();
    cloud_.resize(std::size_t(e.count));
    std::set<std::string> used{"x", "y", "z"};
    std::size_t offset = 0;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      if (p.isList) {
        logWarning(path + ": list property '" + p.name + "' of element '" + e.name + "' skipped");
        continue;
      }
      Column c{offset, p.type, -1, nullptr};
      for (int d = 0; d < 3; ++d)
        if (h.axis[d] == int(k)) c.axis = d;
      if (c.axis < 0) cloud_.addAttribute(readers::plainAttribute(channelName(p.name, used), p.type));
      columns_.push_back(c);
      offset += scalarSize(p.type);
    }
    packedBytes_ = offset;
    // addAttribute may reallocate the channel vector: take the pointers once all exist.
    std::size_t a = 0;
    for (auto& c : columns_)
      if (c.axis < 0) c.channel = &cloud_.attributes()[a++];
  }

  // Bytes of one record with the lists left out (the layout store() expects).
  std::size_t packedBytes() const { return packedBytes_; }
  // Number of scalar properties (x, y, z included), in file order.
  std::size_t columnCount() const { return columns_.size(); }

  // Decodes n packed records into points first .. first + n - 1.
  void store(const std::byte* records, std::size_t n, std::size_t first, bool swap) {
    xyz_.resize(3 * n);
    for (const Column& c : columns_) {
      if (c.axis >= 0) {
        loadAxis(c.type, records + c.offset, packedBytes_, n, swap, xyz_.data() + c.axis);
      } else {
        const std::size_t s = scalarSize(c.type);
        std::byte* dst = c.channel->bytes() + first * s;
        for (std::size_t i = 0; i < n; ++i) {
          std::byte* d = dst + i * s;
          std::memcpy(d, records + i * packedBytes_ + c.offset, s);
          if (swap) std::reverse(d, d + s);
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) setPosition(first + i, xyz_.data() + 3 * i);
  }

  // Stores the absolute x, y, z of point `index` as an offset (text records call it directly).
  void setPosition(std::size_t index, const double* p) {
    for (int d = 0; d < 3; ++d)
      if (!std::isfinite(p[d]))
        throwFileError(path_, "record " + std::to_string(index) + " of element '" + element_ +
                                  "' has a non-finite " + "xyz"[d] + " coordinate (" +
                                  std::to_string(p[d]) + ")");
    const Eigen::Vector3d v(p[0], p[1], p[2]);
    const Eigen::Vector3d& o = tracker_.origin(v);
    tracker_.extend(v);
    float* out = cloud_.positions() + 3 * index;
    for (int d = 0; d < 3; ++d) out[d] = float(v[d] - o[d]);
  }
  AttributeChannel* channelOfColumn(std::size_t k) const { return columns_[k].channel; }
  int axisOfColumn(std::size_t k) const { return columns_[k].axis; }

  void finish() { tracker_.finish(cloud_); }

 private:
  struct Column {
    std::size_t offset;
    ScalarType type;
    int axis;                   // 0..2 for x, y, z; -1 for an attribute
    AttributeChannel* channel;  // attributes only
  };

  // float32 coordinates (or narrow integers) are exact as float offsets from zero.
  static bool isFloat32(const Header& h) {
    for (int d = 0; d < 3; ++d) {
      const ScalarType t = h.points().properties[std::size_t(h.axis[d])].type;
      if (t != ScalarType::Float32 && scalarSize(t) > 2) return false;
    }
    return true;
  }

  // The standard name when the property stands for one that is still free, else the file's name
  // (made unique).
  static std::string channelName(const std::string& fileName, std::set<std::string>& used) {
    std::string name = readers::standardFieldName(fileName);
    if (name.empty() || used.count(name)) name = fileName;
    for (int k = 2; used.count(name); ++k) name = fileName + "_" + std::to_string(k);
    used.insert(name);
    return name;
  }

  PointCloud& cloud_;
  std::string path_, element_;
  readers::OriginTracker tracker_;
  std::vector<Column> columns_;
  std::size_t packedBytes_ = 0;
  std::vector<double> xyz_;
};

// A binary body read through one block buffer: take() hands out contiguous bytes, skip() jumps.
class ByteStream {
 public:
  ByteStream(const std::string& path, std::uint64_t start, std::uint64_t fileSize)
      // No bigger than the body: a zeroed 4 MiB block per small file was most of its reading time.
      : path_(path), pos_(start), fileSize_(fileSize),
        buffer_(std::size_t(std::clamp<std::uint64_t>(fileSize > start ? fileSize - start : 0, 1, kBlockBytes))) {
    file_ = std::fopen(path.c_str(), "rb");
    if (!file_) throwFileError(path, std::string("cannot open: ") + std::strerror(errno));
    seek(start);
  }
  ~ByteStream() { std::fclose(file_); }
  ByteStream(const ByteStream&) = delete;
  ByteStream& operator=(const ByteStream&) = delete;

  std::uint64_t position() const { return pos_; }
  std::uint64_t remaining() const { return fileSize_ - pos_; }

  // n contiguous bytes, or nullptr when the file ends first.
  const std::byte* take(std::size_t n) {
    if (end_ - begin_ < n) {
      if (n > buffer_.size()) buffer_.resize(n);  // a record wider than a block
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
      while (end_ < n) {
        const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
        if (got == 0) break;
        end_ += got;
      }
      if (end_ < n) return nullptr;
    }
    const std::byte* p = buffer_.data() + begin_;
    begin_ += n;
    pos_ += n;
    return p;
  }

  // False when the file ends first.
  bool skip(std::uint64_t n) {
    if (n > remaining()) return false;
    if (n <= end_ - begin_) {
      begin_ += std::size_t(n);
      pos_ += n;
    } else {
      seek(pos_ + n);
    }
    return true;
  }

 private:
  void seek(std::uint64_t at) {
    if (std::fseek(file_, long(at), SEEK_SET) != 0)
      throwFileError(path_, "cannot seek to byte " + std::to_string(at));
    pos_ = at;
    begin_ = end_ = 0;
  }
  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t pos_, fileSize_;
  std::vector<std::byte> buffer_;
  std::size_t begin_ = 0, end_ = 0;
};

class BinaryBodyReader {
 public:
  BinaryBodyReader(const std::string& path, const Header& h, Progress& progress)
      : path_(path), h_(h), progress_(progress),
        swap_((h.storage == Storage::BinaryBigEndian) != ply::hostIsBigEndian()),
        in_(path, h.bodyOffset, h.fileSize) {}

  void read(PointSink& sink) {
    for (int i = 0; i < h_.pointElement; ++i) skipElement(h_.elements[std::size_t(i)]);
    const Element& e = h_.points();
    if (e.hasLists()) readVariable(e, sink);
    else readFixed(e, sink);
    sink.finish();
    for (std::size_t i = std::size_t(h_.pointElement) + 1; i < h_.elements.size(); ++i)
      skipElement(h_.elements[i]);
    if (in_.remaining() > 0)
      logWarning(path_ + ": " + std::to_string(in_.remaining()) +
                 " bytes after the last PLY element ignored");
  }

 private:
  [[noreturn]] void truncated(const Element& e, std::uint64_t record) const {
    throwFileError(path_, "truncated binary body: element '" + e.name + "' ends at record " +
                              std::to_string(record) + " of " + std::to_string(e.count) +
                              " (byte " + std::to_string(in_.position()) + " of " +
                              std::to_string(h_.fileSize) + ")");
  }

  void report(std::uint64_t done, std::uint64_t total) {
    progress_.checkCancel();
    progress_.report(total ? double(done) / double(total) : 1.0, "reading " + path_);
  }

  void readFixed(const Element& e, PointSink& sink) {
    const std::size_t bytes = e.minRecordBytes();
    if (bytes == 0) return;
    if (e.count > in_.remaining() / bytes)
      throwFileError(path_, "truncated binary body: expected " + readers::product(e.count, bytes) +
                                " bytes for " + std::to_string(e.count) + " records of element '" +
                                e.name + "', found " + std::to_string(in_.remaining()));
    const std::size_t chunk = std::max<std::size_t>(1, kBlockBytes / bytes);
    for (std::uint64_t first = 0; first < e.count; first += chunk) {
      const std::size_t n = std::size_t(std::min<std::uint64_t>(chunk, e.count - first));
      const std::byte* p = in_.take(n * bytes);
      if (!p) truncated(e, first);
      sink.store(p, n, std::size_t(first), swap_);
      report(first + n, e.count);
    }
  }

  // Records with lists: the scalars of each record are packed, lists skipped, then stored by chunk.
  void readVariable(const Element& e, PointSink& sink) {
    const std::size_t packed = sink.packedBytes();
    const std::size_t chunk = std::max<std::size_t>(1, (std::size_t(1) << 20) / std::max<std::size_t>(packed, 1));
    std::vector<std::byte> records(chunk * packed);
    std::uint64_t first = 0;
    std::size_t n = 0;
    for (std::uint64_t r = 0; r < e.count; ++r) {
      std::byte* out = records.data() + n * packed;
      for (const Property& p : e.properties) {
        if (p.isList) {
          skipList(e, p, r);
          continue;
        }
        const std::size_t s = scalarSize(p.type);
        const std::byte* v = in_.take(s);
        if (!v) truncated(e, r);
        std::memcpy(out, v, s);
        out += s;
      }
      if (++n == chunk || r + 1 == e.count) {
        sink.store(records.data(), n, std::size_t(first), swap_);
        first += n;
        n = 0;
        report(first, e.count);
      }
    }
  }

  void skipList(const Element& e, const Property& p, std::uint64_t record) {
    const std::byte* c = in_.take(scalarSize(p.countType));
    if (!c) truncated(e, record);
    const double count = loadAsDouble(p.countType, c, swap_);
    if (count < 0)
      throwFileError(path_, "record " + std::to_string(record) + " of element '" + e.name +
                                "': list '" + p.name + "' has a negative length (" +
                                std::to_string(std::int64_t(count)) + ") at byte " +
                                std::to_string(in_.position()));
    if (!in_.skip(std::uint64_t(count) * scalarSize(p.type))) truncated(e, record);
  }

  void skipElement(const Element& e) {
    if (!e.hasLists()) {
      const std::uint64_t bytes = e.minRecordBytes();
      if (bytes > 0 && (e.count > in_.remaining() / bytes || !in_.skip(e.count * bytes)))
        throwFileError(path_, "truncated binary body: expected " + readers::product(e.count, bytes) +
                                  " bytes for " + std::to_string(e.count) +
                                  " records of element '" + e.name + "', found " +
                                  std::to_string(in_.remaining()));
      return;
    }
    for (std::uint64_t r = 0; r < e.count; ++r) {
      for (const Property& p : e.properties) {
        if (p.isList) skipList(e, p, r);
        else if (!in_.skip(scalarSize(p.type))) truncated(e, r);
      }
      if ((r & 0xFFFFF) == 0) progress_.checkCancel();
    }
  }

  const std::string& path_;
  const Header& h_;
  Progress& progress_;
  bool swap_;
  ByteStream in_;
};

class AsciiBodyReader {
 public:
  AsciiBodyReader(const std::string& path, const Header& h, Progress& progress)
      : path_(path), h_(h), progress_(progress), lines_(path, h.bodyOffset, h.headerLines + 1) {}

  void read(PointSink& sink) {
    std::string_view line;
    for (int i = 0; i < h_.pointElement; ++i) {
      const Element& e = h_.elements[std::size_t(i)];
      for (std::uint64_t r = 0; r < e.count; ++r) nextRecord(e, r, line);
    }
    const Element& e = h_.points();
    for (std::uint64_t r = 0; r < e.count; ++r) {
      nextRecord(e, r, line);
      readRecord(e, std::size_t(r), line, sink);
      if ((r & 0xFFFF) == 0xFFFF) report();
    }
    sink.finish();
    if (std::size_t(h_.pointElement) + 1 == h_.elements.size())
      while (lines_.next(line))
        if (!textio::isBlank(line))
          throwFileError(path_, "line " + std::to_string(lines_.lineNumber()) + ": more records than the " +
                                    std::to_string(e.count) + " the header declares for element '" +
                                    e.name + "'");
  }

 private:
  void report() {
    progress_.checkCancel();
    progress_.report(double(lines_.position()) / double(std::max<std::uint64_t>(1, h_.fileSize)),
                     "reading " + path_);
  }

  // The next non-blank line, which must exist.
  void nextRecord(const Element& e, std::uint64_t r, std::string_view& line) {
    do {
      if (!lines_.next(line))
        throwFileError(path_, "the file ends after " + std::to_string(r) + " of the " +
                                  std::to_string(e.count) + " records of element '" + e.name +
                                  "' (line " + std::to_string(lines_.lineNumber()) + ")");
    } while (textio::isBlank(line));
  }

  [[noreturn]] void fail(std::size_t value, const std::string& what) const {
    throwFileError(path_, "line " + std::to_string(lines_.lineNumber()) + ", value " +
                              std::to_string(value + 1) + ": " + what);
  }

  void readRecord(const Element& e, std::size_t index, std::string_view line, PointSink& sink) {
    textio::splitFields(line, ' ', fields_);
    std::size_t t = 0, column = 0;
    double xyz[3] = {0, 0, 0};
    for (const Property& p : e.properties) {
      if (t >= fields_.size()) break;
      if (p.isList) {
        std::int64_t n = 0;
        if (!textio::parseInteger(fields_[t], n) || n < 0)
          fail(t, "expected the length of list '" + p.name + "', found '" +
                      textio::quoteForMessage(fields_[t]) + "'");
        t += 1 + std::size_t(n);
        continue;
      }
      double v;
      if (!textio::parseDouble(fields_[t], v))
        fail(t, "expected a number for property '" + p.name + "', found '" +
                    textio::quoteForMessage(fields_[t]) + "'");
      const int axis = sink.axisOfColumn(column);
      if (axis >= 0 && !std::isfinite(v))
        fail(t, std::string("the ") + "xyz"[axis] + " coordinate is not finite ('" +
                    textio::quoteForMessage(fields_[t]) + "')");
      if (axis >= 0) xyz[axis] = v;
      else store(*sink.channelOfColumn(column), index, v, t, p);
      ++t;
      ++column;
    }
    if (t != fields_.size() || column != sink.columnCount())
      throwFileError(path_, "line " + std::to_string(lines_.lineNumber()) + ": expected " +
                                std::to_string(std::max(t, e.properties.size())) + " values for record " +
                                std::to_string(index) + " of element '" + e.name + "', found " +
                                std::to_string(fields_.size()));
    sink.setPosition(index, xyz);
  }

  // Integer properties must hold integers of their range: no silent rounding or clamping.
  void store(AttributeChannel& c, std::size_t index, double v, std::size_t t, const Property& p) const {
    if (!isFloatingPoint(p.type) && !readers::fitsExactly(p.type, v))
      fail(t, "property '" + p.name + "' is " + ply::typeName(p.type) + ", found '" +
                  textio::quoteForMessage(fields_[t]) + "'");
    c.setRaw(index, v);
  }

  const std::string& path_;
  const Header& h_;
  Progress& progress_;
  textio::LineReader lines_;
  std::vector<std::string_view> fields_;
};

}  // namespace

PointCloud readPly(const std::string& path, Progress& progress) {
  const Header h = ply::readHeader(path);
  for (const std::string& w : h.warnings) logWarning(path + ": " + w);
  PointCloud cloud;
  PointSink sink(cloud, h, path);
  if (h.storage == Storage::Ascii) AsciiBodyReader(path, h, progress).read(sink);
  else BinaryBodyReader(path, h, progress).read(sink);
  cloud.header().format = "PLY";
  cloud.header().plyElement = h.points().name;
  cloud.header().plyStorage = ply::storageName(h.storage);
  progress.report(1.0, "read " + path);
  return cloud;
}

}  // namespace dc3dcd
