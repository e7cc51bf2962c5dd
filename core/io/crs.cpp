#include "io/crs.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/error.h"
#include "common/log.h"
#include "io/las_format.h"

#if defined(DC3DCD_HAVE_PROJ)
#include <dlfcn.h>
#include <proj.h>
#endif

namespace dc3dcd {

namespace {

// "GeoTIFF keys without an EPSG code" and other non-CRS summaries las_header.cpp may give.
bool comparable(const std::string& crs) { return crs.rfind("EPSG:", 0) == 0 || crs.find('[') != std::string::npos; }

std::string withoutBlanks(const std::string& s) {
  std::string out;
  for (char c : s)
    if (!std::isspace(static_cast<unsigned char>(c))) out += c;
  return out;
}

struct EpsgParts {
  int horizontal = 0, vertical = 0;
  bool fromCode = false;  // "EPSG:h[+v]" (a WKT's vertical part is not looked into)
};

// The AUTHORITY["EPSG","n"] (WKT1) or ID["EPSG",n] (WKT2) directly inside the outermost
// element: the CRS's own code, not one of its datum's or unit's.
int wktOwnCode(const std::string& wkt) {
  int depth = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < wkt.size(); ++i) {
    const char c = wkt[i];
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == '[' || c == '(') ++depth;
    if (c == ']' || c == ')') --depth;
    if (depth != 1 || (c != ',' && c != '[')) continue;
    std::size_t k = i + 1;
    while (k < wkt.size() && std::isspace(static_cast<unsigned char>(wkt[k]))) ++k;
    for (const char* key : {"AUTHORITY[", "ID["}) {
      const std::string_view rest(wkt.data() + k, wkt.size() - k);
      if (rest.rfind(key, 0) != 0) continue;
      std::size_t p = k + std::strlen(key);
      auto skip = [&](const char* chars) {
        while (p < wkt.size() && std::strchr(chars, wkt[p])) ++p;
      };
      skip(" \"");
      if (wkt.compare(p, 4, "EPSG") != 0) continue;
      p += 4;
      skip(" \",");
      return std::atoi(wkt.c_str() + p);
    }
  }
  return 0;
}

EpsgParts epsgParts(const std::string& crs) {
  EpsgParts e;
  if (crs.rfind("EPSG:", 0) == 0) {
    char* end = nullptr;
    e.horizontal = int(std::strtol(crs.c_str() + 5, &end, 10));
    if (end && *end == '+') e.vertical = int(std::strtol(end + 1, nullptr, 10));
    e.fromCode = true;
  } else {
    e.horizontal = wktOwnCode(crs);
  }
  return e;
}

std::string wktName(const std::string& wkt) {
  const auto a = wkt.find('"');
  if (a == std::string::npos) return "";
  const auto b = wkt.find('"', a + 1);
  return b == std::string::npos ? "" : wkt.substr(a + 1, b - a - 1);
}

#if defined(DC3DCD_HAVE_PROJ)
// The few PROJ calls used, looked up in libproj at run time.
struct ProjApi {
  decltype(&proj_context_create) context_create = nullptr;
  decltype(&proj_context_destroy) context_destroy = nullptr;
  decltype(&proj_log_level) log_level = nullptr;
  decltype(&proj_create) create = nullptr;
  decltype(&proj_destroy) destroy = nullptr;
  decltype(&proj_is_crs) is_crs = nullptr;
  decltype(&proj_is_equivalent_to_with_ctx) is_equivalent = nullptr;
  decltype(&proj_create_crs_to_crs_from_pj) crs_to_crs = nullptr;
  decltype(&proj_normalize_for_visualization) normalize = nullptr;
  decltype(&proj_trans_generic) trans_generic = nullptr;
  decltype(&proj_as_wkt) as_wkt = nullptr;
  decltype(&proj_context_errno) context_errno = nullptr;
  decltype(&proj_errno_string) errno_string = nullptr;
  bool loaded = false;
};

const ProjApi& proj() {
  static ProjApi api;
  static std::once_flag once;
  std::call_once(once, [] {
    void* lib = dlopen(DC3DCD_PROJ_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!lib) lib = dlopen("libproj.so", RTLD_NOW | RTLD_LOCAL);
    if (!lib) return;
    bool all = true;
    auto bind = [&](auto& fn, const char* name) {
      fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(lib, name));
      all = all && fn;
    };
    bind(api.context_create, "proj_context_create");
    bind(api.context_destroy, "proj_context_destroy");
    bind(api.log_level, "proj_log_level");
    bind(api.create, "proj_create");
    bind(api.destroy, "proj_destroy");
    bind(api.is_crs, "proj_is_crs");
    bind(api.is_equivalent, "proj_is_equivalent_to_with_ctx");
    bind(api.crs_to_crs, "proj_create_crs_to_crs_from_pj");
    bind(api.normalize, "proj_normalize_for_visualization");
    bind(api.trans_generic, "proj_trans_generic");
    bind(api.as_wkt, "proj_as_wkt");
    bind(api.context_errno, "proj_context_errno");
    bind(api.errno_string, "proj_errno_string");
    api.loaded = all;  // a libproj too old to have them all is no libproj
  });
  return api;
}

