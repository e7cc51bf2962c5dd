// writeLas: picks version and point format from the content (CloudCompare's rule) unless told,
// keeps the source header, VLRs and EVLRs, regenerates the extra-bytes VLR from the channels,
// and writes the records chunk by chunk through an AtomicFile; the header, whose bounds and
// per-return counts are only known at the end, is rewritten last.
#include <algorithm>
#include <climits>
#include <cmath>
#include <ctime>
#include <fstream>
#include <set>

#include "common/atomic_file.h"
#include "common/log.h"
#include "io/crs.h"
#include "io/las.h"
#include "io/las_format.h"
#include "io/laz_write.h"

namespace dc3dcd {
namespace {

using las::store;

constexpr std::size_t kChunkPoints = std::size_t(1) << 16;
constexpr std::uint64_t kMaxVlrData = 65535;

// Calls f(const T* data, n) with the channel's values in their own type.
template <class F>
void visit(const AttributeChannel& c, F&& f) {
  visitScalarType(c.type(), [&](auto zero) { f(c.data<decltype(zero)>(), c.size()); });
}

double channelMax(const PointCloud& cloud, const char* name) {
  const AttributeChannel* c = cloud.find(name);
  double best = 0;
  if (c)
    visit(*c, [&](const auto* p, std::size_t n) {
      for (std::size_t i = 0; i < n; ++i) best = std::max(best, double(p[i]));
    });
  return best;
}

// A standard field's values for one chunk as the LAS type T, whatever the channel's type (a PLY
// or text source may give intensity as float): converted with a range check, since the record
// has no room for other values. `factor` converts units (scan angle degrees <-> 0.006 steps).
template <class T>
class FieldSource {
 public:
  FieldSource(const PointCloud& c, const char* name, const std::string& path, double factor = 1.0)
      : ch_(c.find(name)), name_(name), path_(path), factor_(factor) {}
  bool present() const { return ch_ != nullptr; }

  const T* get(std::size_t first, std::size_t n) {
    if (!ch_) {
      if (scratch_.size() < n) scratch_.assign(n, T{});
      return scratch_.data();
    }
    if (ch_->type() == scalarTypeOf<T>() && factor_ == 1.0) return ch_->data<T>() + first;
    scratch_.resize(n);
    for (std::size_t i = 0; i < n; ++i) scratch_[i] = convert(ch_->raw(first + i) * factor_, first + i);
    return scratch_.data();
  }

 private:
  T convert(double v, std::size_t index) const {
    if constexpr (std::is_floating_point_v<T>) {
      return T(v);
    } else {
      const double r = std::round(v);
      const double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
      if (!(r >= lo && r <= hi))
        throwFileError(path_, "attribute '" + name_ + "' is " + las::formatDouble(v) + " at point " +
                                  std::to_string(index) + ", outside the LAS field's range " +
                                  las::formatDouble(lo) + " to " + las::formatDouble(hi));
      return T(r);
    }
  }
  const AttributeChannel* ch_;
  std::string name_, path_;
  double factor_;
  std::vector<T> scratch_;
};

}  // namespace

LasContent LasContent::of(const PointCloud& c) {
  LasContent s;
  s.points = c.size();
  s.maxClass = channelMax(c, attr::Classification);
  s.maxReturn = channelMax(c, attr::ReturnNumber);
  s.maxReturns = channelMax(c, attr::NumberOfReturns);
  s.maxChannel = channelMax(c, attr::ScannerChannel);
  s.maxOverlap = channelMax(c, attr::Overlap);
  s.gps = c.has(attr::GpsTime);
  s.rgb = c.has(attr::Red) || c.has(attr::Green) || c.has(attr::Blue);
  s.nir = c.has(attr::Nir);
  s.box = c.bounds();
  // The points a writer at the source grid's scale and offset cannot take from their records
  // (moved, or appended) -- every point when the cloud keeps no records.
  if (!c.hasSourceGrid()) {
    s.offGrid = s.box;
    return s;
  }
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int d = 0; d < 3; ++d)
      if (!c.onSourceGrid(i, d)) {
        const double v = c.position(i)[d];
        s.offGrid.min[d] = std::min(s.offGrid.min[d], v);
        s.offGrid.max[d] = std::max(s.offGrid.max[d], v);
      }
  return s;
}

void LasContent::merge(const LasContent& o) {
  points += o.points;
  maxClass = std::max(maxClass, o.maxClass);
  maxReturn = std::max(maxReturn, o.maxReturn);
  maxReturns = std::max(maxReturns, o.maxReturns);
  maxChannel = std::max(maxChannel, o.maxChannel);
  maxOverlap = std::max(maxOverlap, o.maxOverlap);
  gps = gps || o.gps;
  rgb = rgb || o.rgb;
  nir = nir || o.nir;
  box.extend(o.box);
  for (int d = 0; d < 3; ++d)  // per axis: an axis may be empty where another is not
    if (o.offGrid.min[d] <= o.offGrid.max[d]) {
      offGrid.min[d] = std::min(offGrid.min[d], o.offGrid.min[d]);
      offGrid.max[d] = std::max(offGrid.max[d], o.offGrid.max[d]);
    }
}

