// readLas: point records decoded chunk by chunk (a few MiB at a time, never the whole file in
// memory besides the cloud) straight into typed channel pointers, one tight loop per format family.
#include <omp.h>
#include <sys/mman.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <functional>
#include <unordered_map>

#include "common/error.h"
#include "common/log.h"
#include "io/las.h"
#include "io/las_format.h"
#include "io/laz_coder.h"
#include "io/laz_read.h"

namespace dc3dcd {
namespace {

using las::load;

constexpr std::size_t kChunkBytes = std::size_t(1) << 20;  // fits L2 between fread and decode

// Where decoded values go: the channels' own arrays (null when the format lacks the field).
struct Targets {
  float* xyz = nullptr;
  std::uint16_t* intensity = nullptr;
  std::uint8_t *ret = nullptr, *nret = nullptr, *cls = nullptr, *syn = nullptr, *key = nullptr,
               *wh = nullptr, *ovl = nullptr, *chan = nullptr, *dir = nullptr, *edge = nullptr,
               *user = nullptr;
  std::int8_t* angle8 = nullptr;
  std::int16_t* angle16 = nullptr;
  std::uint16_t* psid = nullptr;
  double* gps = nullptr;
  std::uint16_t *r = nullptr, *g = nullptr, *b = nullptr, *nir = nullptr;
};

// offset from the cloud origin = raw * scale + shift, with shift = LAS offset - origin.
struct Transform {
  double scale[3], shift[3];
};

struct RawBox {
  std::int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX};
  std::int32_t hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
};

// Pointers, scales and the box are copied into locals: the uint8_t stores may alias anything,
// so members read through a reference would be reloaded after every store.
template <bool Ext, bool Gps, bool Rgb, bool Nir>
void decode(const std::uint8_t* rec, std::size_t n, std::size_t stride, std::size_t first,
            const Targets& targets, const Transform& transform, RawBox& rawBox) {
  constexpr int gpsAt = Ext ? 22 : 20;
  constexpr int rgbAt = Ext ? 30 : (Gps ? 28 : 20);
  const Targets t = targets;
  const double sx = transform.scale[0], sy = transform.scale[1], sz = transform.scale[2];
  const double dx = transform.shift[0], dy = transform.shift[1], dz = transform.shift[2];
  std::int32_t lox = rawBox.lo[0], loy = rawBox.lo[1], loz = rawBox.lo[2];
  std::int32_t hix = rawBox.hi[0], hiy = rawBox.hi[1], hiz = rawBox.hi[2];
  float* xyz = t.xyz + 3 * first;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = rec + i * stride;
    const std::size_t j = first + i;
    const std::int32_t x = load<std::int32_t>(p), y = load<std::int32_t>(p + 4),
                       z = load<std::int32_t>(p + 8);
    lox = std::min(lox, x);
    hix = std::max(hix, x);
    loy = std::min(loy, y);
    hiy = std::max(hiy, y);
    loz = std::min(loz, z);
    hiz = std::max(hiz, z);
    xyz[3 * i] = float(double(x) * sx + dx);
    xyz[3 * i + 1] = float(double(y) * sy + dy);
    xyz[3 * i + 2] = float(double(z) * sz + dz);
    t.intensity[j] = load<std::uint16_t>(p + 12);
    const std::uint8_t b14 = p[14], b15 = p[15];
    if constexpr (!Ext) {
      t.ret[j] = b14 & 7;
      t.nret[j] = (b14 >> 3) & 7;
      t.dir[j] = (b14 >> 6) & 1;
      t.edge[j] = b14 >> 7;
      t.cls[j] = b15 & 31;  // bits 5-7 are flags: a class never exceeds 31 here
      t.syn[j] = (b15 >> 5) & 1;
      t.key[j] = (b15 >> 6) & 1;
      t.wh[j] = b15 >> 7;
      t.angle8[j] = std::int8_t(p[16]);
      t.user[j] = p[17];
      t.psid[j] = load<std::uint16_t>(p + 18);
    } else {
      t.ret[j] = b14 & 15;
      t.nret[j] = b14 >> 4;
      t.syn[j] = b15 & 1;
      t.key[j] = (b15 >> 1) & 1;
      t.wh[j] = (b15 >> 2) & 1;
      t.ovl[j] = (b15 >> 3) & 1;
      t.chan[j] = (b15 >> 4) & 3;
      t.dir[j] = (b15 >> 6) & 1;
      t.edge[j] = b15 >> 7;
      t.cls[j] = p[16];  // full byte: 0-255
      t.user[j] = p[17];
      t.angle16[j] = load<std::int16_t>(p + 18);
      t.psid[j] = load<std::uint16_t>(p + 20);
    }
    if constexpr (Gps) t.gps[j] = load<double>(p + gpsAt);
    if constexpr (Rgb) {
      t.r[j] = load<std::uint16_t>(p + rgbAt);
      t.g[j] = load<std::uint16_t>(p + rgbAt + 2);
      t.b[j] = load<std::uint16_t>(p + rgbAt + 4);
    }
    if constexpr (Nir) t.nir[j] = load<std::uint16_t>(p + 36);
  }
  rawBox.lo[0] = lox, rawBox.lo[1] = loy, rawBox.lo[2] = loz;
  rawBox.hi[0] = hix, rawBox.hi[1] = hiy, rawBox.hi[2] = hiz;
}

