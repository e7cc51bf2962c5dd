// LASzip v2 item codecs (see laz_items.h). Decoder and encoder of each item sit side by side so
// that their context choices can be compared line by line.
#include "io/laz_items.h"

#include <cmath>
#include <cstring>

#include "io/las_format.h"

namespace dc3dcd::laz {

const std::uint8_t kNumberReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},   {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},     {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},     {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14},  {8, 9, 10, 11, 12, 13, 14, 15}};
const std::uint8_t kNumberReturnLevel[8][8] = {
    {0, 1, 2, 3, 4, 5, 6, 7}, {1, 0, 1, 2, 3, 4, 5, 6}, {2, 1, 0, 1, 2, 3, 4, 5},
    {3, 2, 1, 0, 1, 2, 3, 4}, {4, 3, 2, 1, 0, 1, 2, 3}, {5, 4, 3, 2, 1, 0, 1, 2},
    {6, 5, 4, 3, 2, 1, 0, 1}, {7, 6, 5, 4, 3, 2, 1, 0}};

void Median5::add(std::int32_t v) {
  auto& a = v_;
  if (high_) {
    if (v < a[2]) {
      a[4] = a[3];
      a[3] = a[2];
      if (v < a[0]) {
        a[2] = a[1];
        a[1] = a[0];
        a[0] = v;
      } else if (v < a[1]) {
        a[2] = a[1];
        a[1] = v;
      } else {
        a[2] = v;
      }
    } else {
      if (v < a[3]) {
        a[4] = a[3];
        a[3] = v;
      } else {
        a[4] = v;
      }
      high_ = false;
    }
  } else {
    if (a[2] < v) {
      a[0] = a[1];
      a[1] = a[2];
      if (a[4] < v) {
        a[2] = a[3];
        a[3] = a[4];
        a[4] = v;
      } else if (a[3] < v) {
        a[2] = a[3];
        a[3] = v;
      } else {
        a[2] = v;
      }
    } else {
      if (a[1] < v) {
        a[0] = a[1];
        a[1] = v;
      } else {
        a[0] = v;
      }
      high_ = true;
    }
  }
}

namespace {

using las::load;
using las::store;

inline std::uint8_t clampByte(int v) { return std::uint8_t(v < 0 ? 0 : v > 255 ? 255 : v); }
// Contexts from the bit class k of an earlier correction: even values below a cap.
inline std::uint32_t kContext(std::uint32_t k, std::uint32_t cap) { return k < cap ? (k & ~1u) : cap; }

}  // namespace

// --- POINT10 -------------------------------------------------------------------------------------

Point10v2::Point10v2(bool forDecoding)
    : forDecoding_(forDecoding),
      changed_(64, forDecoding),
      scanAngle_{SymbolModel(256, forDecoding), SymbolModel(256, forDecoding)},
      intensity_(16, 4),
      pointSource_(16),
      dx_(32, 2),
      dy_(32, 22),
      z_(32, 20) {}

void Point10v2::init(const std::uint8_t* item) {
  for (int i = 0; i < 16; ++i) {
    lastXDiff_[i].init();
    lastYDiff_[i].init();
    lastIntensity_[i] = 0;
    lastHeight_[i / 2] = 0;
  }
  changed_.reset();
  scanAngle_[0].reset();
  scanAngle_[1].reset();
  for (auto* models : {&bitByte_, &classification_, &userData_}) {
    models->clear();
    models->resize(256);
  }
  for (IntegerCodec* ic : {&intensity_, &pointSource_, &dx_, &dy_, &z_})
    forDecoding_ ? ic->initDecoding() : ic->initEncoding();
  std::memcpy(last_, item, 20);
  last_[12] = last_[13] = 0;  // intensity is predicted from lastIntensity_, which starts at 0
}

SymbolModel& Point10v2::lazy(std::vector<std::unique_ptr<SymbolModel>>& models, std::uint8_t at) {
  if (!models[at]) models[at] = std::make_unique<SymbolModel>(256, forDecoding_);
  return *models[at];
}

