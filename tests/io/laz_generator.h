// A seeded generator of LAS point records for differential testing of the LAZ codec (point
// formats 0-3 and 6-8, with and without extra bytes), and the LAZ file our writer makes of them.
// Each field draws its values from one of several regimes, switching regime in runs, so that one
// file mixes what the codec's contexts must survive: int32 extremes (corrections that wrap at 32
// bits), constant runs, small and huge random walks (huge steps = tiny scales), GPS times that
// repeat, step, jump and interleave (the four time sequences), every return number / number of
// returns pair and scanner channel, classification and flag bytes, RGB changing in one byte only,
// NIR, user data, point source, extra bytes. The same seed gives the same file.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common/rng.h"
#include "io/las_format.h"
#include "io/laz_format.h"
#include "io/laz_write.h"

namespace laztest {

struct GeneratedLas {
  std::uint64_t seed = 0;
  int pointFormat = 0, recordLength = 0, extraBytes = 0;
  std::uint32_t chunkSize = dc3dcd::laz::kDefaultChunkSize;
  double scale[3] = {0.01, 0.01, 0.01}, offset[3] = {0, 0, 0};
  std::size_t points = 0;
  std::vector<std::uint8_t> records;  // points * recordLength bytes, LAS layout
};

namespace gen {

using dc3dcd::Rng;
using dc3dcd::uniformIndex;

inline std::uint64_t pick(Rng& rng, std::uint64_t n) { return uniformIndex(rng, n); }

// A value stream that changes regime every `run` values (a run of 1 to ~300).
class Field {
 public:
  Field(Rng& rng, int regimes) : rng_(rng), regimes_(regimes) { next(); }
  // The regime for the next value; true when it just changed.
  int regime() {
    if (left_-- == 0) next();
    return regime_;
  }

 private:
  void next() {
    regime_ = int(pick(rng_, std::uint64_t(regimes_)));
    left_ = pick(rng_, 4) == 0 ? pick(rng_, 4) : 1 + pick(rng_, 300);
  }
  Rng& rng_;
  int regimes_, regime_ = 0;
  std::uint64_t left_ = 0;
};

inline std::int32_t extremeInt32(Rng& rng) {
  const std::int64_t near[] = {INT32_MIN, INT32_MAX, 0, -1, 1, INT32_MIN / 2, INT32_MAX / 2};
  const std::int64_t v = near[pick(rng, 7)] + std::int64_t(pick(rng, 17)) - 8;
  return std::int32_t(std::min<std::int64_t>(INT32_MAX, std::max<std::int64_t>(INT32_MIN, v)));
}

// One coordinate: walks (small, large, 32-bit wrapping), extremes, constants, uniform noise.
inline std::int32_t nextCoordinate(Rng& rng, int regime, std::int32_t last) {
  const auto walk = [&](int bits) {
    const std::int64_t step = std::int64_t(pick(rng, std::uint64_t(1) << bits)) - (std::int64_t(1) << (bits - 1));
    return std::int32_t(std::uint32_t(last) + std::uint32_t(std::int32_t(step)));
  };
  switch (regime) {
    case 0: return walk(4);
    case 1: return walk(12);
    case 2: return walk(24);   // scale 1e-7 over metres
    case 3: return walk(31);   // wraps around 2^32
    case 4: return extremeInt32(rng);
    case 5: return last;       // constant run
    default: return std::int32_t(std::uint32_t(rng()));
  }
}

inline double asDouble(std::uint64_t bits) {
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}
inline std::uint64_t bitsOf(double d) {
  std::uint64_t b;
  std::memcpy(&b, &d, 8);
  return b;
}

// GPS time as the 64-bit pattern LAZ codes: steps, repeats, jumps, interleaved sequences,
// arbitrary bit patterns (NaN, -0.0, denormals).
class GpsTime {
 public:
  explicit GpsTime(Rng& rng) : rng_(rng), field_(rng, 8) {
    for (double& s : seq_) s = 1e5 + double(pick(rng, 1000000)) * 0.37;
    step_ = 1e-5 * double(1 + pick(rng, 1000));
  }
  std::uint64_t next() {
    switch (field_.regime()) {
      case 0: seq_[cur_] += step_; break;                               // regular pulses
      case 1: break;                                                    // repeat (returns of a pulse)
      case 2: seq_[cur_] += step_ * double(1 + pick(rng_, 600)); break; // skipped pulses
      case 3: cur_ = int(pick(rng_, 4)); seq_[cur_] += step_; break;    // interleaved sequences
      case 4: seq_[cur_] += double(pick(rng_, 1u << 20)) * 1e3; break;  // a jump (new sequence)
      case 5: seq_[cur_] -= step_ * double(1 + pick(rng_, 20)); break;  // backwards
      case 6: return pick(rng_, 2) ? bitsOf(pick(rng_, 2) ? 0.0 : -0.0) : rng_();  // raw patterns
      default: seq_[cur_] = asDouble(bitsOf(seq_[cur_]) + pick(rng_, 1u << 16)); break;  // ulp walk
    }
    return bitsOf(seq_[cur_]);
  }