// One PROJ context per use (contexts are not shared between threads), quiet on stderr.
class ProjContext {
 public:
  ProjContext() : api_(proj()), ctx_(api_.context_create()) { api_.log_level(ctx_, PJ_LOG_NONE); }
  ~ProjContext() { api_.context_destroy(ctx_); }
  ProjContext(const ProjContext&) = delete;
  ProjContext& operator=(const ProjContext&) = delete;
  PJ_CONTEXT* get() const { return ctx_; }
  const ProjApi& api() const { return api_; }
  std::string lastError() const {
    const char* s = api_.errno_string(api_.context_errno(ctx_));
    return s ? s : "unknown PROJ error";
  }
  // A CRS object, or null when PROJ does not take the string as a CRS.
  std::shared_ptr<PJ> crs(const std::string& text) const {
    PJ* p = api_.create(ctx_, text.c_str());
    if (p && !api_.is_crs(p)) {
      api_.destroy(p);
      p = nullptr;
    }
    const ProjApi* api = &api_;
    return std::shared_ptr<PJ>(p, [api](PJ* q) {
      if (q) api->destroy(q);
    });
  }

 private:
  const ProjApi& api_;
  PJ_CONTEXT* ctx_;
};
#endif

}  // namespace

bool projAvailable() {
#if defined(DC3DCD_HAVE_PROJ)
  return proj().loaded;
#else
  return false;
#endif
}

int crsEpsgCode(const std::string& crs) { return epsgParts(crs).horizontal; }

std::string crsDisplayName(const std::string& crs) {
  if (crs.empty()) return "(none)";
  if (crs.find('[') == std::string::npos) return crs;
  const std::string name = wktName(crs);
  const int code = crsEpsgCode(crs);
  std::string s = name.empty() ? "a WKT CRS" : "'" + name + "'";
  if (code) s += " (EPSG:" + std::to_string(code) + ")";
  return s;
}

CrsComparison compareCrs(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return {CrsMatch::Unknown, "no CRS given"};
  if (a == b || withoutBlanks(a) == withoutBlanks(b)) return {CrsMatch::Same, ""};
  if (!comparable(a) || !comparable(b))
    return {CrsMatch::Unknown, "'" + (comparable(a) ? b : a) + "' cannot be compared"};
  const EpsgParts ea = epsgParts(a), eb = epsgParts(b);
  if (ea.horizontal && ea.horizontal == eb.horizontal) {
    if (ea.vertical == eb.vertical) return {CrsMatch::Same, ""};
    if (ea.fromCode && eb.fromCode && (ea.vertical == 0 || eb.vertical == 0))
      return {CrsMatch::Same, "the vertical CRS (EPSG:" + std::to_string(ea.vertical + eb.vertical) +
                                  ") is given for one epoch only: heights assumed in the same datum"};
  }
  // Two EPSG codes that differ are two CRSs; only WKT beyond its code needs PROJ.
  if (ea.horizontal && eb.horizontal && ea.horizontal != eb.horizontal)
    return {CrsMatch::Different, ""};
#if defined(DC3DCD_HAVE_PROJ)
  if (projAvailable()) {
    ProjContext ctx;
    auto pa = ctx.crs(a), pb = ctx.crs(b);
    if (!pa || !pb)
      return {CrsMatch::Unknown, "PROJ does not understand " + crsDisplayName(pa ? b : a) + " (" +
                                     ctx.lastError() + ")"};
    const bool same = ctx.api().is_equivalent(ctx.get(), pa.get(), pb.get(),
                                              PJ_COMP_EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS);
    return {same ? CrsMatch::Same : CrsMatch::Different, ""};
  }
#endif
  return {CrsMatch::Different, "without PROJ (libproj) two WKT are compared only by their text and EPSG code"};
}