void Point10v2::decode(Decoder& dec, std::uint8_t* item) {
  const std::uint32_t changed = dec.decodeSymbol(changed_);
  if (changed & 32) last_[14] = std::uint8_t(dec.decodeSymbol(lazy(bitByte_, last_[14])));
  const std::uint32_t r = last_[14] & 7, n = (last_[14] >> 3) & 7;
  const std::uint32_t m = kNumberReturnMap[n][r], l = kNumberReturnLevel[n][r];
  if (changed) {
    if (changed & 16) {
      const auto v = std::uint16_t(intensity_.decode(dec, lastIntensity_[m], m < 3 ? m : 3));
      lastIntensity_[m] = v;
      store<std::uint16_t>(last_ + 12, v);
    } else {
      store<std::uint16_t>(last_ + 12, lastIntensity_[m]);
    }
    if (changed & 8) last_[15] = std::uint8_t(dec.decodeSymbol(lazy(classification_, last_[15])));
    if (changed & 4) {
      const std::uint32_t v = dec.decodeSymbol(scanAngle_[(last_[14] >> 6) & 1]);
      last_[16] = std::uint8_t(v + last_[16]);
    }
    if (changed & 2) last_[17] = std::uint8_t(dec.decodeSymbol(lazy(userData_, last_[17])));
    if (changed & 1)
      store<std::uint16_t>(last_ + 18,
                         std::uint16_t(pointSource_.decode(dec, load<std::uint16_t>(last_ + 18))));
  }
  const std::int32_t dx = dx_.decode(dec, lastXDiff_[m].get(), n == 1);
  store<std::int32_t>(last_, std::int32_t(std::uint32_t(load<std::int32_t>(last_)) + std::uint32_t(dx)));
  lastXDiff_[m].add(dx);
  const std::int32_t dy = dy_.decode(dec, lastYDiff_[m].get(), (n == 1) + kContext(dx_.k(), 20));
  store<std::int32_t>(last_ + 4,
                    std::int32_t(std::uint32_t(load<std::int32_t>(last_ + 4)) + std::uint32_t(dy)));
  lastYDiff_[m].add(dy);
  const std::uint32_t kz = (dx_.k() + dy_.k()) / 2;
  const std::int32_t z = z_.decode(dec, lastHeight_[l], (n == 1) + kContext(kz, 18));
  store<std::int32_t>(last_ + 8, z);
  lastHeight_[l] = z;
  std::memcpy(item, last_, 20);
}

void Point10v2::encode(Encoder& enc, const std::uint8_t* item) {
  const std::uint32_t r = item[14] & 7, n = (item[14] >> 3) & 7;
  const std::uint32_t m = kNumberReturnMap[n][r], l = kNumberReturnLevel[n][r];
  const std::uint16_t intensity = load<std::uint16_t>(item + 12);
  const std::uint16_t psid = load<std::uint16_t>(item + 18);
  const std::uint32_t changed = (std::uint32_t(last_[14] != item[14]) << 5) |
                                (std::uint32_t(lastIntensity_[m] != intensity) << 4) |
                                (std::uint32_t(last_[15] != item[15]) << 3) |
                                (std::uint32_t(last_[16] != item[16]) << 2) |
                                (std::uint32_t(last_[17] != item[17]) << 1) |
                                std::uint32_t(load<std::uint16_t>(last_ + 18) != psid);
  enc.encodeSymbol(changed_, changed);
  if (changed & 32) enc.encodeSymbol(lazy(bitByte_, last_[14]), item[14]);
  if (changed & 16) {
    intensity_.encode(enc, lastIntensity_[m], intensity, m < 3 ? m : 3);
    lastIntensity_[m] = intensity;
  }
  if (changed & 8) enc.encodeSymbol(lazy(classification_, last_[15]), item[15]);
  if (changed & 4)
    enc.encodeSymbol(scanAngle_[(item[14] >> 6) & 1], std::uint8_t(item[16] - last_[16]));
  if (changed & 2) enc.encodeSymbol(lazy(userData_, last_[17]), item[17]);
  if (changed & 1) pointSource_.encode(enc, load<std::uint16_t>(last_ + 18), psid);
  const std::int32_t dx =
      std::int32_t(std::uint32_t(load<std::int32_t>(item)) - std::uint32_t(load<std::int32_t>(last_)));
  dx_.encode(enc, lastXDiff_[m].get(), dx, n == 1);
  lastXDiff_[m].add(dx);
  const std::int32_t dy = std::int32_t(std::uint32_t(load<std::int32_t>(item + 4)) -
                                       std::uint32_t(load<std::int32_t>(last_ + 4)));
  dy_.encode(enc, lastYDiff_[m].get(), dy, (n == 1) + kContext(dx_.k(), 20));
  lastYDiff_[m].add(dy);
  const std::uint32_t kz = (dx_.k() + dy_.k()) / 2;
  const std::int32_t z = load<std::int32_t>(item + 8);
  z_.encode(enc, lastHeight_[l], z, (n == 1) + kContext(kz, 18));
  lastHeight_[l] = z;
  std::memcpy(last_, item, 20);
}