using DecodeFn = void (*)(const std::uint8_t*, std::size_t, std::size_t, std::size_t,
                          const Targets&, const Transform&, RawBox&);

DecodeFn decoderFor(const las::FormatLayout& l) {
  if (l.extended) {
    if (l.nir) return decode<true, true, true, true>;
    if (l.rgb) return decode<true, true, true, false>;
    return decode<true, true, false, false>;
  }
  if (l.gps && l.rgb) return decode<false, true, true, false>;
  if (l.gps) return decode<false, true, false, false>;
  if (l.rgb) return decode<false, false, true, false>;
  return decode<false, false, false, false>;
}

template <std::size_t S>
void copyField(const std::uint8_t* rec, std::size_t n, std::size_t stride, int at, std::byte* dst) {
  for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + i * S, rec + i * stride + at, S);
}

void decodeExtra(const std::uint8_t* rec, std::size_t n, std::size_t stride, int at,
                 std::size_t size, std::byte* dst) {
  switch (size) {
    case 1: copyField<1>(rec, n, stride, at, dst); break;
    case 2: copyField<2>(rec, n, stride, at, dst); break;
    case 4: copyField<4>(rec, n, stride, at, dst); break;
    default: copyField<8>(rec, n, stride, at, dst); break;
  }
}

template <class T>
T* channel(PointCloud& c, const char* name) {
  AttributeChannel* a = c.find(name);
  return a ? a->data<T>() : nullptr;
}

Targets targetsOf(PointCloud& c) {
  Targets t;
  t.xyz = c.positions();
  t.intensity = channel<std::uint16_t>(c, attr::Intensity);
  t.ret = channel<std::uint8_t>(c, attr::ReturnNumber);
  t.nret = channel<std::uint8_t>(c, attr::NumberOfReturns);
  t.cls = channel<std::uint8_t>(c, attr::Classification);
  t.syn = channel<std::uint8_t>(c, attr::Synthetic);
  t.key = channel<std::uint8_t>(c, attr::KeyPoint);
  t.wh = channel<std::uint8_t>(c, attr::Withheld);
  t.ovl = channel<std::uint8_t>(c, attr::Overlap);
  t.chan = channel<std::uint8_t>(c, attr::ScannerChannel);
  t.dir = channel<std::uint8_t>(c, attr::ScanDirection);
  t.edge = channel<std::uint8_t>(c, attr::EdgeOfFlightLine);
  t.user = channel<std::uint8_t>(c, attr::UserData);
  t.psid = channel<std::uint16_t>(c, attr::PointSourceId);
  t.gps = channel<double>(c, attr::GpsTime);
  t.r = channel<std::uint16_t>(c, attr::Red);
  t.g = channel<std::uint16_t>(c, attr::Green);
  t.b = channel<std::uint16_t>(c, attr::Blue);
  t.nir = channel<std::uint16_t>(c, attr::Nir);
  const AttributeChannel& angle = c.attribute(attr::ScanAngle);
  if (angle.type() == ScalarType::Int8)
    t.angle8 = c.attribute(attr::ScanAngle).data<std::int8_t>();
  else
    t.angle16 = c.attribute(attr::ScanAngle).data<std::int16_t>();
  return t;
}