namespace {

struct ExtraOut {
  std::size_t attribute;  // its channel's index in the cloud's attributes
  AttributeInfo info;
  std::string name;
  int at;
  std::size_t size;
};

// An extra channel's smallest and largest values, in its own type (the extra-bytes VLR's).
struct ExtraRange {
  bool any = false;
  std::array<std::byte, 8> lo{}, hi{};
  void widen(const AttributeChannel& c) {
    visit(c, [&](const auto* p, std::size_t n) {
      using T = std::remove_const_t<std::remove_pointer_t<decltype(p)>>;
      if (n == 0) return;
      T a = p[0], b = p[0];
      if (any) std::memcpy(&a, lo.data(), sizeof(T)), std::memcpy(&b, hi.data(), sizeof(T));
      for (std::size_t i = any ? 0 : 1; i < n; ++i) {
        a = std::min(a, p[i]);
        b = std::max(b, p[i]);
      }
      std::memcpy(lo.data(), &a, sizeof(T));
      std::memcpy(hi.data(), &b, sizeof(T));
      any = true;
    });
  }
};

struct Plan {
  int minor = 2, pf = 0;
  las::FormatLayout layout;
  int headerSize = 227, recordLength = 0;
  std::array<double, 3> scale{}, offset{};
  std::vector<ExtraOut> extras;
  std::uint16_t globalEncoding = 0;
  std::vector<Vlr> vlrs, evlrs;
  std::vector<std::string> warnings;  // what the choices lose, logged by the writer that uses them
};

bool fromLas(const PointCloud& c) { return c.header().format == "LAS"; }

int minMinorFor(int pf) { return pf >= 6 ? 4 : pf >= 2 ? 2 : 0; }

void choosePointFormat(const PointCloud& cloud, const LasContent& s, const WriteOptions& o, const std::string& path,
                       Plan& plan) {
  const SourceHeader& src = cloud.header();
  const bool needExt = s.maxClass > 31 || s.maxReturn > 7 || s.maxReturns > 7;
  if (s.maxReturn > 15 || s.maxReturns > 15)
    throwFileError(path, "return numbers up to " + las::formatDouble(std::max(s.maxReturn, s.maxReturns)) +
                             " do not fit LAS (at most 15)");
  if (s.maxChannel > 3)
    throwFileError(path, "scanner channel up to " + las::formatDouble(s.maxChannel) +
                             " does not fit LAS (0 to 3)");
  if (o.lasPointFormat) {
    const int pf = *o.lasPointFormat;
    if (!((pf >= 0 && pf <= 3) || (pf >= 6 && pf <= 8)))
      throw UsageError(path + ": point format " + std::to_string(pf) + " cannot be written "
                       "(expected 0-3 or 6-8; 4, 5, 9 and 10 carry waveform packets)");
    plan.pf = pf;
  } else {
    const bool ext = needExt || s.nir || s.maxOverlap > 0 || s.maxChannel > 0 ||
                     (fromLas(cloud) && src.pointFormat >= 6);
    plan.pf = ext ? (s.nir ? 8 : s.rgb ? 7 : 6) : (s.gps ? (s.rgb ? 3 : 1) : (s.rgb ? 2 : 0));
  }
  plan.layout = las::layoutOf(plan.pf);
  const las::FormatLayout& l = plan.layout;
  if (!l.extended && needExt)
    throwFileError(path, "point format " + std::to_string(plan.pf) + " holds classes 0-31 and "
                         "return numbers 0-7, the cloud has classes up to " +
                         las::formatDouble(s.maxClass) + " and returns up to " +
                         las::formatDouble(std::max(s.maxReturn, s.maxReturns)) +
                         ": write point format 6-8 (LAS 1.4)");
  auto dropped = [&](bool lost, const char* what) {
    if (lost)
      plan.warnings.push_back(path + ": point format " + std::to_string(plan.pf) + " has no " + what +
                 "; not written");
  };
  dropped(s.gps && !l.gps, "GPS time");
  dropped(s.rgb && !l.rgb, "RGB");
  dropped(s.nir && !l.nir, "NIR");
  dropped(s.maxOverlap > 0 && !l.extended, "overlap flag");
  dropped(s.maxChannel > 0 && !l.extended, "scanner channel");
}

void chooseVersion(const PointCloud& cloud, const LasContent& content, const WriteOptions& o, const std::string& path,
                   Plan& plan) {
  const SourceHeader& src = cloud.header();
  const bool huge = content.points > UINT32_MAX;  // only the 64-bit counts of 1.4 hold it
  const int needed = huge ? 4 : minMinorFor(plan.pf);
  if (o.lasMinorVersion) {
    const int m = *o.lasMinorVersion;
    if (m < 0 || m > 4)
      throw UsageError(path + ": LAS 1." + std::to_string(m) + " cannot be written (expected 1.0 to 1.4)");
    if (m < needed)
      throw UsageError(path + ": " + (huge ? std::string("more than 2^32 points") :
                                             "point format " + std::to_string(plan.pf)) +
                       " needs LAS 1." + std::to_string(needed) + " or later, asked for 1." +
                       std::to_string(m));
    plan.minor = m;
  } else if (needed == 4) {
    plan.minor = 4;
  } else if (fromLas(cloud) && src.versionMajor == 1 && src.versionMinor >= needed &&
             src.versionMinor <= 4) {
    plan.minor = src.versionMinor;  // a round trip keeps the version
  } else {
    plan.minor = std::max(2, needed);
  }
  plan.headerSize = las::minHeaderSize(plan.minor);
}

bool validScale(const std::array<double, 3>& s) {
  for (double v : s)
    if (!std::isfinite(v) || v == 0) return false;
  return true;
}

bool fitsInt32(double lo, double hi, double offset, double scale) {
  const double a = std::round((lo - offset) / scale), b = std::round((hi - offset) / scale);
  return std::min(a, b) >= double(INT32_MIN) && std::max(a, b) <= double(INT32_MAX);
}

// Scale: the option, else the source's, else 1 mm. Offset: the source grid's where the cloud
// keeps its records at that scale (points on them are written from them, the others must fit),
// else the source's while the data fits int32 with it (a round trip keeps it), else the data
// minimum rounded to the metre, else the centre; beyond that the scale is too fine for the
// extent (CC#2371).
void chooseScaleOffset(const PointCloud& cloud, const LasContent& content, const WriteOptions& o,
                       const std::string& path, Plan& plan) {
  const SourceHeader& src = cloud.header();
  const SourceGrid& grid = cloud.sourceGrid();
  const Box3d& box = content.box;
  const bool onGrid = cloud.hasSourceGrid();
  const bool srcOk = src.hasScaleOffset && validScale(src.scale);
  plan.scale = o.lasScale ? *o.lasScale : srcOk ? src.scale : std::array<double, 3>{0.001, 0.001, 0.001};
  if (!validScale(plan.scale))
    throw UsageError(path + ": LAS scale factors must be finite and non-zero, got " +
                     las::formatDouble(plan.scale[0]) + " " + las::formatDouble(plan.scale[1]) +
                     " " + las::formatDouble(plan.scale[2]));
  static const char* axes[] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const double s = plan.scale[d];
    if (box.empty()) {
      plan.offset[d] = srcOk && std::isfinite(src.offset[d]) ? src.offset[d] : 0.0;
      continue;
    }
    const double lo = box.min[d], hi = box.max[d];
    const Box3d& off = content.offGrid;
    const bool offFits = off.min[d] > off.max[d] || fitsInt32(off.min[d], off.max[d], grid.offset[d], s);
    if (onGrid && s == grid.scale[d] && offFits) {
      plan.offset[d] = grid.offset[d];
    } else if (srcOk && std::isfinite(src.offset[d]) && fitsInt32(lo, hi, src.offset[d], s)) {
      plan.offset[d] = src.offset[d];
    } else if (fitsInt32(lo, hi, std::floor(lo), s)) {
      plan.offset[d] = std::floor(lo);
    } else if (fitsInt32(lo, hi, std::floor(0.5 * (lo + hi)), s)) {
      plan.offset[d] = std::floor(0.5 * (lo + hi));
    } else {
      throwFileError(path, std::string("the ") + axes[d] + " extent of " + las::formatDouble(hi - lo) +
                               " needs " + las::formatDouble(std::fabs((hi - lo) / s)) +
                               " steps of the scale " + las::formatDouble(s) +
                               ", more than a 32-bit integer holds: choose a coarser LAS scale");
    }
  }
}