// --- GPSTIME11 -----------------------------------------------------------------------------------
// Up to four interleaved time sequences; a point's time is coded as a multiple of the last
// difference of its sequence, or as a 64-bit jump that opens a new sequence.

namespace {
constexpr int kMulti = 500, kMultiMinus = -10;
constexpr int kMultiUnchanged = kMulti - kMultiMinus + 1;  // 511
constexpr int kMultiCodeFull = kMulti - kMultiMinus + 2;   // 512
constexpr int kMultiTotal = kMulti - kMultiMinus + 6;      // 516

inline std::int32_t mul(std::int32_t a, std::int32_t b) {
  return std::int32_t(std::uint32_t(a) * std::uint32_t(b));
}
inline bool fits32(std::int64_t d) { return d == std::int64_t(std::int32_t(d)); }
// GPS times travel as the bit patterns of doubles: their 64-bit sums wrap as in LASzip (a corrupt
// stream must not become signed overflow).
inline std::int64_t wrappingAdd(std::int64_t a, std::int64_t b) {
  return std::int64_t(std::uint64_t(a) + std::uint64_t(b));
}
}  // namespace

GpsTime11v2::GpsTime11v2(bool forDecoding, bool layered)
    : forDecoding_(forDecoding),
      layered_(layered),
      multi_(kMultiTotal - layered, forDecoding),
      zeroDiff_(6 - layered, forDecoding),
      ic_(32, 9) {}

void GpsTime11v2::init(const std::uint8_t* item) {
  last_ = next_ = 0;
  for (int i = 0; i < 4; ++i) lastDiff_[i] = extremeCounter_[i] = 0, lastTime_[i] = 0;
  multi_.reset();
  zeroDiff_.reset();
  forDecoding_ ? ic_.initDecoding() : ic_.initEncoding();
  lastTime_[0] = load<std::int64_t>(item);
}

// A time too far from every sequence starts the next of the four: its high 32 bits predicted
// from the current time's, its low 32 bits raw.
void GpsTime11v2::decodeNewSequence(Decoder& dec) {
  next_ = (next_ + 1) & 3;
  const std::uint64_t hi =
      std::uint32_t(ic_.decode(dec, std::int32_t(std::uint64_t(lastTime_[last_]) >> 32), 8));
  lastTime_[next_] = std::int64_t((hi << 32) | dec.readInt());
  last_ = next_;
  lastDiff_[last_] = 0;
  extremeCounter_[last_] = 0;
}