// Big channels are faulted in 2 MiB pages where the kernel allows it (THP "madvise" mode): page
// faults, not decoding, dominate reading into fresh memory. Purely advisory.
void adviseHugePages(void* data, std::size_t bytes) {
  constexpr std::uintptr_t kPage = 4096;
  if (bytes < (std::size_t(4) << 20)) return;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kPage - 1) & ~(kPage - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kPage - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Channels and positions for n points: reserved, advised, then sized (zero-filled once).
void allocate(PointCloud& cloud, std::size_t n) {
  cloud.reserve(n);
  adviseHugePages(cloud.positionVector().data(), 3 * n * sizeof(float));
  for (AttributeChannel& a : cloud.attributes()) {
    a.reserve(n);
    adviseHugePages(a.bytes(), n * scalarSize(a.type()));
  }
  cloud.resize(n);
}

// An origin near the data so float offsets keep their precision: the header's min corner
// rounded down to the metre when the first point lies inside the header's box, else the first
// point itself (headers with zero or stale bounds exist, CC#1845).
Eigen::Vector3d chooseOrigin(const las::Header& h, const std::uint8_t* firstRecord) {
  const SourceHeader& s = h.source;
  const Box3d& box = h.bounds;
  if (!firstRecord) return box.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(box.min.array().floor());
  Eigen::Vector3d first;
  for (int d = 0; d < 3; ++d)
    first[d] = double(load<std::int32_t>(firstRecord + 4 * d)) * s.scale[d] + s.offset[d];
  bool inside = !box.empty();
  for (int d = 0; d < 3 && inside; ++d) {
    const double slack = 1.0 + std::fabs(s.scale[d]);
    inside = first[d] >= box.min[d] - slack && first[d] <= box.max[d] + slack;
  }
  return inside ? Eigen::Vector3d(box.min.array().floor()) : Eigen::Vector3d(first.array().floor());
}

// Positions are float32 offsets from the origin: exact on the file's integer grid only while the
// float spacing at the farthest point stays below the scale. The axes where it does not (scale
// 1e-8 over metres, int32 extremes at scale 1), for coordinates over [lo, hi]: "x to 128 (128
// steps of the scale 1)", empty when float32 holds every axis.
std::string finerThanFloat(const SourceHeader& s, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                           const Eigen::Vector3d& origin) {
  std::string finer;
  for (int d = 0; d < 3; ++d) {
    const double far = std::max(std::fabs(lo[d] - origin[d]), std::fabs(hi[d] - origin[d]));
    const double spacing = far > 0 ? std::ldexp(1.0, std::ilogb(far) - 23) : 0.0;  // float32 ulp
    if (spacing >= std::fabs(s.scale[d])) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s%c to %.3g (%.3g steps of the scale %.3g)", finer.empty() ? "" : ", ",
                    char('x' + d), spacing / 2, spacing / 2 / std::fabs(s.scale[d]), s.scale[d]);
      finer += buf;
    }
  }
  return finer;
}

// The coordinates the records span, from their integer box.
std::pair<Eigen::Vector3d, Eigen::Vector3d> extentOf(const SourceHeader& s, const RawBox& raw) {
  Eigen::Vector3d lo, hi;
  for (int d = 0; d < 3; ++d) {
    lo[d] = double(raw.lo[d]) * s.scale[d] + s.offset[d];
    hi[d] = double(raw.hi[d]) * s.scale[d] + s.offset[d];
  }
  return {lo, hi};
}

void checkHeaderBounds(const std::string& path, const las::Header& h, const RawBox& raw) {
  const SourceHeader& s = h.source;
  const auto [a, b] = extentOf(s, raw);
  Box3d points;
  points.min = a.cwiseMin(b);  // a negative scale swaps them
  points.max = a.cwiseMax(b);
  bool ok = !h.bounds.empty();
  for (int d = 0; d < 3 && ok; ++d) {
    const double tol = std::fabs(s.scale[d]) + 1e-9 * std::fabs(points.max[d]);
    ok = std::fabs(points.min[d] - h.bounds.min[d]) <= tol &&
         std::fabs(points.max[d] - h.bounds.max[d]) <= tol;
  }
  if (!ok)
    logWarning(path + ": header bounds " + h.bounds.toString() + " differ from the points' " +
               points.toString());
}

using ExtraTargets = std::vector<std::pair<std::byte*, const las::ExtraField*>>;