 private:
  Rng& rng_;
  Field field_;
  double seq_[4];
  double step_;
  int cur_ = 0;
};

// A 16-bit channel value (intensity, RGB, NIR): constant, random, small walk, one byte only.
inline std::uint16_t next16(Rng& rng, int regime, std::uint16_t last) {
  switch (regime) {
    case 0: return last;
    case 1: return std::uint16_t(rng());
    case 2: return std::uint16_t(last + std::uint16_t(pick(rng, 9)) - 4);
    case 3: return std::uint16_t((last & 0xFF00) | std::uint16_t(pick(rng, 256)));         // low byte
    case 4: return std::uint16_t((last & 0x00FF) | std::uint16_t(pick(rng, 256) << 8));    // high byte
    default: return std::uint16_t(pick(rng, 256));                                           // 8-bit
  }
}

}  // namespace gen

inline GeneratedLas generateLas(std::uint64_t seed, std::size_t maxPoints = 3000) {
  using namespace gen;
  using dc3dcd::las::store;
  Rng rng(dc3dcd::deriveSeed(seed, 0x1A2));
  GeneratedLas g;
  g.seed = seed;
  const int formats[] = {0, 1, 2, 3, 6, 7, 8};
  g.pointFormat = formats[pick(rng, 7)];
  g.extraBytes = pick(rng, 3) == 0 ? 0 : int(1 + pick(rng, 12));
  const int base = dc3dcd::las::layoutOf(g.pointFormat).size;
  g.recordLength = base + g.extraBytes;
  const std::uint32_t chunks[] = {dc3dcd::laz::kDefaultChunkSize, 1, 2, 7, 100, 1000, dc3dcd::laz::kVariableChunkSize};
  g.chunkSize = chunks[pick(rng, 7)];
  const double scales[] = {1e-9, 1.8e-9, 1e-8, 1e-7, 1.16e-6, 1e-3, 0.01, 1.0, 1000.0};
  for (int d = 0; d < 3; ++d) {
    g.scale[d] = scales[pick(rng, 9)];
    g.offset[d] = pick(rng, 2) ? 0.0 : double(pick(rng, 10000000)) - 5e6;
  }
  g.points = pick(rng, 10) == 0 ? pick(rng, 3) : 1 + pick(rng, maxPoints);
  // Tiny chunks test the chunk boundaries; each costs a codec start, so they come with few points.
  // kVariableChunkSize: chunks of 1 to 600 points, listed with their counts in the chunk table.
  if (g.chunkSize < 100) g.points = std::min<std::size_t>(g.points, 40 * std::size_t(g.chunkSize));
  g.records.assign(g.points * std::size_t(g.recordLength), 0);

  const bool v14 = g.pointFormat >= 6;
  const bool gps = g.pointFormat == 1 || g.pointFormat == 3 || v14;
  const bool rgb = g.pointFormat == 2 || g.pointFormat == 3 || g.pointFormat >= 7;
  const int gpsAt = v14 ? 22 : 20, rgbAt = v14 ? 30 : g.pointFormat == 3 ? 28 : 20;
  Field xyz[3] = {Field(rng, 7), Field(rng, 7), Field(rng, 7)};
  Field intensity(rng, 6), returns(rng, 4), channel(rng, 4), classes(rng, 4), flags(rng, 3), angle(rng, 4),
      user(rng, 3), source(rng, 3), colour(rng, 7), nir(rng, 6), extra(rng, 4);
  GpsTime time(rng);
  std::uint8_t prev[512] = {};
  std::uint16_t rgbLast[4] = {};
  int pulseR = 1, pulseN = 1;
  std::uint32_t ch = std::uint32_t(pick(rng, 4));
  for (std::size_t i = 0; i < g.points; ++i) {
    std::uint8_t* p = g.records.data() + i * std::size_t(g.recordLength);
    for (int d = 0; d < 3; ++d) {
      std::int32_t last;
      std::memcpy(&last, prev + 4 * d, 4);
      store<std::int32_t>(p + 4 * d, nextCoordinate(rng, xyz[d].regime(), last));
    }
    std::uint16_t lastIntensity;
    std::memcpy(&lastIntensity, prev + 12, 2);
    store<std::uint16_t>(p + 12, next16(rng, intensity.regime(), lastIntensity));
    // Returns: a pulse's returns in order, any pair at random, or unchanged.
    const int maxReturns = v14 ? 15 : 7;
    int r, n;
    switch (returns.regime()) {
      case 0:
        if (pulseR >= pulseN) pulseN = 1 + int(pick(rng, std::uint64_t(maxReturns))), pulseR = 0;
        r = ++pulseR, n = pulseN;
        break;
      case 1: r = int(pick(rng, std::uint64_t(maxReturns + 1))), n = int(pick(rng, std::uint64_t(maxReturns + 1))); break;
      case 2: r = pulseR, n = pulseN; break;
      default: r = 1, n = 1; break;
    }
    switch (channel.regime()) {
      case 0: break;
      case 1: ch = std::uint32_t(pick(rng, 4)); break;
      case 2: ch = (ch + 1) & 3; break;
      default: ch = 0; break;
    }
    const int fr = flags.regime(), cr = classes.regime();
    const std::uint8_t flagBits = fr == 0 ? prev[v14 ? 15 : 14] : fr == 1 ? std::uint8_t(rng()) : std::uint8_t(pick(rng, 4) << 6);
    const std::uint8_t cls = cr == 0 ? prev[v14 ? 16 : 15] : cr == 1 ? std::uint8_t(rng()) : cr == 2 ? std::uint8_t(pick(rng, 32)) : std::uint8_t(2);
    if (v14) {
      p[14] = std::uint8_t(r | (n << 4));
      p[15] = std::uint8_t((flagBits & 0xCF) | (ch << 4));
      p[16] = cls;
    } else {
      p[14] = std::uint8_t((r & 7) | ((n & 7) << 3) | (flagBits & 0xC0));
      p[15] = cls;
    }
    const int ar = angle.regime();
    if (v14) {
      std::int16_t last;
      std::memcpy(&last, prev + 18, 2);
      const std::int16_t v = ar == 0 ? last : ar == 1 ? std::int16_t(rng()) : ar == 2 ? std::int16_t(last + int(pick(rng, 7)) - 3)
                                                                        : std::int16_t(pick(rng, 2) ? INT16_MIN : INT16_MAX);
      store<std::int16_t>(p + 18, v);
    } else {
      p[16] = ar == 0 ? prev[16] : ar == 1 ? std::uint8_t(rng()) : std::uint8_t(prev[16] + pick(rng, 5) - 2);
    }
    const int ur = user.regime(), sr = source.regime();
    p[v14 ? 17 : 17] = ur == 0 ? prev[17] : ur == 1 ? std::uint8_t(rng()) : std::uint8_t(pick(rng, 4));
    std::uint16_t lastSource;
    std::memcpy(&lastSource, prev + (v14 ? 20 : 18), 2);
    store<std::uint16_t>(p + (v14 ? 20 : 18), sr == 0 ? lastSource : sr == 1 ? std::uint16_t(rng()) : std::uint16_t(lastSource + 1));
    if (gps) store<std::uint64_t>(p + gpsAt, time.next());
    if (rgb) {
      const int cr2 = colour.regime();
      if (cr2 == 6) {  // gray
        rgbLast[0] = rgbLast[1] = rgbLast[2] = std::uint16_t(rng());
      } else if (cr2 == 5) {  // one of the six bytes only
        const int b = int(pick(rng, 6));
        std::uint8_t* bytes = reinterpret_cast<std::uint8_t*>(rgbLast);
        bytes[b] = std::uint8_t(rng());
      } else {
        for (int c = 0; c < 3; ++c) rgbLast[c] = next16(rng, cr2, rgbLast[c]);
      }
      std::memcpy(p + rgbAt, rgbLast, 6);
      if (g.pointFormat == 8) {
        rgbLast[3] = next16(rng, nir.regime(), rgbLast[3]);
        store<std::uint16_t>(p + 36, rgbLast[3]);
      }
    }
    for (int b = 0; b < g.extraBytes; ++b) {
      const int er = extra.regime();
      const std::uint8_t last = prev[base + b];
      p[base + b] = er == 0 ? last : er == 1 ? std::uint8_t(rng()) : er == 2 ? std::uint8_t(last + 1) : std::uint8_t(b * 17);
    }
    std::memcpy(prev, p, std::size_t(g.recordLength));
  }
  return g;
}

// The file as LAS 1.2 (formats 0-3) or 1.4 (6-8): the header, the laszip VLR when `compressed`,
// then the records raw or as our writer's LAZ chunks. Bounds are the records'.
inline std::vector<std::uint8_t> lasFileOf(const GeneratedLas& g, bool compressed) {
  using dc3dcd::las::store;
  const bool v14 = g.pointFormat >= 6;
  const std::size_t headerSize = v14 ? 375 : 227;
  std::vector<std::uint8_t> vlr;
  if (compressed) {
    dc3dcd::laz::LaszipVlr v = dc3dcd::laz::writerVlr(g.pointFormat, g.recordLength);
    v.chunkSize = g.chunkSize;
    const std::vector<std::uint8_t> payload = dc3dcd::laz::serializeVlr(v);
    vlr.assign(54, 0);
    std::memcpy(&vlr[2], dc3dcd::laz::kVlrUserId, std::strlen(dc3dcd::laz::kVlrUserId));
    store<std::uint16_t>(&vlr[18], dc3dcd::laz::kVlrRecordId);
    store<std::uint16_t>(&vlr[20], std::uint16_t(payload.size()));
    vlr.insert(vlr.end(), payload.begin(), payload.end());
  }
  std::vector<std::uint8_t> h(headerSize, 0);
  std::memcpy(&h[0], "LASF", 4);
  h[24] = 1;
  h[25] = v14 ? 4 : 2;
  std::memcpy(&h[26], "dc3dcd laz_generator", 20);
  store<std::uint16_t>(&h[94], std::uint16_t(headerSize));
  store<std::uint32_t>(&h[96], std::uint32_t(headerSize + vlr.size()));
  store<std::uint32_t>(&h[100], compressed ? 1u : 0u);
  h[104] = std::uint8_t(g.pointFormat | (compressed ? 0x80 : 0));
  store<std::uint16_t>(&h[105], std::uint16_t(g.recordLength));
  store<std::uint32_t>(&h[107], std::uint32_t(g.points));
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    std::int64_t a = INT64_MAX, b = INT64_MIN;
    for (std::size_t i = 0; i < g.points; ++i) {
      std::int32_t v;
      std::memcpy(&v, g.records.data() + i * std::size_t(g.recordLength) + 4 * d, 4);
      a = std::min<std::int64_t>(a, v);
      b = std::max<std::int64_t>(b, v);
    }
    lo[d] = g.points ? double(a) * g.scale[d] + g.offset[d] : 0;
    hi[d] = g.points ? double(b) * g.scale[d] + g.offset[d] : 0;
    store<double>(&h[131 + 8 * d], g.scale[d]);
    store<double>(&h[155 + 8 * d], g.offset[d]);
  }
  for (int d = 0; d < 3; ++d) {
    store<double>(&h[179 + 16 * d], hi[d]);
    store<double>(&h[187 + 16 * d], lo[d]);
  }
  if (v14) store<std::uint64_t>(&h[247], g.points);
  std::vector<std::uint8_t> file = h;
  file.insert(file.end(), vlr.begin(), vlr.end());
  if (!compressed) {
    file.insert(file.end(), g.records.begin(), g.records.end());
    return file;
  }
  std::ostringstream out(std::ios::binary);
  out.write(reinterpret_cast<const char*>(file.data()), std::streamsize(file.size()));
  dc3dcd::laz::LaszipVlr v = dc3dcd::laz::writerVlr(g.pointFormat, g.recordLength);
  v.chunkSize = g.chunkSize;
  dc3dcd::laz::ChunkWriter w(out, v, g.recordLength);
  if (g.chunkSize == dc3dcd::laz::kVariableChunkSize) {
    // Chunks of 1 to 600 points, drawn from the seed (as a COPC writer's octree nodes).
    dc3dcd::Rng rng(dc3dcd::deriveSeed(g.seed, 0xC4));
    for (std::size_t first = 0; first < g.points;) {
      const std::size_t m = std::min<std::size_t>(g.points - first, 1 + gen::pick(rng, 600));
      w.writeChunk(g.records.data() + first * std::size_t(g.recordLength), m);
      first += m;
    }
  } else {
    w.write(g.records.data(), g.points);
  }
  w.finish();
  const std::string s = out.str();
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

// Grids finer than float32 offsets from the origin hold (the files): each file made by
// fineGridLas spans int32's range on every axis, so a cloud's floats cannot hold any of them.
struct FineGrid {
  const char* name;
  double scale, offset;
};
inline const FineGrid kFineGrids[] = {{"int32 extremes at scale 1", 1.0, 0.0},
                                      {"scale 1e-7", 1e-7, 500000.0},
                                      {"scale 1e-8", 1e-8, 4800000.0},
                                      {"scale 1.8e-9", 1.8e-9, 100.0}};

// A generated file of point format `pf` on `grid`: its first two points at the int32 limits on
// every axis, every fourth one near them, the others the generator's (walks, wraps, constants,
// noise). The same seed gives the same file.
inline GeneratedLas fineGridLas(int pf, const FineGrid& grid, std::uint64_t seed, std::size_t maxPoints = 600) {
  GeneratedLas g;
  for (std::uint64_t s = 1000 * seed;; ++s) {
    g = generateLas(s, maxPoints);
    if (g.pointFormat == pf && g.points >= 20) break;
  }
  for (int d = 0; d < 3; ++d) g.scale[d] = grid.scale, g.offset[d] = grid.offset;
  dc3dcd::Rng rng(dc3dcd::deriveSeed(seed, 0xF1));
  for (std::size_t i = 0; i < g.points; ++i)
    for (int d = 0; d < 3; ++d) {
      std::uint8_t* p = g.records.data() + i * std::size_t(g.recordLength) + 4 * d;
      std::int32_t v;
      std::memcpy(&v, p, 4);
      if (i < 2) v = i == 0 ? INT32_MIN + 3 : INT32_MAX - 5;
      else if (i % 4 == 0) v = gen::extremeInt32(rng);
      std::memcpy(p, &v, 4);
    }
  return g;
}

}  // namespace laztest