void GpsTime11v2::decode(Decoder& dec, std::uint8_t* item) {
  for (;;) {  // a sequence switch re-reads the point in the other sequence
    if (lastDiff_[last_] == 0) {
      const std::uint32_t multi = dec.decodeSymbol(zeroDiff_) + layered_;
      if (multi == 1) {
        lastDiff_[last_] = ic_.decode(dec, 0, 0);
        lastTime_[last_] = wrappingAdd(lastTime_[last_], lastDiff_[last_]);
        extremeCounter_[last_] = 0;
      } else if (multi == 2) {
        decodeNewSequence(dec);
      } else if (multi > 2) {
        last_ = (last_ + multi - 2) & 3;
        continue;
      }
    } else {
      int multi = int(dec.decodeSymbol(multi_));
      if (layered_ && multi >= kMultiUnchanged) ++multi;  // v3 has no "unchanged" code
      if (multi == 1) {
        lastTime_[last_] = wrappingAdd(lastTime_[last_], ic_.decode(dec, lastDiff_[last_], 1));
        extremeCounter_[last_] = 0;
      } else if (multi < kMultiUnchanged) {
        std::int32_t diff;
        bool extreme = false;
        if (multi == 0) {
          diff = ic_.decode(dec, 0, 7);
          extreme = true;
        } else if (multi < kMulti) {
          diff = ic_.decode(dec, mul(multi, lastDiff_[last_]), multi < 10 ? 2 : 3);
        } else if (multi == kMulti) {
          diff = ic_.decode(dec, mul(kMulti, lastDiff_[last_]), 4);
          extreme = true;
        } else {
          multi = kMulti - multi;
          if (multi > kMultiMinus) {
            diff = ic_.decode(dec, mul(multi, lastDiff_[last_]), 5);
          } else {
            diff = ic_.decode(dec, mul(kMultiMinus, lastDiff_[last_]), 6);
            extreme = true;
          }
        }
        if (extreme && ++extremeCounter_[last_] > 3) {
          lastDiff_[last_] = diff;
          extremeCounter_[last_] = 0;
        }
        lastTime_[last_] = wrappingAdd(lastTime_[last_], diff);
      } else if (multi == kMultiCodeFull) {
        decodeNewSequence(dec);
      } else if (multi > kMultiCodeFull) {
        last_ = (last_ + std::uint32_t(multi - kMultiCodeFull)) & 3;
        continue;
      }
    }
    break;
  }
  store<std::int64_t>(item, lastTime_[last_]);
}

void GpsTime11v2::encode(Encoder& enc, const std::uint8_t* item) {
  const std::int64_t t = load<std::int64_t>(item);
  const auto zeroDiffCode = [&](std::uint32_t s) { enc.encodeSymbol(zeroDiff_, s - layered_); };
  const auto multiCode = [&](std::uint32_t s) {
    enc.encodeSymbol(multi_, layered_ && s > std::uint32_t(kMultiUnchanged) ? s - 1 : s);
  };
  for (;;) {
    // An unchanged time has a code in v2 only. A layered point never brings its last time (it
    // says "GPS time unchanged" in the returns layer), but after a switch to another sequence the
    // time may equal that sequence's last: v3 then codes a difference of 0, as LASzip does.
    if (lastDiff_[last_] == 0) {
      if (!layered_ && t == lastTime_[last_]) {
        zeroDiffCode(0);
        return;
      }
      const std::int64_t d64 = std::int64_t(std::uint64_t(t) - std::uint64_t(lastTime_[last_]));
      if (fits32(d64)) {
        zeroDiffCode(1);
        ic_.encode(enc, 0, std::int32_t(d64), 0);
        lastDiff_[last_] = std::int32_t(d64);
        extremeCounter_[last_] = 0;
        lastTime_[last_] = t;
        return;
      }
      bool switched = false;
      for (std::uint32_t i = 1; i < 4 && !switched; ++i)
        if (fits32(std::int64_t(std::uint64_t(t) - std::uint64_t(lastTime_[(last_ + i) & 3])))) {
          zeroDiffCode(i + 2);
          last_ = (last_ + i) & 3;
          switched = true;
        }
      if (switched) continue;
      zeroDiffCode(2);
    } else {
      if (!layered_ && t == lastTime_[last_]) {
        multiCode(kMultiUnchanged);
        return;
      }
      const std::int64_t d64 = std::int64_t(std::uint64_t(t) - std::uint64_t(lastTime_[last_]));
      if (fits32(d64)) {
        const std::int32_t diff = std::int32_t(d64);
        const float ratio = float(diff) / float(lastDiff_[last_]);
        const std::int32_t multi =
            ratio >= 0 ? std::int32_t(ratio + 0.5f) : std::int32_t(ratio - 0.5f);
        bool extreme = false;
        if (multi == 1) {
          multiCode(1);
          ic_.encode(enc, lastDiff_[last_], diff, 1);
          extremeCounter_[last_] = 0;
        } else if (multi > 0 && multi < kMulti) {
          multiCode(std::uint32_t(multi));
          ic_.encode(enc, mul(multi, lastDiff_[last_]), diff, multi < 10 ? 2 : 3);
        } else if (multi >= kMulti) {
          multiCode(kMulti);
          ic_.encode(enc, mul(kMulti, lastDiff_[last_]), diff, 4);
          extreme = true;
        } else if (multi < 0 && multi > kMultiMinus) {
          multiCode(std::uint32_t(kMulti - multi));
          ic_.encode(enc, mul(multi, lastDiff_[last_]), diff, 5);
        } else if (multi < 0) {
          multiCode(std::uint32_t(kMulti - kMultiMinus));
          ic_.encode(enc, mul(kMultiMinus, lastDiff_[last_]), diff, 6);
          extreme = true;
        } else {
          multiCode(0);
          ic_.encode(enc, 0, diff, 7);
          extreme = true;
        }
        if (extreme && ++extremeCounter_[last_] > 3) {
          lastDiff_[last_] = diff;
          extremeCounter_[last_] = 0;
        }
        lastTime_[last_] = t;
        return;
      }
      bool switched = false;
      for (std::uint32_t i = 1; i < 4 && !switched; ++i)
        if (fits32(std::int64_t(std::uint64_t(t) - std::uint64_t(lastTime_[(last_ + i) & 3])))) {
          multiCode(kMultiCodeFull + i);
          last_ = (last_ + i) & 3;
          switched = true;
        }
      if (switched) continue;
      multiCode(kMultiCodeFull);
    }
    // A new sequence: the high 32 bits predicted from the current sequence, the low 32 raw.
    ic_.encode(enc, std::int32_t(std::uint64_t(lastTime_[last_]) >> 32),
               std::int32_t(std::uint64_t(t) >> 32), 8);
    enc.writeInt(std::uint32_t(std::uint64_t(t)));
    next_ = (next_ + 1) & 3;
    last_ = next_;
    lastDiff_[last_] = 0;
    extremeCounter_[last_] = 0;
    lastTime_[last_] = t;
    return;
  }
}