// Each extra field's channel. A record may carry up to 65 k undocumented extra bytes, one channel
// each: a name search per field would be quadratic (minutes; a fuzzer's timeout).
ExtraTargets extraTargets(PointCloud& cloud, const las::Header& h) {
  std::unordered_map<std::string, AttributeChannel*> byName;
  for (AttributeChannel& a : cloud.attributes()) byName.emplace(a.name(), &a);
  ExtraTargets out;
  for (const las::ExtraField& e : h.extras) out.push_back({byName.at(e.info.name)->bytes(), &e});
  return out;
}

// Record bytes -> channels for points [first, first + n): the typed fields, the extra bytes, and
// the integer X, Y, Z where the cloud keeps them (SourceGrid). Without decodeChunk only those.
struct RecordSink {
  DecodeFn decodeChunk = nullptr;
  Targets targets;
  Transform transform;
  ExtraTargets extras;
  std::size_t stride = 0;
  std::int32_t* grid = nullptr;
  std::size_t base = 0;  // the index of the targets' first point in the file (scanLas: its block's)

  void operator()(const std::uint8_t* rec, std::size_t n, std::size_t first, RawBox& raw) const {
    first -= base;
    if (decodeChunk) decodeChunk(rec, n, stride, first, targets, transform, raw);
    for (auto& [dst, e] : extras) {
      const std::size_t size = scalarSize(e->info.type);
      decodeExtra(rec, n, stride, e->byteOffset, size, dst + first * size);
    }
    if (grid)
      for (std::size_t i = 0; i < n; ++i) std::memcpy(grid + 3 * (first + i), rec + i * stride, 12);
  }
};

// Where the records go, a block of consecutive points at a time: readLas's one cloud (every block
// into it), or scanLas's cloud of one block, handed on once decoded.
class Blocks {
 public:
  explicit Blocks(std::size_t stride) : stride(stride) {}
  virtual ~Blocks() = default;
  // The sink for points [first, first + n), valid until end().
  virtual const RecordSink& begin(std::size_t first, std::size_t n) = 0;
  virtual void end() {}
  // False: the block is skipped (not read where the format allows, never handed on).
  virtual bool wanted(std::size_t /*first*/, std::size_t /*n*/) { return true; }
  const std::size_t stride;
};

class IntoOneCloud : public Blocks {
 public:
  explicit IntoOneCloud(const RecordSink& sink) : Blocks(sink.stride), sink_(sink) {}
  const RecordSink& begin(std::size_t, std::size_t) override { return sink_; }

 private:
  const RecordSink& sink_;
};

void mergeBox(RawBox& into, const RawBox& b) {
  for (int d = 0; d < 3; ++d) {
    into.lo[d] = std::min(into.lo[d], b.lo[d]);
    into.hi[d] = std::max(into.hi[d], b.hi[d]);
  }
}

std::string chunkWhere(const laz::Chunk& c, std::size_t i) {
  return "LAZ chunk " + std::to_string(i) + " (points " + std::to_string(c.first) + " to " +
         std::to_string(c.first + c.points - 1) + ", from byte " + std::to_string(c.offset) + ")";
}