std::string truncateName(const std::string& name, std::set<std::string>& used) {
  std::string n = name.substr(0, 32);
  for (int k = 2; !used.insert(n).second; ++k) {
    const std::string suffix = "~" + std::to_string(k);
    n = name.substr(0, 32 - suffix.size()) + suffix;
  }
  return n;
}

void chooseExtras(const PointCloud& cloud, const std::string& path, Plan& plan) {
  std::set<std::string> used;
  int at = plan.layout.size;
  for (std::size_t a = 0; a < cloud.attributes().size(); ++a) {
    const AttributeChannel& c = cloud.attributes()[a];
    if (isStandardLasField(c.name())) continue;
    const std::string name = truncateName(c.name(), used);
    if (name != c.name())
      plan.warnings.push_back(path + ": attribute '" + c.name() + "' written as extra bytes '" + name +
                 "' (names hold 32 bytes and must be unique)");
    plan.extras.push_back({a, c.info(), name, at, scalarSize(c.type())});
    at += int(scalarSize(c.type()));
  }
  if (at > 65535)
    throwFileError(path, "the extra attributes need " + std::to_string(at) + " bytes per point, a "
                         "LAS record holds at most 65535");
  if (plan.extras.size() * las::kEbDescriptorSize > kMaxVlrData)
    throwFileError(path, std::to_string(plan.extras.size()) + " extra attributes do not fit one "
                         "extra bytes VLR (at most 341)");
  plan.recordLength = at;
}

template <class T>
void storeUpcast(std::uint8_t* p, T v) {
  if constexpr (std::is_floating_point_v<T>)
    store<double>(p, double(v));
  else if constexpr (std::is_signed_v<T>)
    store<std::int64_t>(p, std::int64_t(v));
  else
    store<std::uint64_t>(p, std::uint64_t(v));
}

void storeUpcastDouble(std::uint8_t* p, ScalarType t, double v) {
  if (isFloatingPoint(t))
    store<double>(p, v);
  else if (t == ScalarType::Int8 || t == ScalarType::Int16 || t == ScalarType::Int32 || t == ScalarType::Int64)
    store<std::int64_t>(p, std::int64_t(std::llround(v)));
  else
    store<std::uint64_t>(p, std::uint64_t(std::llround(std::max(0.0, v))));
}

// One 192-byte descriptor per extra channel: type, name, description, and the options for
// no_data (raw), min/max (raw, from the data), scale and offset.
Vlr extraBytesVlr(const Plan& plan, const std::vector<ExtraRange>& ranges) {
  Vlr v;
  v.userId = las::kSpecUserId;
  v.recordId = las::kExtraBytesRecordId;
  v.description = "Extra Bytes Record";
  v.data.assign(plan.extras.size() * las::kEbDescriptorSize, 0);
  for (std::size_t k = 0; k < plan.extras.size(); ++k) {
    const ExtraOut& e = plan.extras[k];
    const AttributeInfo& info = e.info;
    std::uint8_t* d = v.data.data() + k * las::kEbDescriptorSize;
    std::uint8_t options = 0;
    d[2] = std::uint8_t(las::ebTypeOf(info.type));
    las::storeText(d + 4, 32, e.name);
    las::storeText(d + 160, 32, info.description);
    if (info.noData) {
      options |= 1;
      storeUpcastDouble(d + 40, info.type, *info.noData);
    }
    if (ranges[k].any) {
      options |= 2 | 4;
      visitScalarType(info.type, [&](auto zero) {
        decltype(zero) lo, hi;
        std::memcpy(&lo, ranges[k].lo.data(), sizeof lo);
        std::memcpy(&hi, ranges[k].hi.data(), sizeof hi);
        storeUpcast(d + 64, lo);
        storeUpcast(d + 88, hi);
      });
    }
    if (info.scale != 1.0) {
      options |= 8;
      store<double>(d + 112, info.scale);
    }
    if (info.offset != 0.0) {
      options |= 16;
      store<double>(d + 136, info.offset);
    }
    d[3] = options;
  }
  return v;
}

bool looksLikeWkt(const std::string& s) {
  static const char* keys[] = {"PROJCS[", "GEOGCS[", "COMPD_CS[", "GEOCCS[", "VERT_CS[",
                               "PROJCRS[", "GEOGCRS[", "GEODCRS[", "COMPOUNDCRS[", "VERTCRS[",
                               "BOUNDCRS["};
  for (const char* k : keys)
    if (s.rfind(k, 0) == 0) return true;
  return false;
}

bool isProjection(const Vlr& v, std::uint16_t id) {
  return v.userId == las::kProjectionUserId && v.recordId == id;
}

// LAS 1.4 formats 6-10 must state their CRS as WKT: a source with only GeoTIFF keys naming an
// EPSG code gets the WKT PROJ gives for it (the keys are kept for older readers).
bool addWktOfGeoKeys(const std::string& crs, Plan& plan) {
  const std::string wkt = wktOfCrs(crs);
  if (wkt.empty()) return false;
  Vlr w;
  w.userId = las::kProjectionUserId;
  w.recordId = las::kWktRecordId;
  w.description = "OGC WKT (from " + crs + ")";
  w.data.assign(wkt.begin(), wkt.end());
  w.data.push_back(0);
  plan.vlrs.insert(plan.vlrs.end() - (plan.extras.empty() ? 0 : 1), std::move(w));
  return true;
}