void reprojectCloud(PointCloud& cloud, const std::string& from, const std::string& to,
                    const std::string& what) {
#if defined(DC3DCD_HAVE_PROJ)
  if (!projAvailable())
    throwFileError(what, "cannot reproject from " + crsDisplayName(from) + " to " + crsDisplayName(to) +
                             ": PROJ (libproj) cannot be loaded");
  ProjContext ctx;
  auto src = ctx.crs(from), dst = ctx.crs(to);
  if (!src || !dst)
    throwFileError(what, "PROJ does not understand the CRS " + crsDisplayName(src ? to : from) +
                             " (" + ctx.lastError() + ")");
  PJ* raw = ctx.api().crs_to_crs(ctx.get(), src.get(), dst.get(), nullptr, nullptr);
  PJ* op = raw ? ctx.api().normalize(ctx.get(), raw) : nullptr;  // x east / longitude first
  if (raw) ctx.api().destroy(raw);
  if (!op)
    throwFileError(what, "PROJ finds no transformation from " + crsDisplayName(from) + " to " +
                             crsDisplayName(to) + " (" + ctx.lastError() + ")");
  std::unique_ptr<PJ, void (*)(PJ*)> guard(op, [](PJ* p) { proj().destroy(p); });
  const std::size_t n = cloud.size();
  std::vector<double> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = cloud.position(i);
    x[i] = p.x(), y[i] = p.y(), z[i] = p.z();
  }
  const std::size_t s = sizeof(double);
  ctx.api().trans_generic(op, PJ_FWD, x.data(), s, n, y.data(), s, n, z.data(), s, n, nullptr, 0, 0);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q(x[i], y[i], z[i]);
    if (!q.allFinite())
      throwFileError(what, "point " + std::to_string(i) + " cannot be transformed from " +
                               crsDisplayName(from) + " to " + crsDisplayName(to));
    lo = lo.cwiseMin(q);
  }
  // A new origin near the new coordinates: float offsets stay small. Every point moved: the
  // source's integer records no longer apply.
  cloud.dropSourceGrid();
  cloud.setOrigin(n ? Eigen::Vector3d(lo.array().floor()) : Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < n; ++i) cloud.setPosition(i, Eigen::Vector3d(x[i], y[i], z[i]));
  cloud.header().crs = to;
#else
  throwFileError(what, "cannot reproject from " + crsDisplayName(from) + " to " + crsDisplayName(to) +
                           ": this build has no PROJ (install libproj-dev and rebuild)");
#endif
}

void adoptCrsOf(SourceHeader& header, const SourceHeader& from) {
  std::vector<Vlr> kept;
  for (Vlr& v : header.vlrs)
    if (v.userId != las::kProjectionUserId) kept.push_back(std::move(v));
  for (const Vlr& v : from.vlrs)
    if (v.userId == las::kProjectionUserId) kept.push_back(v);
  header.vlrs = std::move(kept);
  header.crs = from.crs;
  header.globalEncoding = std::uint16_t((header.globalEncoding & ~las::kGlobalEncodingWkt) |
                                        (from.globalEncoding & las::kGlobalEncodingWkt));
  if (from.hasScaleOffset) {  // the old offsets lie in the other CRS: far from the points now
    header.scale = from.scale;
    header.offset = from.offset;
  } else {
    header.hasScaleOffset = false;
  }
}

void reconcileEpochCrs(PointCloud& epoch1, PointCloud& epoch2, const std::string& path1,
                       const std::string& path2, bool reproject) {
  const std::string& c1 = epoch1.header().crs;
  const std::string c2 = epoch2.header().crs;
  if (c1.empty() && c2.empty()) return;  // simulated, PLY, XYZ: nothing to compare
  const CrsComparison cmp = compareCrs(c1, c2);
  const std::string both = path1 + " is in " + crsDisplayName(c1) + ", " + path2 + " in " + crsDisplayName(c2);
  if (cmp.match == CrsMatch::Same) {
    if (!cmp.note.empty()) logWarning(both + ": " + cmp.note);
    return;
  }
  if (cmp.match == CrsMatch::Unknown) {
    logWarning(both + ": " + cmp.note + "; assuming both epochs are in the same CRS");
    return;
  }
  if (!reproject)
    throw Error(both + ": the epochs must share one CRS (" +
                (projAvailable() ? std::string("--reproject transforms epoch 2 into epoch 1's CRS")
                                 : std::string("PROJ (libproj) is not available to reproject: "
                                               "convert epoch 2 first")) +
                ")" + (cmp.note.empty() ? "" : "; " + cmp.note));
  reprojectCloud(epoch2, c2, c1, path2);
  adoptCrsOf(epoch2.header(), epoch1.header());
  logInfo(path2 + ": reprojected from " + crsDisplayName(c2) + " to " + crsDisplayName(c1) +
          " (" + path1 + ")");
}

std::string wktOfCrs(const std::string& crs) {
#if defined(DC3DCD_HAVE_PROJ)
  if (crs.rfind("EPSG:", 0) != 0 || !projAvailable()) return "";
  ProjContext ctx;
  auto p = ctx.crs(crs);
  if (!p) return "";
  const char* wkt = ctx.api().as_wkt(ctx.get(), p.get(), PJ_WKT1_GDAL, nullptr);
  return wkt ? wkt : "";
#else
  (void)crs;
  return "";
#endif
}

}  // namespace dc3dcd