// A chunk table gives every chunk's place: chunks are read in order (one FILE*) and decoded in
// parallel, a batch at a time so that memory stays a few chunks per thread and cancelling works.
void readChunksByTable(const std::string& path, las::InputFile& file, const laz::ChunkPlan& plan,
                       Blocks& blocks, RawBox& raw, Progress& progress) {
  const std::size_t count = plan.chunks.size();
  const std::size_t threads = std::size_t(std::max(1, omp_get_max_threads()));
  const std::size_t batch = 2 * threads;
  const std::uint64_t total = plan.chunks.back().first + plan.chunks.back().points;
  for (std::size_t b0 = 0; b0 < count; b0 += batch) {
    progress.checkCancel();
    const std::size_t b1 = std::min(count, b0 + batch);
    const std::size_t first = std::size_t(plan.chunks[b0].first);
    const std::size_t points = std::size_t(plan.chunks[b1 - 1].first + plan.chunks[b1 - 1].points) - first;
    if (!blocks.wanted(first, points)) continue;
    const RecordSink& sink = blocks.begin(first, points);
    std::vector<std::string> errors(b1 - b0);
    std::vector<RawBox> boxes(b1 - b0);
#pragma omp parallel
    {
      std::unique_ptr<laz::ChunkDecoder> dec;
      std::vector<std::uint8_t> in, out;
#pragma omp for schedule(dynamic, 1)
      for (std::size_t i = b0; i < b1; ++i) {
        const laz::Chunk& c = plan.chunks[i];
        try {
          if (!dec) dec = laz::makeDecoder(plan.vlr, int(sink.stride));
          in.resize(std::size_t(c.bytes));
#pragma omp critical(dc3dcd_laz_file)
          file.readAt(c.offset, in.data(), in.size());
          out.resize(std::size_t(c.points) * sink.stride);
          const std::size_t used = dec->decode(in.data(), in.size(), std::size_t(c.points), out.data());
          if (used != in.size())
            throw laz::CorruptData("the chunk table gives " + std::to_string(in.size()) +
                                   " bytes, its compressed points end after " + std::to_string(used));
          sink(out.data(), std::size_t(c.points), std::size_t(c.first), boxes[i - b0]);
        } catch (const std::exception& e) {
          errors[i - b0] = e.what();
        }
      }
    }
    for (std::size_t i = b0; i < b1; ++i) {
      if (!errors[i - b0].empty())
        throwFileError(path, chunkWhere(plan.chunks[i], i) + ": " + errors[i - b0] +
                                 " (corrupt LAZ data)");
      mergeBox(raw, boxes[i - b0]);
    }
    blocks.end();
    const laz::Chunk& last = plan.chunks[b1 - 1];
    progress.report(double(last.first + last.points) / double(total), "reading " + path);
  }
}

// Without a chunk table each chunk starts where the previous one's stream ended. A file cut short
// keeps the chunks before the cut (with a warning); a chunk whose data is impossible is an error,
// as with a table. Returns the number of points decoded.
std::size_t readChunksInSequence(const std::string& path, las::InputFile& file,
                                 const laz::ChunkPlan& plan, Blocks& blocks, RawBox& raw,
                                 Progress& progress) {
  const std::size_t stride = blocks.stride;
  auto dec = laz::makeDecoder(plan.vlr, int(stride));
  std::vector<std::uint8_t> in, out;
  std::uint64_t offset = plan.chunks.front().offset;
  for (std::size_t i = 0; i < plan.chunks.size(); ++i) {
    progress.checkCancel();
    laz::Chunk c = plan.chunks[i];
    c.offset = offset;
    const std::uint64_t most = laz::maxChunkBytes(c.points, int(stride));
    const std::uint64_t window = std::min(most, plan.dataEnd > offset ? plan.dataEnd - offset : 0);
    in.resize(std::size_t(window));
    if (window) file.readAt(offset, in.data(), in.size());
    out.resize(std::size_t(c.points) * stride);
    try {
      const std::size_t used = dec->decode(in.data(), in.size(), std::size_t(c.points), out.data());
      if (used > in.size()) throw laz::CorruptData("the file ends inside the chunk", true);
      offset += used;
    } catch (const laz::CorruptData& e) {
      if (!e.truncated || window == most)
        throwFileError(path, chunkWhere(c, i) + " (read in sequence: no chunk table): " + e.what() +
                                 " (corrupt LAZ data)");
      logWarning(path + ": " + chunkWhere(c, i) + ": " + e.what() + "; kept the " +
                 std::to_string(c.first) + " points before it");
      return std::size_t(c.first);
    }
    if (blocks.wanted(std::size_t(c.first), std::size_t(c.points))) {  // decoded anyway: the next chunk starts where it ends
      blocks.begin(std::size_t(c.first), std::size_t(c.points))(out.data(), std::size_t(c.points), std::size_t(c.first), raw);
      blocks.end();
    }
    progress.report(double(i + 1) / double(plan.chunks.size()), "reading " + path);
  }
  return plan.chunks.empty() ? 0 : std::size_t(plan.chunks.back().first + plan.chunks.back().points);
}