// Source VLRs and EVLRs verbatim, except the extra-bytes VLR (regenerated) and waveform data
// (never written). A VLR too long for a 16-bit length becomes an EVLR in 1.4; EVLRs become VLRs
// below 1.4 when they fit.
void chooseVlrs(const PointCloud& cloud, const std::string& path, const std::vector<ExtraRange>& ranges, Plan& plan) {
  const SourceHeader& src = cloud.header();
  for (const Vlr& v : src.vlrs) {
    if (v.userId == las::kSpecUserId &&
        (v.recordId == las::kExtraBytesRecordId || v.recordId == las::kWaveformDataRecordId))
      continue;
    const bool asEvlr = v.extended || v.data.size() > kMaxVlrData;
    if (asEvlr && plan.minor == 4) {
      plan.evlrs.push_back(v);
      plan.evlrs.back().extended = true;
    } else if (v.data.size() <= kMaxVlrData) {
      plan.vlrs.push_back(v);
      plan.vlrs.back().extended = false;
    } else {
      plan.warnings.push_back(path + ": VLR " + v.userId + ":" + std::to_string(v.recordId) + " of " +
                 std::to_string(v.data.size()) + " bytes needs a LAS 1.4 extended VLR; not written");
    }
  }
  auto any = [&](std::uint16_t id) {
    for (const auto* list : {&plan.vlrs, &plan.evlrs})
      for (const Vlr& v : *list)
        if (isProjection(v, id)) return true;
    return false;
  };
  if (!any(las::kWktRecordId) && !any(las::kGeoKeyDirectoryRecordId) && !src.crs.empty()) {
    if (looksLikeWkt(src.crs)) {
      Vlr w;
      w.userId = las::kProjectionUserId;
      w.recordId = las::kWktRecordId;
      w.description = "OGC WKT";
      w.data.assign(src.crs.begin(), src.crs.end());
      w.data.push_back(0);
      plan.vlrs.push_back(std::move(w));
    } else {
      plan.warnings.push_back(path + ": CRS '" + src.crs + "' not written (neither WKT nor GeoTIFF keys)");
    }
  }
  if (!plan.extras.empty()) plan.vlrs.push_back(extraBytesVlr(plan, ranges));

  // Global encoding: keep the source's meaningful bits; no waveform data is written. The WKT bit
  // (1.4) must be set for PF 6–10, but it tells readers to ignore GeoTIFF keys: when the source
  // had only GeoTIFF keys (we cannot convert them without a CRS database) the bit stays clear so
  // the CRS is not lost, and we say so.
  std::uint16_t ge = fromLas(cloud) ? src.globalEncoding : 0;
  if (plan.minor < 2) {
    plan.globalEncoding = fromLas(cloud) && src.versionMinor < 2 ? ge : 0;  // reserved bytes
    return;
  }
  ge &= plan.minor == 2 ? 0x1 : plan.minor == 3 ? 0x9 : 0x19;
  if (plan.minor == 4) {
    const bool wkt = any(las::kWktRecordId), geo = any(las::kGeoKeyDirectoryRecordId);
    if (plan.pf >= 6) {
      if (wkt || !geo || addWktOfGeoKeys(src.crs, plan)) {
        ge |= las::kGlobalEncodingWkt;
      } else {
        ge &= ~las::kGlobalEncodingWkt;
        plan.warnings.push_back(path + ": point format " + std::to_string(plan.pf) + " written with the "
                   "source's GeoTIFF CRS keys and the WKT bit clear (" +
                   (projAvailable() ? "PROJ has no WKT for '" + src.crs + "'"
                                    : std::string("no PROJ to convert them to WKT")) + ")");
      }
    } else if (wkt && (!geo || (ge & las::kGlobalEncodingWkt))) {
      ge |= las::kGlobalEncodingWkt;
    } else {
      ge &= ~las::kGlobalEncodingWkt;
    }
  }
  plan.globalEncoding = ge;
}

// ---------------------------------------------------------------------------------------------
struct Sources {
  Sources(const PointCloud& c, const std::string& path, bool extended)
      : intensity(c, attr::Intensity, path), ret(c, attr::ReturnNumber, path),
        nret(c, attr::NumberOfReturns, path), cls(c, attr::Classification, path),
        syn(c, attr::Synthetic, path), key(c, attr::KeyPoint, path), wh(c, attr::Withheld, path),
        ovl(c, attr::Overlap, path), chan(c, attr::ScannerChannel, path),
        dir(c, attr::ScanDirection, path), edge(c, attr::EdgeOfFlightLine, path),
        user(c, attr::UserData, path), angle8(c, attr::ScanAngle, path, angleFactor(c, false)),
        angle16(c, attr::ScanAngle, path, angleFactor(c, true)),
        psid(c, attr::PointSourceId, path), gps(c, attr::GpsTime, path), r(c, attr::Red, path),
        g(c, attr::Green, path), b(c, attr::Blue, path), nir(c, attr::Nir, path) {}
  // Scan angle channels are int8 degrees (PF 0-5) or int16 steps of 0.006 degree (PF 6+); any
  // other type is taken as degrees.
  static double angleFactor(const PointCloud& c, bool toSteps) {
    const AttributeChannel* a = c.find(attr::ScanAngle);
    const bool steps = a && a->type() == ScalarType::Int16;
    if (toSteps) return steps ? 1.0 : 1.0 / 0.006;
    return steps ? 0.006 : 1.0;
  }
  FieldSource<std::uint16_t> intensity;
  FieldSource<std::uint8_t> ret, nret, cls, syn, key, wh, ovl, chan, dir, edge, user;
  FieldSource<std::int8_t> angle8;
  FieldSource<std::int16_t> angle16;
  FieldSource<std::uint16_t> psid;
  FieldSource<double> gps;
  FieldSource<std::uint16_t> r, g, b, nir;
};

