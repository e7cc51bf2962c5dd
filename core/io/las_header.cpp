// LAS public header, VLR, EVLR and extra-bytes VLR parsing and validation; inspectLas.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "common/error.h"
#include "io/las.h"
#include "io/las_format.h"

namespace dc3dcd::las {

int minHeaderSize(int minor) { return minor >= 4 ? 375 : minor == 3 ? 235 : 227; }

bool isKnownPointFormat(int pf) { return pf >= 0 && pf <= 10; }

FormatLayout layoutOf(int pf) {
  FormatLayout l;
  // Legacy formats: GPS time at 20, RGB after it; extended formats: GPS time at 22, RGB at 30,
  // NIR at 36. Waveform packets (29 bytes) come last and are skipped.
  switch (pf) {
    case 0: l.size = 20; break;
    case 1: l.size = 28; l.gps = true; break;
    case 2: l.size = 26; l.rgb = true; break;
    case 3: l.size = 34; l.gps = l.rgb = true; break;
    case 4: l.size = 57; l.gps = l.waveform = true; break;
    case 5: l.size = 63; l.gps = l.rgb = l.waveform = true; break;
    case 6: l.size = 30; l.extended = l.gps = true; break;
    case 7: l.size = 36; l.extended = l.gps = l.rgb = true; break;
    case 8: l.size = 38; l.extended = l.gps = l.rgb = l.nir = true; break;
    case 9: l.size = 59; l.extended = l.gps = l.waveform = true; break;
    case 10: l.size = 67; l.extended = l.gps = l.rgb = l.nir = l.waveform = true; break;
    default: break;
  }
  if (l.extended) {
    l.gpsAt = 22;
    l.rgbAt = 30;
    l.nirAt = 36;
  } else {
    l.gpsAt = 20;
    l.rgbAt = l.gps ? 28 : 20;
  }
  return l;
}

std::string loadText(const std::uint8_t* p, std::size_t size) {
  std::size_t n = 0;
  while (n < size && p[n] != 0) ++n;
  return std::string(reinterpret_cast<const char*>(p), n);
}

void storeText(std::uint8_t* p, std::size_t size, const std::string& s) {
  std::memset(p, 0, size);
  std::memcpy(p, s.data(), std::min(size, s.size()));
}

std::string formatDouble(double v) {
  char buf[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

void throwFieldError(const std::string& path, const std::string& problem, const std::string& field,
                     std::uint64_t offset, const std::string& expected, const std::string& found) {
  throwFileError(path, problem + " (field '" + field + "' at byte " + std::to_string(offset) +
                           ": expected " + expected + ", found " + found + ")");
}

ScalarType scalarTypeOfEbType(int t) {
  static const ScalarType types[] = {ScalarType::UInt8,  ScalarType::Int8,   ScalarType::UInt16,
                                     ScalarType::Int16,  ScalarType::UInt32, ScalarType::Int32,
                                     ScalarType::UInt64, ScalarType::Int64,  ScalarType::Float32,
                                     ScalarType::Float64};
  return types[(t - 1) % 10];
}

int ebTypeOf(ScalarType t) {
  switch (t) {
    case ScalarType::UInt8: return 1;
    case ScalarType::Int8: return 2;
    case ScalarType::UInt16: return 3;
    case ScalarType::Int16: return 4;
    case ScalarType::UInt32: return 5;
    case ScalarType::Int32: return 6;
    case ScalarType::UInt64: return 7;
    case ScalarType::Int64: return 8;
    case ScalarType::Float32: return 9;
    case ScalarType::Float64: return 10;
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
InputFile::InputFile(const std::string& path) : path_(path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throwFileError(path, "is a directory, not a file");
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throwFileError(path, std::string("cannot open: ") + std::strerror(errno));
  // Point data is read in multi-megabyte blocks: stdio's own buffer would only add a copy.
  std::setvbuf(f_, nullptr, _IONBF, 0);
  if (fseeko(f_, 0, SEEK_END) != 0) throwFileError(path, "cannot seek (not a regular file?)");
  size_ = std::uint64_t(ftello(f_));
  fseeko(f_, 0, SEEK_SET);
}

InputFile::~InputFile() {
  if (f_) std::fclose(f_);
}

void InputFile::readAt(std::uint64_t offset, void* out, std::size_t n) {
  if (fseeko(f_, off_t(offset), SEEK_SET) != 0)
    throwFileError(path_, "cannot seek to byte " + std::to_string(offset));
  readNext(out, n);
}

void InputFile::readNext(void* out, std::size_t n) {
  if (n == 0) return;
  if (std::fread(out, 1, n, f_) != n)
    throwFileError(path_, std::string("read error: ") +
                              (std::ferror(f_) ? std::strerror(errno) : "unexpected end of file"));
}

// ---------------------------------------------------------------------------------------------
namespace {

AttributeInfo field(std::string name, ScalarType type, std::string description) {
  AttributeInfo a;
  a.name = std::move(name);
  a.type = type;
  a.description = std::move(description);
  return a;
}

std::string printable(const std::uint8_t* p, std::size_t n) {
  std::string s = "\"";
  for (std::size_t i = 0; i < n; ++i) {
    if (p[i] >= 32 && p[i] < 127) {
      s += char(p[i]);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", p[i]);
      s += buf;
    }
  }
  return s + "\"";
}

[[noreturn]] void throwLaz(const std::string& path, const std::string& why) {
  throwFileError(path, "LAZ (compressed LAS) is not readable yet; decompress it with laszip/PDAL "
                       "first (" + why + ")");
}

std::string vlrName(const Vlr& v) { return v.userId + ":" + std::to_string(v.recordId); }

// The VLRs between the header and the point data.
void readVlrs(const std::string& path, InputFile& file, Header& h, std::uint32_t count) {
  const std::uint64_t begin = std::uint64_t(h.headerSize), end = h.offsetToPoints;
  if (count > (end - begin) / kVlrHeaderSize)
    throwFieldError(path, "the variable length records do not fit between the header (" +
                              std::to_string(begin) + " bytes) and the point data (byte " +
                              std::to_string(end) + ")",
                    "number of variable length records", at::NumVlrs,
                    "at most " + std::to_string((end - begin) / kVlrHeaderSize),
                    std::to_string(count));
  std::vector<std::uint8_t> region(end - begin);
  file.readAt(begin, region.data(), region.size());
  std::uint64_t pos = 0;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (pos + kVlrHeaderSize > region.size())
      throwFieldError(path, "VLR " + std::to_string(k) + " starts past the point data (byte " +
                                std::to_string(end) + ")",
                      "number of variable length records", at::NumVlrs,
                      "at most " + std::to_string(k), std::to_string(count));
    const std::uint8_t* p = region.data() + pos;
    Vlr v;
    v.userId = loadText(p + 2, 16);
    v.recordId = load<std::uint16_t>(p + 18);
    const std::uint64_t length = load<std::uint16_t>(p + 20);
    v.description = loadText(p + 22, 32);
    const std::uint64_t room = region.size() - pos - kVlrHeaderSize;
    if (length > room)
      throwFieldError(path, "VLR " + std::to_string(k) + " (" + vlrName(v) +
                                ") runs past the start of the point data (byte " +
                                std::to_string(end) + ")",
                      "record length after header", begin + pos + 20,
                      "at most " + std::to_string(room), std::to_string(length));
    v.data.assign(p + kVlrHeaderSize, p + kVlrHeaderSize + length);
    h.source.vlrs.push_back(std::move(v));
    pos += kVlrHeaderSize + length;
  }
}

// The extended VLRs after the point data (LAS 1.4). The waveform data packets record is skipped
// (we never write waveform formats) so a large one costs no memory.
void readEvlrs(const std::string& path, InputFile& file, Header& h, std::uint64_t start,
               std::uint32_t count, std::uint64_t pointsEnd) {
  const std::uint64_t fileSize = file.size();
  if (start < pointsEnd)
    throwFieldError(path, "the extended VLRs would overlap the point data",
                    "start of first extended variable length record", at::EvlrStart,
                    "at least " + std::to_string(pointsEnd), std::to_string(start));
  if (start > fileSize)
    throwFieldError(path, "the extended VLRs start past the end of the file",
                    "start of first extended variable length record", at::EvlrStart,
                    "at most " + std::to_string(fileSize) + " (the file size)",
                    std::to_string(start));
  if (count > (fileSize - start) / kEvlrHeaderSize)
    throwFieldError(path, "the extended VLRs do not fit in the file",
                    "number of extended variable length records", at::NumEvlrs,
                    "at most " + std::to_string((fileSize - start) / kEvlrHeaderSize),
                    std::to_string(count));
  std::uint64_t pos = start;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (pos + kEvlrHeaderSize > fileSize)
      throwFieldError(path, "extended VLR " + std::to_string(k) + " starts past the end of the file",
                      "number of extended variable length records", at::NumEvlrs,
                      "at most " + std::to_string(k), std::to_string(count));
    std::uint8_t p[kEvlrHeaderSize];
    file.readAt(pos, p, sizeof p);
    Vlr v;
    v.extended = true;
    v.userId = loadText(p + 2, 16);
    v.recordId = load<std::uint16_t>(p + 18);
    const std::uint64_t length = load<std::uint64_t>(p + 20);
    v.description = loadText(p + 28, 32);
    const std::uint64_t room = fileSize - pos - kEvlrHeaderSize;
    if (length > room)
      throwFieldError(path, "extended VLR " + std::to_string(k) + " (" + vlrName(v) +
                                ") runs past the end of the file",
                      "record length after header", pos + 20, "at most " + std::to_string(room),
                      std::to_string(length));
    if (v.userId == kSpecUserId && v.recordId == kWaveformDataRecordId) {
      h.warnings.push_back("waveform data packets (" + std::to_string(length) +
                           " bytes, extended VLR) ignored");
    } else {
      v.data.resize(length);
      file.readAt(pos + kEvlrHeaderSize, v.data.data(), v.data.size());
      h.source.vlrs.push_back(std::move(v));
    }
    pos += kEvlrHeaderSize + length;
  }
}

std::string uniqueName(std::string name, std::set<std::string>& used) {
  if (used.insert(name).second) return name;
  for (int k = 2;; ++k) {
    const std::string candidate = name + "_" + std::to_string(k);
    if (used.insert(candidate).second) return candidate;
  }
}

double loadEbValue(const std::uint8_t* p, ScalarType t) {
  // no_data/min/max are stored upcast: unsigned as uint64, signed as int64, floats as double.
  switch (t) {
    case ScalarType::UInt8: case ScalarType::UInt16: case ScalarType::UInt32: case ScalarType::UInt64:
      return double(load<std::uint64_t>(p));
    case ScalarType::Float32: case ScalarType::Float64:
      return load<double>(p);
    default:
      return double(load<std::int64_t>(p));
  }
}

// The typed fields one EB descriptor describes (two or three for deprecated array types 11–30).
struct Described {
  std::vector<AttributeInfo> fields;
  int bytes = 0;
  bool valid = true;
};

Described describe(const std::uint8_t* d, int index, std::vector<std::string>& warnings) {
  Described out;
  const int type = d[2], options = d[3];
  std::string name = loadText(d + 4, 32);
  const std::string description = loadText(d + 160, 32);
  if (name.empty()) name = "extra_" + std::to_string(index);
  if (type == 0) {  // undocumented bytes: `options` is their count
    out.bytes = options;
    for (int j = 0; j < options; ++j)
      out.fields.push_back(field(options == 1 ? name : name + "_" + std::to_string(j),
                                 ScalarType::UInt8,
                                 description.empty() ? "undocumented extra byte" : description));
    return out;
  }
  if (type > 30) {
    warnings.push_back("extra bytes descriptor " + std::to_string(index) + " ('" + name +
                       "') has data type " + std::to_string(type) + " (expected 0 to 30)");
    out.valid = false;
    return out;
  }
  const ScalarType st = scalarTypeOfEbType(type);
  const int elements = type <= 10 ? 1 : type <= 20 ? 2 : 3;
  for (int j = 0; j < elements; ++j) {
    AttributeInfo info = field(elements == 1 ? name : name + "_" + std::to_string(j), st, description);
    if (options & 1) info.noData = loadEbValue(d + 40 + 8 * j, st);
    if (options & 8) info.scale = load<double>(d + 112 + 8 * j);
    if (options & 16) info.offset = load<double>(d + 136 + 8 * j);
    if (!std::isfinite(info.scale) || info.scale == 0) {
      warnings.push_back("extra bytes field '" + info.name + "' has scale " +
                         formatDouble(info.scale) + "; using 1");
      info.scale = 1;
    }
    if (!std::isfinite(info.offset)) {
      warnings.push_back("extra bytes field '" + info.name + "' has offset " +
                         formatDouble(info.offset) + "; using 0");
      info.offset = 0;
    }
    out.fields.push_back(std::move(info));
  }
  out.bytes = elements * int(scalarSize(st));
  return out;
}

// Extra bytes = record length minus the format's size. Described by the EB VLR when it is valid
// and fits; bytes it does not describe are kept as uint8 channels so a round trip keeps them.
std::vector<ExtraField> parseExtras(const Vlr* eb, int formatSize, int recordLength,
                                    std::set<std::string>& used, std::vector<std::string>& warnings) {
  const int surplus = recordLength - formatSize;
  std::vector<ExtraField> extras;
  int documented = 0;
  if (eb && eb->data.size() % kEbDescriptorSize != 0) {
    warnings.push_back("extra bytes VLR of " + std::to_string(eb->data.size()) +
                       " bytes is not a whole number of 192-byte descriptors; ignored");
    eb = nullptr;
  }
  if (eb) {
    std::vector<AttributeInfo> fields;
    std::vector<int> sizes;
    bool valid = true;
    int total = 0;
    for (std::size_t k = 0; k < eb->data.size() / kEbDescriptorSize; ++k) {
      Described d = describe(eb->data.data() + k * kEbDescriptorSize, int(k), warnings);
      valid = valid && d.valid;
      total += d.bytes;
      for (auto& f : d.fields) {
        sizes.push_back(int(scalarSize(f.type)));
        fields.push_back(std::move(f));
      }
    }
    if (valid && total > surplus) {
      warnings.push_back("extra bytes VLR describes " + std::to_string(total) +
                         " bytes per point but records have " + std::to_string(surplus) +
                         " extra bytes; descriptors ignored");
      valid = false;
    }
    if (valid) {
      if (total < surplus)
        warnings.push_back("extra bytes VLR describes " + std::to_string(total) + " of the " +
                           std::to_string(surplus) + " extra bytes per point; the rest are kept "
                           "as undocumented bytes");
      int at = formatSize;
      for (std::size_t j = 0; j < fields.size(); ++j) {
        const std::string original = fields[j].name;
        fields[j].name = uniqueName(original, used);
        if (fields[j].name != original)
          warnings.push_back("extra bytes field '" + original + "' renamed '" + fields[j].name +
                             "' (name already used)");
        extras.push_back({fields[j], at});
        at += sizes[j];
      }
      documented = total;
    }
  } else if (surplus > 0) {
    warnings.push_back(std::to_string(surplus) + " extra bytes per point without an extra bytes "
                       "VLR: kept as undocumented bytes");
  }
  for (int k = documented; k < surplus; ++k)
    extras.push_back({field(uniqueName("extra_bytes_" + std::to_string(k), used), ScalarType::UInt8,
                            "undocumented extra byte"),
                      formatSize + k});
  return extras;
}

const Vlr* findVlr(const SourceHeader& s, const char* userId, std::uint16_t recordId) {
  for (const Vlr& v : s.vlrs)
    if (v.userId == userId && v.recordId == recordId) return &v;
  return nullptr;
}

std::string crsOf(const SourceHeader& s) {
  std::string wkt, geo;
  bool geoKeys = false;
  for (const Vlr& v : s.vlrs) {
    if (v.userId != kProjectionUserId) continue;
    if (v.recordId == kWktRecordId && wkt.empty()) wkt = loadText(v.data.data(), v.data.size());
    if (v.recordId == kGeoKeyDirectoryRecordId) {
      geoKeys = true;
      if (geo.empty()) geo = crsFromGeoKeys(v.data);
    }
  }
  // LAS 1.4: the WKT bit says which of the two is authoritative.
  if ((s.globalEncoding & kGlobalEncodingWkt) && !wkt.empty()) return wkt;
  if (!geo.empty()) return geo;
  if (!wkt.empty()) return wkt;
  return geoKeys ? "GeoTIFF keys without an EPSG code" : "";
}

void readBounds(const std::uint8_t* b, Header& h) {
  double v[6];
  for (int k = 0; k < 6; ++k) v[k] = load<double>(b + at::Bounds + 8 * k);
  for (double x : v)
    if (!std::isfinite(x)) {
      h.warnings.push_back("header bounds are not finite numbers");
      return;
    }
  h.bounds.max = {v[0], v[2], v[4]};
  h.bounds.min = {v[1], v[3], v[5]};
  if (h.pointCount > 0 && (v[1] > v[0] || v[3] > v[2] || v[5] > v[4]))
    h.warnings.push_back("header bounds have min > max");
}

// What the file itself says about the point count: how many whole records fit between the
// offset to point data and the end of the file, and whether they fill it exactly (no EVLRs, no
// trailing bytes), in which case that number is the file's own count.
struct RecordRoom {
  std::uint64_t records = 0;
  bool exact = false;
  bool fits(std::uint64_t n) const { return exact ? n == records : n <= records; }
};

std::uint64_t choosePointCount(const std::uint8_t* b, int minor, const RecordRoom& room,
                               std::vector<std::string>& warnings) {
  const std::uint64_t legacy = load<std::uint32_t>(b + at::LegacyCount);
  if (minor < 4) return legacy;
  const std::uint64_t count = load<std::uint64_t>(b + at::Count);
  if (count == 0 && legacy != 0) {
    warnings.push_back("64-bit point count is 0 but the legacy count is " + std::to_string(legacy) +
                       "; using the legacy count");
    return legacy;
  }
  // Legacy 0 with a 64-bit count is what LAS 1.4 prescribes for formats 6–10.
  if (legacy != 0 && legacy != count) {
    // The file size arbitrates: a count it contradicts is the one that lies.
    if (room.fits(legacy) && !room.fits(count)) {
      warnings.push_back("64-bit point count " + std::to_string(count) + " (byte 247) does not " +
                         "match the file, the legacy count " + std::to_string(legacy) +
                         " (byte 107) does; using the legacy count");
      return legacy;
    }
    warnings.push_back("legacy point count " + std::to_string(legacy) + " (byte 107) differs " +
                       "from the 64-bit count " + std::to_string(count) + " (byte 247); using " +
                       "the 64-bit count");
  }
  return count;
}

// Points by return are informative only (the records' return numbers are what is read), but a
// sum above the point count says the header was not updated with the points (a sum below it is
// honest: return numbers 0 or above 5 (15) have no slot).
void checkCountsByReturn(const std::uint8_t* b, int minor, std::uint64_t pointCount,
                         std::vector<std::string>& warnings) {
  std::uint64_t sum = 0;
  if (minor >= 4)
    for (int k = 0; k < 15; ++k) sum += load<std::uint64_t>(b + at::CountByReturn + 8 * k);
  if (sum == 0)
    for (int k = 0; k < 5; ++k) sum += load<std::uint32_t>(b + at::LegacyByReturn + 4 * k);
  if (sum > pointCount)
    warnings.push_back("points by return add up to " + std::to_string(sum) + ", not the " +
                       std::to_string(pointCount) + " points read; ignored (the records' return "
                       "numbers are used)");
}

}  // namespace

std::string crsFromGeoKeys(const std::vector<std::uint8_t>& data) {
  const std::size_t n = data.size() / 2;
  if (n < 4) return "";
  auto word = [&](std::size_t i) { return load<std::uint16_t>(data.data() + 2 * i); };
  const std::size_t keys = word(3);
  int projected = 0, geographic = 0, vertical = 0;
  for (std::size_t k = 0; k < keys && 4 + 4 * k + 3 < n; ++k) {
    const std::size_t e = 4 + 4 * k;
    const int id = word(e), location = word(e + 1), value = word(e + 3);
    if (location != 0 || value == 0 || value == 32767) continue;  // not inline, or user-defined
    if (id == 3072) projected = value;
    if (id == 2048) geographic = value;
    if (id == 4096) vertical = value;
  }
  const int code = projected ? projected : geographic;
  if (!code) return "";
  std::string s = "EPSG:" + std::to_string(code);
  if (vertical) s += "+" + std::to_string(vertical);
  return s;
}

Header readHeader(const std::string& path, InputFile& file, bool allowCompressed) {
  Header h;
  const std::uint64_t fileSize = file.size();
  if (fileSize == 0)
    throwFieldError(path, "empty file, not a LAS file", "file signature", 0, "\"LASF\"",
                    "0 bytes");
  std::uint8_t b[375] = {};
  file.readAt(0, b, std::size_t(std::min<std::uint64_t>(fileSize, sizeof b)));
  if (fileSize < 4 || std::memcmp(b, "LASF", 4) != 0)
    throwFieldError(path, "not a LAS file", "file signature", 0, "\"LASF\"",
                    printable(b, std::size_t(std::min<std::uint64_t>(fileSize, 4))));
  if (fileSize < 227)
    throwFieldError(path, "file too short for a LAS header", "header size", at::HeaderSize,
                    "at least 227 bytes", "a file of " + std::to_string(fileSize) + " bytes");
  SourceHeader& s = h.source;
  s.format = "LAS";
  s.versionMajor = b[at::VersionMajor];
  s.versionMinor = b[at::VersionMinor];
  if (s.versionMajor != 1)
    throwFieldError(path, "unsupported LAS version", "version major", at::VersionMajor, "1",
                    std::to_string(s.versionMajor));
  if (s.versionMinor > 4)
    throwFieldError(path, "unsupported LAS version 1." + std::to_string(s.versionMinor),
                    "version minor", at::VersionMinor, "0 to 4", std::to_string(s.versionMinor));
  const int minor = s.versionMinor;
  h.headerSize = load<std::uint16_t>(b + at::HeaderSize);
  if (h.headerSize < minHeaderSize(minor))
    throwFieldError(path, "header too small for LAS 1." + std::to_string(minor), "header size",
                    at::HeaderSize, "at least " + std::to_string(minHeaderSize(minor)),
                    std::to_string(h.headerSize));
  if (std::uint64_t(h.headerSize) > fileSize)
    throwFieldError(path, "file truncated inside the header", "header size", at::HeaderSize,
                    "at most " + std::to_string(fileSize) + " (the file size)",
                    std::to_string(h.headerSize));

  const int formatByte = b[at::PointFormat];
  const int pf = formatByte & 0x3F;
  h.compressed = (formatByte & 0xC0) != 0;
  if (h.compressed && !allowCompressed)
    throwLaz(path, "field 'point data format' at byte 104: expected 0 to 10, found " +
                       std::to_string(formatByte) + ", a compression bit set");
  if (!isKnownPointFormat(pf))
    throwFieldError(path, "unknown point data format", "point data format", at::PointFormat,
                    "0 to 10", std::to_string(formatByte));
  const FormatLayout layout = layoutOf(pf);
  s.pointFormat = pf;
  s.pointRecordLength = load<std::uint16_t>(b + at::RecordLength);
  if (s.pointRecordLength < layout.size)
    throwFieldError(path, "point records too short for point format " + std::to_string(pf),
                    "point data record length", at::RecordLength,
                    "at least " + std::to_string(layout.size), std::to_string(s.pointRecordLength));
  const int needsMinor = pf >= 6 ? 4 : pf >= 4 ? 3 : pf >= 2 ? 2 : 0;
  if (minor < needsMinor)
    h.warnings.push_back("point format " + std::to_string(pf) + " is defined from LAS 1." +
                         std::to_string(needsMinor) + " on but the file says 1." +
                         std::to_string(minor) + "; read as format " + std::to_string(pf));

  h.offsetToPoints = load<std::uint32_t>(b + at::OffsetToPoints);
  if (h.offsetToPoints < std::uint64_t(h.headerSize))
    throwFieldError(path, "point data would start inside the header", "offset to point data",
                    at::OffsetToPoints, "at least " + std::to_string(h.headerSize),
                    std::to_string(h.offsetToPoints));
  if (h.offsetToPoints > fileSize)
    throwFieldError(path, "point data would start past the end of the file",
                    "offset to point data", at::OffsetToPoints,
                    "at most " + std::to_string(fileSize) + " (the file size)",
                    std::to_string(h.offsetToPoints));

  static const char* axes[] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    s.scale[d] = load<double>(b + at::Scale + 8 * d);
    s.offset[d] = load<double>(b + at::Offset + 8 * d);
    if (!std::isfinite(s.scale[d]) || s.scale[d] == 0)
      throwFieldError(path, "invalid scale factor", std::string(axes[d]) + " scale factor",
                      at::Scale + 8 * d, "a finite non-zero number", formatDouble(s.scale[d]));
    // The formula X * scale + offset still defines the coordinates; the bounds check on reading
    // tells whether the writer meant it.
    if (s.scale[d] < 0)
      h.warnings.push_back(std::string(axes[d]) + " scale factor (byte " +
                           std::to_string(at::Scale + 8 * d) + ") is negative (" +
                           formatDouble(s.scale[d]) + "): coordinates read as record value × " +
                           formatDouble(s.scale[d]) + " + offset, as the header says");
    if (!std::isfinite(s.offset[d]))
      throwFieldError(path, "invalid offset", std::string(axes[d]) + " offset", at::Offset + 8 * d,
                      "a finite number", formatDouble(s.offset[d]));
  }
  s.hasScaleOffset = true;
  s.fileSourceId = load<std::uint16_t>(b + at::FileSourceId);
  s.globalEncoding = load<std::uint16_t>(b + at::GlobalEncoding);
  std::memcpy(s.projectGuid.data(), b + at::Guid, 16);
  s.systemIdentifier = loadText(b + at::SystemId, 32);
  s.generatingSoftware = loadText(b + at::Software, 32);
  s.creationDayOfYear = load<std::uint16_t>(b + at::CreationDay);
  s.creationYear = load<std::uint16_t>(b + at::CreationYear);

  readVlrs(path, file, h, load<std::uint32_t>(b + at::NumVlrs));

  const bool lazByName = !h.compressed && formatFromExtension(path) == FileFormat::Laz;
  const int countAt = minor >= 4 ? at::Count : at::LegacyCount;
  const std::uint64_t room = fileSize - h.offsetToPoints;
  const std::uint64_t length = std::uint64_t(s.pointRecordLength);
  const std::uint32_t evlrCount = minor >= 4 ? load<std::uint32_t>(b + at::NumEvlrs) : 0;
  const RecordRoom records{room / length, room % length == 0 && evlrCount == 0};
  h.pointCount = choosePointCount(b, minor, records, h.warnings);
  std::uint64_t pointsEnd = h.offsetToPoints;
  if (h.compressed) {
    // LAZ: the chunks are located and checked by laz::planChunks (core/io/laz_read.cpp).
  } else if (h.pointCount > records.records && lazByName && !allowCompressed) {
    throwLaz(path, "the file name ends in .laz and the points do not fit uncompressed");
  } else if (h.pointCount > records.records && records.exact) {
    // Whole records up to the end of the file and nothing else: the file's own count.
    h.warnings.push_back("point count ('number of point records', byte " + std::to_string(countAt) +
                         ") says " + std::to_string(h.pointCount) + " but the file holds " +
                         std::to_string(records.records) + " records of " + std::to_string(length) +
                         " bytes: reading " + std::to_string(records.records));
    h.pointCount = records.records;
    pointsEnd = fileSize;
  } else if (h.pointCount > records.records) {
    // Checked before any allocation: a lying count must never turn into a huge buffer.
    const double need = double(h.offsetToPoints) + double(h.pointCount) * double(length);
    char needText[32];
    std::snprintf(needText, sizeof needText, "%.0f", need);
    throwFieldError(path, "file truncated or point count wrong: the header promises " +
                              std::to_string(h.pointCount) + " points ('number of point records') of " +
                              std::to_string(length) + " bytes ('point data record length') from byte " +
                              std::to_string(h.offsetToPoints) + " ('offset to point data'), which "
                              "needs a file of " + needText + " bytes, found " +
                              std::to_string(fileSize) + " bytes",
                    "number of point records", countAt, "at most " + std::to_string(records.records),
                    std::to_string(h.pointCount));
  } else {
    pointsEnd = h.offsetToPoints + h.pointCount * length;
    if (lazByName) h.warnings.push_back("file name ends in .laz but the data is uncompressed LAS");
    // More whole records than counted and no EVLRs to explain them: which count is right cannot
    // be known, so the header's is read and the rest named.
    if (evlrCount == 0 && records.records > h.pointCount)
      h.warnings.push_back("the file holds " + std::to_string(fileSize - pointsEnd) +
                           " bytes (" + std::to_string(records.records - h.pointCount) +
                           " records) after the " + std::to_string(h.pointCount) +
                           " points the header counts ('number of point records', byte " +
                           std::to_string(countAt) + "); they are ignored");
  }
  if (!h.compressed) checkCountsByReturn(b, minor, h.pointCount, h.warnings);

  if (layout.waveform) h.warnings.push_back("waveform packet fields of point format " +
                                            std::to_string(pf) + " ignored");
  if (minor >= 3 && (s.globalEncoding & kGlobalEncodingWaveformInternal)) {
    const std::uint64_t start = load<std::uint64_t>(b + at::WaveformStart);
    if (start > fileSize)
      h.warnings.push_back("start of waveform data (byte 227) points past the end of the file");
  }
  if (evlrCount > 0) readEvlrs(path, file, h, load<std::uint64_t>(b + at::EvlrStart), evlrCount, pointsEnd);
  readBounds(b, h);

  // The EB VLR becomes typed channels; writers regenerate it, so it is not kept as a VLR.
  std::set<std::string> used;
  for (const AttributeInfo& a : standardAttributes(layout)) used.insert(a.name);
  const Vlr* eb = nullptr;
  for (const Vlr& v : s.vlrs)
    if (v.userId == kSpecUserId && v.recordId == kExtraBytesRecordId && !eb) eb = &v;
  h.extras = parseExtras(eb, layout.size, s.pointRecordLength, used, h.warnings);
  for (auto it = s.vlrs.begin(); it != s.vlrs.end(); ++it)
    if (&*it == eb) {
      s.vlrs.erase(it);
      h.extraBytesVlr = true;
      break;
    }
  s.crs = crsOf(s);
  if (minor >= 4 && (s.globalEncoding & kGlobalEncodingWkt) &&
      !findVlr(s, kProjectionUserId, kWktRecordId))
    h.warnings.push_back("global encoding (byte 6) sets the WKT bit but there is no WKT VLR (" +
                         std::string(kProjectionUserId) + ":" + std::to_string(kWktRecordId) +
                         ")" + (s.crs.empty() ? "" : "; using the GeoTIFF keys"));
  return h;
}

std::vector<AttributeInfo> standardAttributes(const FormatLayout& l) {
  std::vector<AttributeInfo> a = {
      field(attr::Intensity, ScalarType::UInt16, "pulse return magnitude"),
      field(attr::ReturnNumber, ScalarType::UInt8, "return number"),
      field(attr::NumberOfReturns, ScalarType::UInt8, "number of returns of the pulse"),
      field(attr::Classification, ScalarType::UInt8, "ASPRS classification"),
      field(attr::Synthetic, ScalarType::UInt8, "synthetic flag"),
      field(attr::KeyPoint, ScalarType::UInt8, "key-point flag"),
      field(attr::Withheld, ScalarType::UInt8, "withheld flag")};
  if (l.extended) {
    a.push_back(field(attr::Overlap, ScalarType::UInt8, "overlap flag"));
    a.push_back(field(attr::ScannerChannel, ScalarType::UInt8, "scanner channel"));
  }
  a.push_back(field(attr::ScanDirection, ScalarType::UInt8, "scan direction flag"));
  a.push_back(field(attr::EdgeOfFlightLine, ScalarType::UInt8, "edge of flight line flag"));
  if (l.extended)
    a.push_back(field(attr::ScanAngle, ScalarType::Int16, "scan angle (0.006 degree steps)"));
  else
    a.push_back(field(attr::ScanAngle, ScalarType::Int8, "scan angle rank (degrees)"));
  a.push_back(field(attr::UserData, ScalarType::UInt8, "user data"));
  a.push_back(field(attr::PointSourceId, ScalarType::UInt16, "point source ID"));
  if (l.gps) a.push_back(field(attr::GpsTime, ScalarType::Float64, "GPS time"));
  if (l.rgb) {
    a.push_back(field(attr::Red, ScalarType::UInt16, "red"));
    a.push_back(field(attr::Green, ScalarType::UInt16, "green"));
    a.push_back(field(attr::Blue, ScalarType::UInt16, "blue"));
  }
  if (l.nir) a.push_back(field(attr::Nir, ScalarType::UInt16, "near infrared"));
  return a;
}

}  // namespace dc3dcd::las

namespace dc3dcd {

CloudInfo inspectLas(const std::string& path) {
  las::InputFile file(path);
  las::Header h = las::readHeader(path, file, true);
  const SourceHeader& s = h.source;
  CloudInfo info;
  info.path = path;
  info.format = h.compressed ? FileFormat::Laz : FileFormat::Las;
  info.version = std::to_string(s.versionMajor) + "." + std::to_string(s.versionMinor);
  info.pointFormat = s.pointFormat;
  info.pointRecordLength = s.pointRecordLength;
  info.pointCount = h.pointCount;
  info.bounds = h.bounds;
  info.scale = s.scale;
  info.offset = s.offset;
  info.hasScaleOffset = s.hasScaleOffset;
  for (const AttributeInfo& a : las::standardAttributes(las::layoutOf(s.pointFormat)))
    info.attributes.push_back({a.name, scalarTypeName(a.type), false, a.description});
  for (const las::ExtraField& e : h.extras)
    info.attributes.push_back({e.info.name, scalarTypeName(e.info.type), true, e.info.description});
  info.crs = s.crs;
  info.generatingSoftware = s.generatingSoftware;
  info.systemIdentifier = s.systemIdentifier;
  for (const Vlr& v : s.vlrs)
    info.vlrs.push_back(v.userId + ":" + std::to_string(v.recordId) + " " + v.description +
                        (v.extended ? " (extended)" : ""));
  if (h.extraBytesVlr)
    info.vlrs.push_back(std::string(las::kSpecUserId) + ":4 extra bytes (" +
                        std::to_string(h.extras.size()) + " fields)");
  info.warnings = h.warnings;
  return info;
}

}  // namespace dc3dcd