// Uncompressed records, a megabyte at a time. Returns the number of points read.
std::size_t readRecords(const std::string& path, las::InputFile& file, const las::Header& h,
                        Blocks& blocks, RawBox& raw, Progress& progress) {
  const std::size_t n = std::size_t(h.pointCount), stride = blocks.stride;
  const std::size_t perChunk = std::max<std::size_t>(1, kChunkBytes / stride);
  std::vector<std::uint8_t> buffer(std::min(n, perChunk) * stride);
  bool inSequence = false;  // the file is where this block starts
  for (std::size_t first = 0; first < n; first += perChunk) {
    progress.checkCancel();
    const std::size_t m = std::min(perChunk, n - first);
    if (!blocks.wanted(first, m)) {
      inSequence = false;
      continue;
    }
    if (!inSequence)
      file.readAt(h.offsetToPoints + std::uint64_t(first) * stride, buffer.data(), m * stride);
    else
      file.readNext(buffer.data(), m * stride);
    inSequence = true;
    blocks.begin(first, m)(buffer.data(), m, first, raw);
    blocks.end();
    progress.report(double(first + m) / double(n), "reading " + path);
  }
  return n;
}

// LAZ records, chunk by chunk. Returns the number of points read (fewer when the file is cut short).
std::size_t readLazRecords(const std::string& path, las::InputFile& file, const laz::ChunkPlan& plan,
                           Blocks& blocks, RawBox& raw, Progress& progress) {
  if (plan.sequential) return readChunksInSequence(path, file, plan, blocks, raw, progress);
  readChunksByTable(path, file, plan, blocks, raw, progress);
  return std::size_t(plan.chunks.back().first + plan.chunks.back().points);
}

// A LAS/LAZ file opened for its records: header, LAZ chunks, the empty cloud of its channels
// (origin as readLas chooses it from the header and the first record) and the sink into it.
struct OpenedLas {
  las::InputFile file;
  las::Header h;
  laz::ChunkPlan plan;
  std::size_t n = 0;  // records to read
  PointCloud cloud;   // channels and origin, no points
  RecordSink sink;    // stride, decoder and transform (targets: set once the cloud is sized)

  OpenedLas(const std::string& path, bool warn) : file(path), h(las::readHeader(path, file, true)) {
    if (h.compressed) plan = laz::planChunks(path, file, h);
    if (warn)
      for (const std::string& w : h.warnings) logWarning(path + ": " + w);
    const las::FormatLayout layout = las::layoutOf(h.source.pointFormat);
    const SourceHeader& s = h.source;
    n = h.compressed && plan.chunks.empty() ? 0 : std::size_t(h.pointCount);
    cloud.header() = s;
    std::vector<AttributeInfo> channels = las::standardAttributes(layout);
    for (const las::ExtraField& e : h.extras) channels.push_back(e.info);
    cloud.addAttributes(channels);
    sink.stride = std::size_t(s.pointRecordLength);
    sink.decodeChunk = decoderFor(layout);
    if (n == 0) {
      cloud.setOrigin(chooseOrigin(h, nullptr));
      return;
    }
    // The origin comes from the first record (every LAZ chunk starts with its first point raw).
    const std::uint64_t firstAt = h.compressed ? plan.chunks.front().offset : h.offsetToPoints;
    std::vector<std::uint8_t> first(sink.stride);
    if (firstAt + sink.stride > file.size())
      throwFileError(path, std::string(h.compressed ? "LAZ " : "") + "point data truncated inside the first point");
    file.readAt(firstAt, first.data(), first.size());
    cloud.setOrigin(chooseOrigin(h, first.data()));
    for (int d = 0; d < 3; ++d) {
      sink.transform.scale[d] = s.scale[d];
      sink.transform.shift[d] = s.offset[d] - cloud.origin()[d];
    }
  }

  std::size_t read(Blocks& blocks, RawBox& box, const std::string& path, Progress& progress) {
    return h.compressed ? readLazRecords(path, file, plan, blocks, box, progress)
                        : readRecords(path, file, h, blocks, box, progress);
  }
};

// scanLas's blocks: one cloud of the file's channels, resized to each block, handed to `visit`.
class BlockClouds : public Blocks {
 public:
  BlockClouds(OpenedLas& las, const std::function<void(PointCloud&)>& visit, const BlockFilter& wanted)
      : Blocks(las.sink.stride), las_(las), visit_(visit), wanted_(wanted), block_(las.cloud), sink_(las.sink) {}
  bool wanted(std::size_t first, std::size_t n) override { return !wanted_ || wanted_(first, n); }
  const RecordSink& begin(std::size_t first, std::size_t n) override {
    block_.resize(n);
    block_.setOrigin(las_.cloud.origin());  // visit may have rebased it
    sink_.targets = targetsOf(block_);
    sink_.extras = extraTargets(block_, las_.h);
    sink_.base = first;
    return sink_;
  }
  void end() override { visit_(block_); }