struct ChunkFields {
  const std::uint16_t* intensity;
  const std::uint8_t *ret, *nret, *cls, *syn, *key, *wh, *ovl, *chan, *dir, *edge, *user;
  const std::int8_t* angle8;
  const std::int16_t* angle16;
  const std::uint16_t* psid;
  const double* gps;
  const std::uint16_t *r, *g, *b, *nir;
};

ChunkFields fieldsFor(Sources& s, const las::FormatLayout& l, std::size_t first, std::size_t n) {
  ChunkFields f{};
  f.intensity = s.intensity.get(first, n);
  f.ret = s.ret.get(first, n);
  f.nret = s.nret.get(first, n);
  f.cls = s.cls.get(first, n);
  f.syn = s.syn.get(first, n);
  f.key = s.key.get(first, n);
  f.wh = s.wh.get(first, n);
  f.dir = s.dir.get(first, n);
  f.edge = s.edge.get(first, n);
  f.user = s.user.get(first, n);
  f.psid = s.psid.get(first, n);
  if (l.extended) {
    f.ovl = s.ovl.get(first, n);
    f.chan = s.chan.get(first, n);
    f.angle16 = s.angle16.get(first, n);
  } else {
    f.angle8 = s.angle8.get(first, n);
  }
  if (l.gps) f.gps = s.gps.get(first, n);
  if (l.rgb) {
    f.r = s.r.get(first, n);
    f.g = s.g.get(first, n);
    f.b = s.b.get(first, n);
  }
  if (l.nir) f.nir = s.nir.get(first, n);
  return f;
}

struct Accumulator {
  std::int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX};
  std::int64_t hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
  std::uint64_t byReturn[15] = {};
};

// raw = round((origin - offset + float offset) / scale), or the point's source record where the
// cloud keeps them on this grid (record[d]) and the float is still that record's rounding.
struct ToRaw {
  double base[3], inverse[3];
  bool record[3] = {false, false, false};
  double recordScale[3] = {1, 1, 1}, recordShift[3] = {0, 0, 0};
};

template <bool Ext, bool Gps, bool Rgb, bool Nir>
void encode(std::uint8_t* out, std::size_t n, std::size_t stride, const float* xyz, const std::int32_t* records,
            const ChunkFields& f, const ToRaw& tr, Accumulator& acc) {
  constexpr int gpsAt = Ext ? 22 : 20;
  constexpr int rgbAt = Ext ? 30 : (Gps ? 28 : 20);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t* p = out + i * stride;
    for (int d = 0; d < 3; ++d) {
      const float x = xyz[3 * i + d];
      const std::int64_t v =
          records && tr.record[d] && roundsFromRecord(x, records[3 * i + d], tr.recordScale[d], tr.recordShift[d])
              ? records[3 * i + d]
              : std::int64_t(std::floor((tr.base[d] + double(x)) * tr.inverse[d] + 0.5));
      acc.lo[d] = std::min(acc.lo[d], v);
      acc.hi[d] = std::max(acc.hi[d], v);
      store<std::int32_t>(p + 4 * d, std::int32_t(v));  // range checked per chunk by the caller
    }
    store<std::uint16_t>(p + 12, f.intensity[i]);
    const unsigned ret = f.ret[i];
    if (ret >= 1 && ret <= 15) ++acc.byReturn[ret - 1];
    if constexpr (!Ext) {
      p[14] = std::uint8_t((ret & 7) | (f.nret[i] & 7) << 3 | (f.dir[i] != 0) << 6 | (f.edge[i] != 0) << 7);
      p[15] = std::uint8_t((f.cls[i] & 31) | (f.syn[i] != 0) << 5 | (f.key[i] != 0) << 6 | (f.wh[i] != 0) << 7);
      p[16] = std::uint8_t(f.angle8[i]);
      p[17] = f.user[i];
      store<std::uint16_t>(p + 18, f.psid[i]);
    } else {
      p[14] = std::uint8_t((ret & 15) | (f.nret[i] & 15) << 4);
      p[15] = std::uint8_t((f.syn[i] != 0) | (f.key[i] != 0) << 1 | (f.wh[i] != 0) << 2 |
                           (f.ovl[i] != 0) << 3 | (f.chan[i] & 3) << 4 | (f.dir[i] != 0) << 6 |
                           (f.edge[i] != 0) << 7);
      p[16] = f.cls[i];
      p[17] = f.user[i];
      store<std::int16_t>(p + 18, f.angle16[i]);
      store<std::uint16_t>(p + 20, f.psid[i]);
    }
    if constexpr (Gps) store<double>(p + gpsAt, f.gps[i]);
    if constexpr (Rgb) {
      store<std::uint16_t>(p + rgbAt, f.r[i]);
      store<std::uint16_t>(p + rgbAt + 2, f.g[i]);
      store<std::uint16_t>(p + rgbAt + 4, f.b[i]);
    }
    if constexpr (Nir) store<std::uint16_t>(p + 36, f.nir[i]);
  }
}

using EncodeFn = void (*)(std::uint8_t*, std::size_t, std::size_t, const float*, const std::int32_t*,
                          const ChunkFields&, const ToRaw&, Accumulator&);

EncodeFn encoderFor(const las::FormatLayout& l) {
  if (l.extended) {
    if (l.nir) return encode<true, true, true, true>;
    if (l.rgb) return encode<true, true, true, false>;
    return encode<true, true, false, false>;
  }
  if (l.gps && l.rgb) return encode<false, true, true, false>;
  if (l.gps) return encode<false, true, false, false>;
  if (l.rgb) return encode<false, false, true, false>;
  return encode<false, false, false, false>;
}

void writeVlr(std::ostream& out, const Vlr& v, bool extended, int minor) {
  std::uint8_t h[las::kEvlrHeaderSize] = {};
  if (minor == 0 && !extended) store<std::uint16_t>(h, 0xAABB);  // LAS 1.0 record signature
  las::storeText(h + 2, 16, v.userId);
  store<std::uint16_t>(h + 18, v.recordId);
  if (extended) {
    store<std::uint64_t>(h + 20, v.data.size());
    las::storeText(h + 28, 32, v.description);
  } else {
    store<std::uint16_t>(h + 20, std::uint16_t(v.data.size()));
    las::storeText(h + 22, 32, v.description);
  }
  out.write(reinterpret_cast<const char*>(h), extended ? las::kEvlrHeaderSize : las::kVlrHeaderSize);
  out.write(reinterpret_cast<const char*>(v.data.data()), std::streamsize(v.data.size()));
}

