// Layered point14 v3 (see laz_point14.h). A chunk is
//   [first record, raw][u32 point count][u32 byte count of every layer][the layers' bytes]
// with the layers in item order: point14's nine (returns+XY, Z, classification, flags,
// intensity, scan angle, user data, point source, GPS time), then RGB (and NIR), then one per
// extra byte. A layer of 0 bytes means that field never changes in the chunk.
//
// The state of a point lives in its 30 record bytes (PF6 layout); every scanner channel has its
// own contexts. LASzip's v3 quirks are kept, as files depend on them: the other items see channel
// 0 whenever a point does not switch channel, and on switching to a channel they already used they
// predict once from the previous channel's last value (v4 fixes both; we read v4 too).
#include "io/laz_point14.h"

#include <array>
#include <cstring>

#include "io/las_format.h"
#include "io/laz_coder.h"
#include "io/laz_items.h"

namespace dc3dcd::laz {
namespace {

using las::load;
using las::store;

const std::uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};

inline std::uint32_t returnLevel8(std::uint32_t n, std::uint32_t r) {
  const std::uint32_t d = n > r ? n - r : r - n;
  return d < 7 ? d : 7;
}
inline std::uint32_t kContext(std::uint32_t k, std::uint32_t cap) { return k < cap ? (k & ~1u) : cap; }

template <class T>
void append(std::vector<std::uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

// PF6 record fields the coder looks at.
inline std::uint32_t returnNumber(const std::uint8_t* p) { return p[14] & 15; }
inline std::uint32_t numberOfReturns(const std::uint8_t* p) { return p[14] >> 4; }
inline std::uint32_t channelOf(const std::uint8_t* p) { return (p[15] >> 4) & 3; }
inline std::uint32_t flagsOf(const std::uint8_t* p) {  // edge << 5 | direction << 4 | class flags
  return std::uint32_t(((p[15] >> 7) << 5) | (((p[15] >> 6) & 1) << 4) | (p[15] & 15));
}
inline void setFlags(std::uint8_t* p, std::uint32_t f) {
  p[15] = std::uint8_t((p[15] & 0x30) | (f & 15) | (((f >> 4) & 1) << 6) | (((f >> 5) & 1) << 7));
}

enum Layer { XY, Z, Class, Flags, Intensity, Angle, User, Source, Gps, kPointLayers };

// The contexts of one scanner channel for the point14 fields.
struct PointContext {
  explicit PointContext(bool d)
      : changed{SymbolModel(128, d), SymbolModel(128, d), SymbolModel(128, d), SymbolModel(128, d),
                SymbolModel(128, d), SymbolModel(128, d), SymbolModel(128, d), SymbolModel(128, d)},
        scannerChannel(3, d),
        returnGpsSame(13, d),
        dx(32, 2), dy(32, 22), z(32, 20), intensity(16, 4), angle(16, 2), source(16),
        gps(d, true),
        forDecoding(d) {
    for (IntegerCodec* ic : {&dx, &dy, &z, &intensity, &angle, &source})
      d ? ic->initDecoding() : ic->initEncoding();
  }
  void init(const std::uint8_t* item) {
    std::memcpy(last, item, 30);
    lastGpsChange = false;
    for (int i = 0; i < 12; ++i) xDiff[i].init(), yDiff[i].init();
    for (int i = 0; i < 8; ++i) {
      lastZ[i] = load<std::int32_t>(item + 8);
      lastIntensity[i] = load<std::uint16_t>(item + 12);
    }
    gps.init(item + 22);
  }
  SymbolModel& lazy(std::unique_ptr<SymbolModel>& m, std::uint32_t symbols) {
    if (!m) m = std::make_unique<SymbolModel>(symbols, forDecoding);
    return *m;
  }

  std::array<SymbolModel, 8> changed;
  SymbolModel scannerChannel, returnGpsSame;
  std::unique_ptr<SymbolModel> numberOfReturns[16], returnNumber[16];
  std::unique_ptr<SymbolModel> classification[64], flags[64], userData[64];
  IntegerCodec dx, dy, z, intensity, angle, source;
  GpsTime11v2 gps;
  Median5 xDiff[12], yDiff[12];
  std::int32_t lastZ[8];
  std::uint16_t lastIntensity[8];
  std::uint8_t last[30];
  bool lastGpsChange = false;
  bool forDecoding;
};

// The per-channel contexts of an RGB14 / RGBNIR14 / BYTE14 item.
struct ExtraContext {
  ExtraContext(bool d, bool rgb, bool nir, std::size_t bytes) {
    if (rgb) this->rgb = std::make_unique<Rgb12v2>(d);
    if (nir) {
      nirUsed = std::make_unique<SymbolModel>(4, d);
      nirLow = std::make_unique<SymbolModel>(256, d);
      nirHigh = std::make_unique<SymbolModel>(256, d);
    }
    byteModels.resize(bytes);
    forDecoding = d;
  }
  // Made at a byte's first change: an item may list up to 65,505 extra bytes (a count from the
  // file), most of them constant; 256-symbol models for all of them would take 150 MB a channel.
  SymbolModel& byteModel(std::size_t i) {
    if (!byteModels[i]) byteModels[i] = std::make_unique<SymbolModel>(256, forDecoding);
    return *byteModels[i];
  }
  std::unique_ptr<Rgb12v2> rgb;
  std::unique_ptr<SymbolModel> nirUsed, nirLow, nirHigh;
  std::vector<std::unique_ptr<SymbolModel>> byteModels;
  bool forDecoding;
  std::vector<std::uint8_t> last;  // this item's bytes of the last point
};

// One item after POINT14: its layers (1 for RGB, 2 for RGB+NIR, n for extra bytes).
struct ExtraItem {
  std::uint16_t type;
  std::size_t offset, size;
  std::size_t layers() const { return type == RgbNir14 ? 2 : type == Rgb14 ? 1 : size; }
  std::unique_ptr<ExtraContext> ctx[4];
  int current = 0;
};

// The shared machinery of decoder and encoder: items, contexts, the v3/v4 context rule.
class Layered {
 protected:
  Layered(const LaszipVlr& v, int recordLength, bool forDecoding)
      : length_(std::size_t(recordLength)), forDecoding_(forDecoding) {
    v4_ = v.items.front().version >= 4;
    std::size_t offset = 30;
    for (std::size_t i = 1; i < v.items.size(); ++i) {
      extras_.push_back({v.items[i].type, offset, v.items[i].size, {}, 0});
      offset += v.items[i].size;
    }
    layerCount_ = kPointLayers;
    for (const ExtraItem& e : extras_) layerCount_ += e.layers();
  }

  void startChunk(const std::uint8_t* first) {
    for (auto& c : points_) c.reset();
    current_ = channelOf(first);
    points_[current_] = std::make_unique<PointContext>(forDecoding_);
    points_[current_]->init(first);
    for (ExtraItem& e : extras_) {
      for (auto& c : e.ctx) c.reset();
      e.current = int(current_);
      e.ctx[current_] = makeExtra(e, first + e.offset);
    }
  }

  std::unique_ptr<ExtraContext> makeExtra(const ExtraItem& e, const std::uint8_t* item) {
    auto c = std::make_unique<ExtraContext>(forDecoding_, e.type != Byte14, e.type == RgbNir14,
                                            e.type == Byte14 ? e.size : 0);
    c->last.assign(item, item + e.size);
    return c;
  }

  // Switches an extra item to the channel the point item announced. Returns the context whose
  // last value predicts this point (the previous one in v3 when the channel was used before).
  ExtraContext& switchExtra(ExtraItem& e, std::uint32_t context, ExtraContext*& models) {
    ExtraContext* owner = e.ctx[e.current].get();
    if (int(context) != e.current) {
      e.current = int(context);
      if (!e.ctx[context]) {
        e.ctx[context] = makeExtra(e, owner->last.data());
        owner = e.ctx[context].get();
      } else if (v4_) {
        owner = e.ctx[context].get();
      }
    }
    models = e.ctx[e.current].get();
    return *owner;
  }

  // A new channel's contexts start from the point before it.
  PointContext& channelContext(std::uint32_t ch, const std::uint8_t* from) {
    if (!points_[ch]) {
      points_[ch] = std::make_unique<PointContext>(forDecoding_);
      points_[ch]->init(from);
    }
    return *points_[ch];
  }

  std::size_t length_;
  bool forDecoding_, v4_ = false;
  std::size_t layerCount_;
  std::vector<ExtraItem> extras_;
  std::unique_ptr<PointContext> points_[4];
  std::uint32_t current_ = 0;
};

class LayeredDecoder : public ChunkDecoder, Layered {
 public:
  LayeredDecoder(const LaszipVlr& v, int recordLength) : Layered(v, recordLength, true) {}

  std::size_t decode(const std::uint8_t* data, std::size_t size, std::size_t n,
                     std::uint8_t* out) override {
    if (n == 0) return 0;
    const std::size_t head = length_ + 4 + 4 * layerCount_;
    if (size < head)
      throw CorruptData("chunk of " + std::to_string(size) + " bytes, shorter than its first point "
                        "and layer sizes (" + std::to_string(head) + " bytes)", true);
    const std::uint32_t count = load<std::uint32_t>(data + length_);
    if (count != n)
      throw CorruptData("the chunk says it holds " + std::to_string(count) + " points, the chunk "
                        "table " + std::to_string(n));
    std::memcpy(out, data, length_);
    sizes_.resize(layerCount_);
    std::uint64_t total = head;
    for (std::size_t i = 0; i < layerCount_; ++i) {
      sizes_[i] = load<std::uint32_t>(data + length_ + 4 + 4 * i);
      total += sizes_[i];
    }
    if (total > size)
      throw CorruptData("its layers need " + std::to_string(total) + " bytes, the chunk has " +
                        std::to_string(size), true);
    if (n > 1 && sizes_[XY] == 0)
      throw CorruptData("its first layer (returns and x/y) is empty, yet it holds " + std::to_string(n) + " points");
    // Every layer's decoder starts on this chunk's bytes, an empty one too: none may keep
    // pointers into the previous chunk's buffer (freed or reused since).
    decs_.resize(layerCount_);
    const std::uint8_t* p = data + head;
    for (std::size_t i = 0; i < layerCount_; ++i) {
      decs_[i].init(p, p + sizes_[i]);
      p += sizes_[i];
    }
    startChunk(out);
    for (std::size_t i = 1; i < n; ++i) {
      std::uint8_t* rec = out + i * length_;
      const std::uint32_t context = decodePoint(rec);
      std::size_t layer = kPointLayers;
      for (ExtraItem& e : extras_) {
        decodeExtra(e, context, rec + e.offset, layer);
        layer += e.layers();
      }
      if (i % 1024 == 0) checkOverrun(i, n);  // a desynchronised layer stops early, not after 50,000 points
    }
    // Each layer's stream must end exactly at its size: a flipped byte desynchronises it.
    for (std::size_t i = 0; i < layerCount_; ++i)
      if (sizes_[i] && decs_[i].position() != sizes_[i])
        throw CorruptData("layer " + std::to_string(i) + " of " + std::to_string(sizes_[i]) +
                          " bytes decoded to byte " + std::to_string(decs_[i].position()));
    return std::size_t(total);
  }

 private:
  bool has(std::size_t layer) const { return sizes_[layer] != 0; }

  // A valid layer never needs bytes past its end (the encoder pads its flush).
  void checkOverrun(std::size_t point, std::size_t n) const {
    for (std::size_t i = 0; i < layerCount_; ++i)
      if (sizes_[i] && decs_[i].overrun() > 4)
        throw CorruptData("layer " + std::to_string(i) + " of " + std::to_string(sizes_[i]) +
                          " bytes runs past its end by point " + std::to_string(point) + " of " +
                          std::to_string(n));
  }

  // Decodes the point14 fields into `rec`; returns the context the other items use.
  std::uint32_t decodePoint(std::uint8_t* rec) {
    Decoder& d = decs_[XY];
    PointContext* c = points_[current_].get();
    const std::uint8_t* prev = c->last;
    const std::uint32_t lr = returnNumber(prev), ln = numberOfReturns(prev);
    const std::uint32_t lpr = (lr == 1 ? 1 : 0) + (lr >= ln ? 2 : 0) + (c->lastGpsChange ? 4 : 0);
    const std::uint32_t changed = d.decodeSymbol(c->changed[lpr]);
    std::uint32_t context = v4_ ? current_ : 0;
    if (changed & 64) {
      const std::uint32_t ch = (current_ + d.decodeSymbol(c->scannerChannel) + 1) % 4;
      c = &channelContext(ch, c->last);
      current_ = context = ch;
      c->last[15] = std::uint8_t((c->last[15] & 0xCF) | (ch << 4));
    }
    std::uint8_t* last = c->last;
    const bool sourceChange = changed & 32, gpsChange = changed & 16, angleChange = changed & 8;
    const std::uint32_t lastN = numberOfReturns(last), lastR = returnNumber(last);
    std::uint32_t n = lastN, r = lastR;
    if (changed & 4) n = d.decodeSymbol(c->lazy(c->numberOfReturns[lastN], 16));
    switch (changed & 3) {
      case 1: r = (lastR + 1) % 16; break;
      case 2: r = (lastR + 15) % 16; break;
      case 3:
        r = gpsChange ? d.decodeSymbol(c->lazy(c->returnNumber[lastR], 16))
                      : (lastR + d.decodeSymbol(c->returnGpsSame) + 2) % 16;
        break;
      default: break;
    }
    last[14] = std::uint8_t(r | (n << 4));
    const std::uint32_t m = kReturnMap6[n][r], l = returnLevel8(n, r);
    const std::uint32_t cpr = (r == 1 ? 2 : 0) + (r >= n ? 1 : 0);  // LASzip's order: first 2, last 1
    const std::uint32_t mg = (m << 1) | std::uint32_t(gpsChange);

    const std::int32_t dx = c->dx.decode(d, c->xDiff[mg].get(), n == 1);
    store<std::int32_t>(last, std::int32_t(std::uint32_t(load<std::int32_t>(last)) + std::uint32_t(dx)));
    c->xDiff[mg].add(dx);
    const std::int32_t dy = c->dy.decode(d, c->yDiff[mg].get(), (n == 1) + kContext(c->dx.k(), 20));
    store<std::int32_t>(last + 4, std::int32_t(std::uint32_t(load<std::int32_t>(last + 4)) + std::uint32_t(dy)));
    c->yDiff[mg].add(dy);
    if (has(Z)) {
      const std::uint32_t k = (c->dx.k() + c->dy.k()) / 2;
      const std::int32_t z = c->z.decode(decs_[Z], c->lastZ[l], (n == 1) + kContext(k, 18));
      store<std::int32_t>(last + 8, z);
      c->lastZ[l] = z;
    }
    if (has(Class)) {
      const std::uint32_t ccc = ((last[16] & 0x1Fu) << 1) + (cpr == 3 ? 1 : 0);
      last[16] = std::uint8_t(decs_[Class].decodeSymbol(c->lazy(c->classification[ccc], 256)));
    }
    if (has(Flags)) setFlags(last, decs_[Flags].decodeSymbol(c->lazy(c->flags[flagsOf(last)], 64)));
    if (has(Intensity)) {
      const std::uint32_t at = (cpr << 1) | std::uint32_t(gpsChange);
      const auto v = std::uint16_t(c->intensity.decode(decs_[Intensity], c->lastIntensity[at], cpr));
      c->lastIntensity[at] = v;
      store<std::uint16_t>(last + 12, v);
    }
    if (has(Angle) && angleChange)
      store<std::int16_t>(last + 18, std::int16_t(c->angle.decode(decs_[Angle], load<std::int16_t>(last + 18), gpsChange)));
    if (has(User))
      last[17] = std::uint8_t(decs_[User].decodeSymbol(c->lazy(c->userData[last[17] / 4], 256)));
    if (has(Source) && sourceChange)
      store<std::uint16_t>(last + 20, std::uint16_t(c->source.decode(decs_[Source], load<std::uint16_t>(last + 20))));
    if (has(Gps) && gpsChange) c->gps.decode(decs_[Gps], last + 22);
    std::memcpy(rec, last, 30);
    c->lastGpsChange = gpsChange;
    return context;
  }

  void decodeExtra(ExtraItem& e, std::uint32_t context, std::uint8_t* item, std::size_t layer) {
    ExtraContext* models = nullptr;
    ExtraContext& owner = switchExtra(e, context, models);
    std::uint8_t* last = owner.last.data();
    if (e.type == Byte14) {
      for (std::size_t i = 0; i < e.size; ++i) {
        if (has(layer + i))
          last[i] = std::uint8_t(last[i] + decs_[layer + i].decodeSymbol(models->byteModel(i)));
        item[i] = last[i];
      }
      return;
    }
    std::uint16_t prev[3];
    std::memcpy(prev, last, 6);
    if (has(layer)) {
      models->rgb->decodeFrom(decs_[layer], prev, item);
      std::memcpy(last, item, 6);
    } else {
      std::memcpy(item, last, 6);
    }
    if (e.type != RgbNir14) return;
    std::uint16_t nir = load<std::uint16_t>(last + 6);
    if (has(layer + 1)) {
      Decoder& d = decs_[layer + 1];
      const std::uint32_t sym = d.decodeSymbol(*models->nirUsed);
      std::uint32_t lo = nir & 0xFF, hi = nir >> 8;
      if (sym & 1) lo = std::uint8_t(d.decodeSymbol(*models->nirLow) + lo);
      if (sym & 2) hi = std::uint8_t(d.decodeSymbol(*models->nirHigh) + hi);
      nir = std::uint16_t(lo | (hi << 8));
      store<std::uint16_t>(last + 6, nir);
    }
    store<std::uint16_t>(item + 6, nir);
  }

  std::vector<std::uint32_t> sizes_;
  std::vector<Decoder> decs_;
};

class LayeredEncoder : public ChunkEncoder, Layered {
 public:
  LayeredEncoder(const LaszipVlr& v, int recordLength) : Layered(v, recordLength, false) {}

  void encode(const std::uint8_t* records, std::size_t n, std::vector<std::uint8_t>& out) override {
    if (n == 0) return;
    out.insert(out.end(), records, records + length_);
    append(out, std::uint32_t(n));
    encs_.resize(layerCount_);
    for (Encoder& e : encs_) e.init();
    startChunk(records);
    for (std::size_t i = 1; i < n; ++i) {
      const std::uint8_t* rec = records + i * length_;
      const std::uint32_t context = encodePoint(rec);
      std::size_t layer = kPointLayers;
      for (ExtraItem& e : extras_) {
        encodeExtra(e, context, rec + e.offset, layer);
        layer += e.layers();
      }
    }
    // A field constant over the chunk gets an empty layer: the decoder keeps the first value.
    std::vector<bool> used(layerCount_, true);
    const auto constant = [&](std::size_t at, std::size_t bytes, std::uint8_t mask = 0xFF) {
      for (std::size_t i = 1; i < n; ++i)
        for (std::size_t b = 0; b < bytes; ++b)
          if ((records[i * length_ + at + b] ^ records[at + b]) & (bytes == 1 ? mask : 0xFF)) return false;
      return true;
    };
    used[Z] = !constant(8, 4);
    used[Class] = !constant(16, 1);
    used[Flags] = !constant(15, 1, 0xCF);
    used[Intensity] = !constant(12, 2);
    used[Angle] = !constant(18, 2);
    used[User] = !constant(17, 1);
    used[Source] = !constant(20, 2);
    used[Gps] = !constant(22, 8);
    std::size_t layer = kPointLayers;
    for (const ExtraItem& e : extras_) {
      if (e.type == Byte14) {
        for (std::size_t b = 0; b < e.size; ++b) used[layer + b] = !constant(e.offset + b, 1);
      } else {
        used[layer] = !constant(e.offset, 6);
        if (e.type == RgbNir14) used[layer + 1] = !constant(e.offset + 6, 2);
      }
      layer += e.layers();
    }
    if (n == 1) used.assign(layerCount_, false);
    for (std::size_t i = 0; i < layerCount_; ++i) {
      if (used[i]) encs_[i].done();
      append(out, std::uint32_t(used[i] ? encs_[i].bytes().size() : 0));
    }
    for (std::size_t i = 0; i < layerCount_; ++i)
      if (used[i]) out.insert(out.end(), encs_[i].bytes().begin(), encs_[i].bytes().end());
  }

 private:
  std::uint32_t encodePoint(const std::uint8_t* rec) {
    Encoder& e = encs_[XY];
    PointContext* old = points_[current_].get();
    const std::uint32_t lr0 = returnNumber(old->last), ln0 = numberOfReturns(old->last);
    const std::uint32_t lpr = (lr0 == 1 ? 1 : 0) + (lr0 >= ln0 ? 2 : 0) + (old->lastGpsChange ? 4 : 0);
    const std::uint32_t ch = channelOf(rec);
    PointContext* c = ch == current_ ? old : &channelContext(ch, old->last);
    std::uint8_t* last = c->last;
    if (ch != current_) last[15] = std::uint8_t((last[15] & 0xCF) | (ch << 4));
    const std::uint32_t lastN = numberOfReturns(last), lastR = returnNumber(last);
    const std::uint32_t n = numberOfReturns(rec), r = returnNumber(rec);
    const bool sourceChange = load<std::uint16_t>(rec + 20) != load<std::uint16_t>(last + 20);
    const bool gpsChange = load<std::uint64_t>(rec + 22) != load<std::uint64_t>(last + 22);
    const bool angleChange = load<std::int16_t>(rec + 18) != load<std::int16_t>(last + 18);
    const std::uint32_t rflag = r == lastR ? 0 : r == (lastR + 1) % 16 ? 1 : r == (lastR + 15) % 16 ? 2 : 3;
    const std::uint32_t changed = (std::uint32_t(ch != current_) << 6) | (std::uint32_t(sourceChange) << 5) |
                                  (std::uint32_t(gpsChange) << 4) | (std::uint32_t(angleChange) << 3) |
                                  (std::uint32_t(n != lastN) << 2) | rflag;
    e.encodeSymbol(old->changed[lpr], changed);
    std::uint32_t context = v4_ ? current_ : 0;
    if (ch != current_) {
      e.encodeSymbol(old->scannerChannel, (ch + 4 - current_ - 1) % 4);
      current_ = context = ch;
    }
    if (n != lastN) e.encodeSymbol(c->lazy(c->numberOfReturns[lastN], 16), n);
    if (rflag == 3) {
      if (gpsChange)
        e.encodeSymbol(c->lazy(c->returnNumber[lastR], 16), r);
      else
        e.encodeSymbol(c->returnGpsSame, (r + 16 - lastR) % 16 - 2);
    }
    const std::uint32_t m = kReturnMap6[n][r], l = returnLevel8(n, r);
    const std::uint32_t cpr = (r == 1 ? 2 : 0) + (r >= n ? 1 : 0);  // LASzip's order: first 2, last 1
    const std::uint32_t mg = (m << 1) | std::uint32_t(gpsChange);

    const std::int32_t dx = std::int32_t(std::uint32_t(load<std::int32_t>(rec)) - std::uint32_t(load<std::int32_t>(last)));
    c->dx.encode(e, c->xDiff[mg].get(), dx, n == 1);
    c->xDiff[mg].add(dx);
    const std::int32_t dy = std::int32_t(std::uint32_t(load<std::int32_t>(rec + 4)) - std::uint32_t(load<std::int32_t>(last + 4)));
    c->dy.encode(e, c->yDiff[mg].get(), dy, (n == 1) + kContext(c->dx.k(), 20));
    c->yDiff[mg].add(dy);
    const std::uint32_t k = (c->dx.k() + c->dy.k()) / 2;
    const std::int32_t z = load<std::int32_t>(rec + 8);
    c->z.encode(encs_[Z], c->lastZ[l], z, (n == 1) + kContext(k, 18));
    c->lastZ[l] = z;
    const std::uint32_t ccc = ((last[16] & 0x1Fu) << 1) + (cpr == 3 ? 1 : 0);
    encs_[Class].encodeSymbol(c->lazy(c->classification[ccc], 256), rec[16]);
    encs_[Flags].encodeSymbol(c->lazy(c->flags[flagsOf(last)], 64), flagsOf(rec));
    const std::uint32_t at = (cpr << 1) | std::uint32_t(gpsChange);
    c->intensity.encode(encs_[Intensity], c->lastIntensity[at], load<std::uint16_t>(rec + 12), cpr);
    c->lastIntensity[at] = load<std::uint16_t>(rec + 12);
    if (angleChange)
      c->angle.encode(encs_[Angle], load<std::int16_t>(last + 18), load<std::int16_t>(rec + 18), gpsChange);
    encs_[User].encodeSymbol(c->lazy(c->userData[last[17] / 4], 256), rec[17]);
    if (sourceChange) c->source.encode(encs_[Source], load<std::uint16_t>(last + 20), load<std::uint16_t>(rec + 20));
    if (gpsChange) c->gps.encode(encs_[Gps], rec + 22);
    std::memcpy(last, rec, 30);
    c->lastGpsChange = gpsChange;
    return context;
  }

  void encodeExtra(ExtraItem& e, std::uint32_t context, const std::uint8_t* item, std::size_t layer) {
    ExtraContext* models = nullptr;
    ExtraContext& owner = switchExtra(e, context, models);
    std::uint8_t* last = owner.last.data();
    if (e.type == Byte14) {
      for (std::size_t i = 0; i < e.size; ++i) {
        encs_[layer + i].encodeSymbol(models->byteModel(i), std::uint8_t(item[i] - last[i]));
        last[i] = item[i];
      }
      return;
    }
    std::uint16_t prev[3];
    std::memcpy(prev, last, 6);
    models->rgb->encodeFrom(encs_[layer], prev, item);
    std::memcpy(last, item, 6);
    if (e.type != RgbNir14) return;
    const std::uint16_t was = load<std::uint16_t>(last + 6), nir = load<std::uint16_t>(item + 6);
    Encoder& enc = encs_[layer + 1];
    const std::uint32_t sym = std::uint32_t((was & 0xFF) != (nir & 0xFF)) | (std::uint32_t((was >> 8) != (nir >> 8)) << 1);
    enc.encodeSymbol(*models->nirUsed, sym);
    if (sym & 1) enc.encodeSymbol(*models->nirLow, std::uint8_t((nir & 0xFF) - (was & 0xFF)));
    if (sym & 2) enc.encodeSymbol(*models->nirHigh, std::uint8_t((nir >> 8) - (was >> 8)));
    store<std::uint16_t>(last + 6, nir);
  }

  std::vector<Encoder> encs_;
};

}  // namespace

std::unique_ptr<ChunkDecoder> makeLayeredDecoder(const LaszipVlr& v, int recordLength) {
  return std::make_unique<LayeredDecoder>(v, recordLength);
}
std::unique_ptr<ChunkEncoder> makeLayeredEncoder(const LaszipVlr& v, int recordLength) {
  return std::make_unique<LayeredEncoder>(v, recordLength);
}

}  // namespace dc3dcd::laz