// --- RGB12 ---------------------------------------------------------------------------------------
// Bit i of the "used" symbol says byte i changed; green and blue are predicted from red's change.

Rgb12v2::Rgb12v2(bool forDecoding) : used_(128, forDecoding) {
  for (int i = 0; i < 6; ++i) diff_.emplace_back(256, forDecoding);
}

void Rgb12v2::init(const std::uint8_t* item) {
  used_.reset();
  for (SymbolModel& m : diff_) m.reset();
  std::memcpy(last_, item, 6);
}

void Rgb12v2::decodeFrom(Decoder& dec, const std::uint16_t* last_, std::uint8_t* item) {
  std::uint16_t c[3];
  const std::uint32_t sym = dec.decodeSymbol(used_);
  const auto lo = [](std::uint16_t v) { return int(v & 0xFF); };
  const auto hi = [](std::uint16_t v) { return int(v >> 8); };
  c[0] = (sym & 1) ? std::uint8_t(dec.decodeSymbol(diff_[0]) + lo(last_[0])) : lo(last_[0]);
  c[0] |= (sym & 2) ? std::uint16_t(std::uint8_t(dec.decodeSymbol(diff_[1]) + hi(last_[0])) << 8)
                    : std::uint16_t(last_[0] & 0xFF00);
  if (sym & 64) {
    int diff = lo(c[0]) - lo(last_[0]);
    c[1] = (sym & 4) ? std::uint8_t(dec.decodeSymbol(diff_[2]) + clampByte(diff + lo(last_[1])))
                     : lo(last_[1]);
    if (sym & 16) {
      diff = (diff + (lo(c[1]) - lo(last_[1]))) / 2;
      c[2] = std::uint8_t(dec.decodeSymbol(diff_[4]) + clampByte(diff + lo(last_[2])));
    } else {
      c[2] = lo(last_[2]);
    }
    diff = hi(c[0]) - hi(last_[0]);
    c[1] |= (sym & 8) ? std::uint16_t(std::uint8_t(dec.decodeSymbol(diff_[3]) +
                                                   clampByte(diff + hi(last_[1])))
                                      << 8)
                      : std::uint16_t(last_[1] & 0xFF00);
    if (sym & 32) {
      diff = (diff + (hi(c[1]) - hi(last_[1]))) / 2;
      c[2] |= std::uint16_t(std::uint8_t(dec.decodeSymbol(diff_[5]) + clampByte(diff + hi(last_[2])))
                            << 8);
    } else {
      c[2] |= std::uint16_t(last_[2] & 0xFF00);
    }
  } else {
    c[1] = c[2] = c[0];
  }
  std::memcpy(item, c, 6);
}