std::vector<std::uint8_t> encodeHeader(const PointCloud& cloud, std::uint64_t n, const Plan& plan,
                                       std::uint64_t offsetToPoints, std::uint64_t evlrStart,
                                       const Accumulator& acc) {
  namespace at = las::at;
  const SourceHeader& src = cloud.header();
  const bool keep = fromLas(cloud);
  std::vector<std::uint8_t> b(std::size_t(plan.headerSize), 0);
  std::memcpy(b.data(), "LASF", 4);
  store<std::uint16_t>(&b[at::FileSourceId], src.fileSourceId);
  store<std::uint16_t>(&b[at::GlobalEncoding], plan.globalEncoding);
  std::memcpy(&b[at::Guid], src.projectGuid.data(), 16);
  b[at::VersionMajor] = 1;
  b[at::VersionMinor] = std::uint8_t(plan.minor);
  std::uint16_t day = src.creationDayOfYear, year = src.creationYear;
  if (!keep) {
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    day = std::uint16_t(tm.tm_yday + 1);
    year = std::uint16_t(tm.tm_year + 1900);
  }
  las::storeText(&b[at::SystemId], 32, keep ? src.systemIdentifier : "dc3dcd");
  las::storeText(&b[at::Software], 32,
                 keep ? src.generatingSoftware : std::string("dc3dcd ") + DC3DCD_VERSION);
  store<std::uint16_t>(&b[at::CreationDay], day);
  store<std::uint16_t>(&b[at::CreationYear], year);
  store<std::uint16_t>(&b[at::HeaderSize], std::uint16_t(plan.headerSize));
  store<std::uint32_t>(&b[at::OffsetToPoints], std::uint32_t(offsetToPoints));
  store<std::uint32_t>(&b[at::NumVlrs], std::uint32_t(plan.vlrs.size()));
  b[at::PointFormat] = std::uint8_t(plan.pf);
  store<std::uint16_t>(&b[at::RecordLength], std::uint16_t(plan.recordLength));
  // Legacy counts: 0 for PF 6-10 (LAS 1.4) and when they do not fit 32 bits.
  const bool legacy = plan.pf < 6 && n <= UINT32_MAX;
  store<std::uint32_t>(&b[at::LegacyCount], legacy ? std::uint32_t(n) : 0);
  for (int r = 0; r < 5; ++r)
    store<std::uint32_t>(&b[at::LegacyByReturn + 4 * r],
                         legacy ? std::uint32_t(std::min<std::uint64_t>(acc.byReturn[r], UINT32_MAX)) : 0);
  double bounds[6] = {0, 0, 0, 0, 0, 0};
  for (int d = 0; d < 3 && n > 0; ++d) {
    const double a = double(acc.lo[d]) * plan.scale[d] + plan.offset[d];
    const double c = double(acc.hi[d]) * plan.scale[d] + plan.offset[d];
    bounds[2 * d] = std::max(a, c);
    bounds[2 * d + 1] = std::min(a, c);
  }
  for (int d = 0; d < 3; ++d) {
    store<double>(&b[at::Scale + 8 * d], plan.scale[d]);
    store<double>(&b[at::Offset + 8 * d], plan.offset[d]);
  }
  for (int k = 0; k < 6; ++k) store<double>(&b[at::Bounds + 8 * k], bounds[k]);
  if (plan.minor >= 4) {
    store<std::uint64_t>(&b[at::EvlrStart], plan.evlrs.empty() ? 0 : evlrStart);
    store<std::uint32_t>(&b[at::NumEvlrs], std::uint32_t(plan.evlrs.size()));
    store<std::uint64_t>(&b[at::Count], n);
    for (int r = 0; r < 15; ++r) store<std::uint64_t>(&b[at::CountByReturn + 8 * r], acc.byReturn[r]);
  }
  return b;
}

std::vector<ExtraRange> extraRanges(const PointCloud& cloud, const Plan& plan) {
  std::vector<ExtraRange> r(plan.extras.size());
  for (std::size_t k = 0; k < plan.extras.size(); ++k) r[k].widen(cloud.attributes()[plan.extras[k].attribute]);
  return r;
}

// Everything writeLas decides before the first record, from the cloud's channels and header
// (`cloud`) and the content of the whole cloud. The extra-bytes VLR's value ranges are the
// cloud's own when `cloud` is the whole cloud (`whole`), else none (the VLR's bytes do not
// depend on them: a parts writer writes it again at the end).
Plan planFor(const PointCloud& cloud, const LasContent& content, bool whole, const WriteOptions& options,
             const std::string& path, bool laz) {
  Plan plan;
  choosePointFormat(cloud, content, options, path, plan);
  chooseVersion(cloud, content, options, path, plan);
  chooseScaleOffset(cloud, content, options, path, plan);
  chooseExtras(cloud, path, plan);
  chooseVlrs(cloud, path, whole ? extraRanges(cloud, plan) : std::vector<ExtraRange>(plan.extras.size()), plan);
  if (laz) {  // LAZ: the laszip VLR goes last; a stale one from the source is dropped
    plan.vlrs.erase(std::remove_if(plan.vlrs.begin(), plan.vlrs.end(), [](const Vlr& v) {
                      return v.userId == laz::kVlrUserId && v.recordId == laz::kVlrRecordId;
                    }), plan.vlrs.end());
    Vlr v;
    v.userId = laz::kVlrUserId;
    v.recordId = laz::kVlrRecordId;
    v.description = "by dc3dcd (LASzip format)";
    v.data = laz::serializeVlr(laz::writerVlr(plan.pf, plan.recordLength));
    plan.vlrs.push_back(std::move(v));
  }
  return plan;
}

bool isLaz(const std::string& path, const WriteOptions& options) {
  return (options.format && *options.format == FileFormat::Laz) || formatFromExtension(path) == FileFormat::Laz;
}

std::uint64_t pointsOffset(const Plan& plan, const std::string& path) {
  std::uint64_t offset = std::uint64_t(plan.headerSize) + (plan.minor == 0 ? 2 : 0);
  for (const Vlr& v : plan.vlrs) offset += las::kVlrHeaderSize + v.data.size();
  if (offset > UINT32_MAX)
    throwFileError(path, "the VLRs need " + std::to_string(offset) + " bytes, more than "
                         "LAS's 32-bit offset to point data allows");
  return offset;
}