 private:
  OpenedLas& las_;
  const std::function<void(PointCloud&)>& visit_;
  const BlockFilter& wanted_;
  PointCloud block_;
  RecordSink sink_;
};

}  // namespace

void scanLas(const std::string& path, const std::function<void(PointCloud&)>& visit, Progress& progress, bool warn,
             const BlockFilter& wanted) {
  OpenedLas las(path, warn);
  if (las.n == 0) return;
  const SourceHeader& s = las.h.source;
  const auto refuseFinerGrid = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const std::string finer = finerThanFloat(s, lo, hi, las.cloud.origin());
    if (!finer.empty())
      throwFileError(path, "coordinates finer than float32 offsets from the origin can hold (" + finer +
                               "): a streamed read does not keep the X, Y, Z records; read the file whole");
  };
  if (!las.h.bounds.empty()) refuseFinerGrid(las.h.bounds.min, las.h.bounds.max);
  BlockClouds blocks(las, visit, wanted);
  RawBox raw;
  if (las.read(blocks, raw, path, progress) == 0 || raw.lo[0] > raw.hi[0]) return;  // none read or none wanted
  if (warn) checkHeaderBounds(path, las.h, raw);
  const auto [lo, hi] = extentOf(s, raw);
  refuseFinerGrid(lo, hi);  // a header box wider than the points hid it: readLas would read them again
}

PointCloud readLas(const std::string& path, Progress& progress) {
  OpenedLas las(path, true);
  const std::size_t n = las.n;
  PointCloud cloud = std::move(las.cloud);
  const las::Header& h = las.h;
  const SourceHeader& s = h.source;
  allocate(cloud, n);
  if (n == 0) return cloud;
  RecordSink& sink = las.sink;
  sink.targets = targetsOf(cloud);
  sink.extras = extraTargets(cloud, h);
  // A grid finer than float32 holds, by the header's bounds: keep the integer records as well.
  if (!h.bounds.empty() && !finerThanFloat(s, h.bounds.min, h.bounds.max, cloud.origin()).empty())
    sink.grid = cloud.keepSourceGrid(s.scale, s.offset);
  RawBox raw;
  const auto read = [&](const RecordSink& into, RawBox& box) {
    IntoOneCloud blocks(into);
    return las.read(blocks, box, path, progress);
  };
  const std::size_t got = read(sink, raw);
  if (got < n) cloud.resize(got);
  if (got == 0) return cloud;
  checkHeaderBounds(path, h, raw);
  const auto [lo, hi] = extentOf(s, raw);
  std::string finer = finerThanFloat(s, lo, hi, cloud.origin());
  const Eigen::Vector3d nearPoints = lo.cwiseMin(hi).array().floor();
  if (!finer.empty() && nearPoints != cloud.origin()) {
    // A header box wider than the points put the origin far from them (the warning above), and
    // float offsets from there lost what the grid holds: read the points again from their corner.
    cloud.setOrigin(nearPoints);
    for (int d = 0; d < 3; ++d) sink.transform.shift[d] = s.offset[d] - nearPoints[d];
    finer = finerThanFloat(s, lo, hi, nearPoints);
    sink.grid = finer.empty() ? nullptr : cloud.keepSourceGrid(s.scale, s.offset);
    RawBox again;
    read(sink, again);
  }
  if (finer.empty()) {
    cloud.dropSourceGrid();  // the header's bounds were wider than the points
    return cloud;
  }
  if (cloud.sourceGrid().empty()) {  // the header's bounds hid it: read the records' X, Y, Z again
    RecordSink xyz;
    xyz.stride = sink.stride;
    xyz.grid = cloud.keepSourceGrid(s.scale, s.offset);
    RawBox again;
    read(xyz, again);
  }
  logWarning(path + ": coordinates finer than float32 offsets from the origin can hold: positions kept to " + finer +
             "; the X, Y, Z records are kept too, so LAS/LAZ written at the same scale and offset keep them "
             "exactly for every point not moved (other formats and computations get the rounded positions)");
  return cloud;
}

}  // namespace dc3dcd