void Rgb12v2::encodeFrom(Encoder& enc, const std::uint16_t* last_, const std::uint8_t* item) {
  std::uint16_t c[3];
  std::memcpy(c, item, 6);
  const auto lo = [](std::uint16_t v) { return int(v & 0xFF); };
  const auto hi = [](std::uint16_t v) { return int(v >> 8); };
  const bool gray = c[0] == c[1] && c[0] == c[2];
  const std::uint32_t sym = std::uint32_t(lo(last_[0]) != lo(c[0])) |
                            (std::uint32_t(hi(last_[0]) != hi(c[0])) << 1) |
                            (std::uint32_t(lo(last_[1]) != lo(c[1])) << 2) |
                            (std::uint32_t(hi(last_[1]) != hi(c[1])) << 3) |
                            (std::uint32_t(lo(last_[2]) != lo(c[2])) << 4) |
                            (std::uint32_t(hi(last_[2]) != hi(c[2])) << 5) |
                            (std::uint32_t(!gray) << 6);
  enc.encodeSymbol(used_, sym);
  if (sym & 1) enc.encodeSymbol(diff_[0], std::uint8_t(lo(c[0]) - lo(last_[0])));
  if (sym & 2) enc.encodeSymbol(diff_[1], std::uint8_t(hi(c[0]) - hi(last_[0])));
  if (sym & 64) {
    int diff = lo(c[0]) - lo(last_[0]);
    if (sym & 4) enc.encodeSymbol(diff_[2], std::uint8_t(lo(c[1]) - clampByte(diff + lo(last_[1]))));
    if (sym & 16) {
      diff = (diff + (lo(c[1]) - lo(last_[1]))) / 2;
      enc.encodeSymbol(diff_[4], std::uint8_t(lo(c[2]) - clampByte(diff + lo(last_[2]))));
    }
    diff = hi(c[0]) - hi(last_[0]);
    if (sym & 8) enc.encodeSymbol(diff_[3], std::uint8_t(hi(c[1]) - clampByte(diff + hi(last_[1]))));
    if (sym & 32) {
      diff = (diff + (hi(c[1]) - hi(last_[1]))) / 2;
      enc.encodeSymbol(diff_[5], std::uint8_t(hi(c[2]) - clampByte(diff + hi(last_[2]))));
    }
  }
}

// --- BYTE ----------------------------------------------------------------------------------------

Bytev2::Bytev2(std::size_t count, bool forDecoding) : forDecoding_(forDecoding), last_(count) {}

void Bytev2::init(const std::uint8_t* item) {
  // The models come with the first chunk, not with the codec: the reader makes a decoder to check
  // the items before it reads anything, and the count is the file's (up to 65,515 bytes a point).
  if (models_.empty())
    for (std::size_t i = 0; i < last_.size(); ++i) models_.emplace_back(256, forDecoding_);
  for (SymbolModel& m : models_) m.reset();
  std::memcpy(last_.data(), item, last_.size());
}

void Bytev2::decode(Decoder& dec, std::uint8_t* item) {
  for (std::size_t i = 0; i < last_.size(); ++i)
    item[i] = last_[i] = std::uint8_t(last_[i] + dec.decodeSymbol(models_[i]));
}

void Bytev2::encode(Encoder& enc, const std::uint8_t* item) {
  for (std::size_t i = 0; i < last_.size(); ++i) {
    enc.encodeSymbol(models_[i], std::uint8_t(item[i] - last_[i]));
    last_[i] = item[i];
  }
}

}  // namespace dc3dcd::laz