// The header's place, then the VLRs (and LAS 1.0's signature): what precedes the records.
void writePreamble(std::ostream& out, const Plan& plan) {
  const std::vector<std::uint8_t> placeholder(std::size_t(plan.headerSize), 0);
  out.write(reinterpret_cast<const char*>(placeholder.data()), std::streamsize(placeholder.size()));
  for (const Vlr& v : plan.vlrs) writeVlr(out, v, false, plan.minor);
  if (plan.minor == 0) out.write("\xDD\xCC", 2);  // LAS 1.0 point data start signature
}

// Turns one cloud's points into records as `plan` says.
class RecordEncoder {
 public:
  RecordEncoder(const PointCloud& cloud, const Plan& plan, const std::string& path)
      : cloud_(cloud), plan_(plan), path_(path), sources_(cloud, path, plan.layout.extended),
        encode_(encoderFor(plan.layout)) {
    const SourceGrid& grid = cloud.sourceGrid();
    for (int d = 0; d < 3; ++d) {
      tr_.base[d] = cloud.origin()[d] - plan.offset[d];
      tr_.inverse[d] = 1.0 / plan.scale[d];
      tr_.record[d] = cloud.hasSourceGrid() && plan.scale[d] == grid.scale[d] && plan.offset[d] == grid.offset[d];
      tr_.recordScale[d] = grid.scale[d];
      tr_.recordShift[d] = grid.offset[d] - cloud.origin()[d];
    }
  }
  // Points [first, first + m) into `out` (m records).
  void encode(std::size_t first, std::size_t m, std::uint8_t* out, Accumulator& acc) {
    const std::size_t stride = std::size_t(plan_.recordLength);
    const ChunkFields f = fieldsFor(sources_, plan_.layout, first, m);
    const SourceGrid& grid = cloud_.sourceGrid();
    encode_(out, m, stride, cloud_.positions() + 3 * first, cloud_.hasSourceGrid() ? grid.xyz.data() + 3 * first : nullptr,
            f, tr_, acc);
    for (int d = 0; d < 3; ++d)
      if (acc.lo[d] < INT32_MIN || acc.hi[d] > INT32_MAX)
        throwFileError(path_, "a coordinate does not fit a 32-bit integer at scale " +
                                  las::formatDouble(plan_.scale[d]) + " and offset " +
                                  las::formatDouble(plan_.offset[d]));
    for (const ExtraOut& e : plan_.extras) {
      const std::byte* src = cloud_.attributes()[e.attribute].bytes() + first * e.size;
      for (std::size_t i = 0; i < m; ++i) std::memcpy(out + i * stride + e.at, src + i * e.size, e.size);
    }
  }

 private:
  const PointCloud& cloud_;
  const Plan& plan_;
  const std::string& path_;
  Sources sources_;
  EncodeFn encode_;
  ToRaw tr_{};
};

// The closing bytes: EVLRs after the records, then the header with the counts and bounds that
// only the records give.
void finishFile(std::ostream& out, const PointCloud& cloud, std::uint64_t n, const Plan& plan, std::uint64_t offsetToPoints,
                std::uint64_t evlrStart, const Accumulator& acc, bool laz) {
  out.seekp(std::streamoff(evlrStart));
  for (const Vlr& v : plan.evlrs) writeVlr(out, v, true, plan.minor);
  std::vector<std::uint8_t> header = encodeHeader(cloud, n, plan, offsetToPoints, evlrStart, acc);
  if (laz) header[las::at::PointFormat] |= 0x80;  // LASzip's compressed-points bit
  out.seekp(0);
  out.write(reinterpret_cast<const char*>(header.data()), std::streamsize(header.size()));
}

}  // namespace

void writeLas(const PointCloud& cloud, const std::string& path, const WriteOptions& options,
              Progress& progress) {
  const bool laz = isLaz(path, options);
  cloud.checkFinite(path);
  const Plan plan = planFor(cloud, LasContent::of(cloud), true, options, path, laz);
  for (const std::string& w : plan.warnings) logWarning(w);
  const std::uint64_t offsetToPoints = pointsOffset(plan, path);

  AtomicFile file(path);
  std::ostream& out = file.stream();
  writePreamble(out, plan);
  const std::size_t n = cloud.size(), stride = std::size_t(plan.recordLength);
  RecordEncoder encoder(cloud, plan, path);
  Accumulator acc;
  std::unique_ptr<laz::ChunkWriter> lazChunks;
  if (laz) lazChunks = std::make_unique<laz::ChunkWriter>(out, laz::parseVlr(plan.vlrs.back().data), plan.recordLength);
  std::vector<std::uint8_t> buffer(std::min(n, kChunkPoints) * stride);
  for (std::size_t first = 0; first < n; first += kChunkPoints) {
    progress.checkCancel();
    const std::size_t m = std::min(kChunkPoints, n - first);
    encoder.encode(first, m, buffer.data(), acc);
    if (lazChunks)
      lazChunks->write(buffer.data(), m);
    else
      out.write(reinterpret_cast<const char*>(buffer.data()), std::streamsize(m * stride));
    progress.report(double(first + m) / double(n), "writing " + path);
  }
  if (lazChunks) lazChunks->finish();
  const std::uint64_t evlrStart = lazChunks ? std::uint64_t(out.tellp()) : offsetToPoints + std::uint64_t(n) * stride;
  finishFile(out, cloud, n, plan, offsetToPoints, evlrStart, acc, laz);
  file.commit();
}

namespace {

// Whether a part can be written by the plan made of `a`: the same channels and source grid.
bool sameChannels(const PointCloud& a, const PointCloud& b) {
  if (a.attributes().size() != b.attributes().size() || a.hasSourceGrid() != b.hasSourceGrid()) return false;
  if (a.hasSourceGrid() && (a.sourceGrid().scale != b.sourceGrid().scale || a.sourceGrid().offset != b.sourceGrid().offset))
    return false;
  for (std::size_t i = 0; i < a.attributes().size(); ++i)
    if (a.attributes()[i].name() != b.attributes()[i].name() || a.attributes()[i].type() != b.attributes()[i].type())
      return false;
  return true;
}

// What a commit checks of the plan: the parts' own content must have chosen the same.
bool samePlan(const Plan& a, const Plan& b) {
  return a.pf == b.pf && a.minor == b.minor && a.headerSize == b.headerSize && a.recordLength == b.recordLength &&
         a.scale == b.scale && a.offset == b.offset;
}

}  // namespace

struct LasPartsWriter::State {
  State(const PointCloud& layout_, const LasContent& planned_, const std::string& path_, const WriteOptions& options_)
      : path(path_), options(options_), laz(isLaz(path_, options_)),
        layout(layout_.subset(layout_.size() ? std::vector<std::uint32_t>{0} : std::vector<std::uint32_t>{})),
        plan(planFor(layout_, planned_, false, options_, path_, laz)), offsetToPoints(pointsOffset(plan, path_)),
        ranges(plan.extras.size()), written(planned_.points, false), file(path_) {
    for (const std::string& w : plan.warnings) logWarning(w);
    if (laz) records = std::make_unique<AtomicFile>(path_ + ".records");  // never committed: removed
    writePreamble(file.stream(), plan);  // its extra-bytes VLR's ranges are written at commit
  }
  std::ostream& recordStream() { return records ? records->stream() : file.stream(); }
  std::uint64_t recordsStart() const { return records ? 0 : offsetToPoints; }

  std::string path;
  WriteOptions options;
  bool laz;
  PointCloud layout;  // a point of the layout part: its header, channels and source grid
  LasContent actual;
  Plan plan;
  std::uint64_t offsetToPoints;
  std::vector<ExtraRange> ranges;
  Accumulator acc;
  std::vector<bool> written;
  std::size_t count = 0;
  AtomicFile file;
  std::unique_ptr<AtomicFile> records;  // LAZ: the uncompressed records, in the file's order
};

LasPartsWriter::LasPartsWriter(const PointCloud& layout, const LasContent& planned, const std::string& path,
                               const WriteOptions& options)
    : s_(std::make_unique<State>(layout, planned, path, options)) {}

LasPartsWriter::~LasPartsWriter() = default;

void LasPartsWriter::write(const PointCloud& part, const std::vector<std::uint32_t>& at) {
  State& s = *s_;
  if (at.size() != part.size() || (part.size() && !sameChannels(part, s.layout)))
    throw Error(s.path + ": a part of the points differs in channels, source grid or count from the first (internal)");
  part.checkFinite(s.path);
  for (const std::uint32_t i : at) {
    if (i >= s.written.size() || s.written[i])
      throw Error(s.path + ": point " + std::to_string(i) + " written twice or past the " +
                  std::to_string(s.written.size()) + " planned (internal)");
    s.written[i] = true;
  }
  s.count += at.size();
  s.actual.merge(LasContent::of(part));
  for (std::size_t k = 0; k < s.plan.extras.size(); ++k) s.ranges[k].widen(part.attributes()[s.plan.extras[k].attribute]);
  // Encoded a chunk at a time, each run of consecutive places written in one go.
  const std::size_t stride = std::size_t(s.plan.recordLength);
  RecordEncoder encoder(part, s.plan, s.path);
  std::vector<std::uint8_t> buffer(std::min(part.size(), kChunkPoints) * stride);
  std::ostream& out = s.recordStream();
  for (std::size_t first = 0; first < part.size(); first += kChunkPoints) {
    const std::size_t m = std::min(kChunkPoints, part.size() - first);
    encoder.encode(first, m, buffer.data(), s.acc);
    for (std::size_t k = 0; k < m;) {
      std::size_t run = 1;
      while (k + run < m && at[first + k + run] == at[first + k] + run) ++run;
      out.seekp(std::streamoff(s.recordsStart() + std::uint64_t(at[first + k]) * stride));
      out.write(reinterpret_cast<const char*>(buffer.data() + k * stride), std::streamsize(run * stride));
      k += run;
    }
  }
  if (!out) throwFileError(s.path, "write failed (disk full?)");
}

void LasPartsWriter::commit(Progress& progress) {
  State& s = *s_;
  const std::size_t n = s.written.size();
  if (s.count != n)
    throw Error(s.path + ": " + std::to_string(s.count) + " of its " + std::to_string(n) + " points written (internal)");
  // The parts' own content, had it been known first, must choose what the planned one did.
  if (n > 0 && !samePlan(planFor(s.layout, s.actual, false, s.options, s.path, s.laz), s.plan))
    throwFileError(s.path, "the points written differ from those planned: another point format, scale or offset (internal)");
  std::ostream& out = s.file.stream();
  for (Vlr& v : s.plan.vlrs)
    if (v.userId == las::kSpecUserId && v.recordId == las::kExtraBytesRecordId) v = extraBytesVlr(s.plan, s.ranges);
  out.seekp(0);
  writePreamble(out, s.plan);
  const std::size_t stride = std::size_t(s.plan.recordLength);
  std::uint64_t evlrStart = s.offsetToPoints + std::uint64_t(n) * stride;
  if (s.laz) {  // the records compressed in the file's order
    s.records->stream().flush();
    if (!s.records->stream()) throwFileError(s.path, "write failed (disk full?)");
    std::ifstream in(s.records->temporaryPath(), std::ios::binary);
    laz::ChunkWriter chunks(out, laz::parseVlr(s.plan.vlrs.back().data), s.plan.recordLength);
    std::vector<std::uint8_t> buffer(std::min(n, kChunkPoints) * stride);
    for (std::size_t first = 0; first < n; first += kChunkPoints) {
      progress.checkCancel();
      const std::size_t m = std::min(kChunkPoints, n - first);
      if (!in.read(reinterpret_cast<char*>(buffer.data()), std::streamsize(m * stride)))
        throwFileError(s.path, "cannot read back its records (" + s.records->temporaryPath() + ")");
      chunks.write(buffer.data(), m);
      progress.report(double(first + m) / double(n), "writing " + s.path);
    }
    chunks.finish();
    evlrStart = std::uint64_t(out.tellp());
  }
  finishFile(out, s.layout, n, s.plan, s.offsetToPoints, evlrStart, s.acc, s.laz);
  s.file.commit();
}

}  // namespace dc3dcd
