// The laszip VLR, the chunk table and the point-wise chunk codec (point10 v2 family).
#include "io/laz_format.h"

#include <cstring>

#include "io/las_format.h"
#include "io/laz_coder.h"
#include "io/laz_items.h"
#include "io/laz_point14.h"

namespace dc3dcd::laz {
namespace {

using las::load;
using las::store;

template <class T>
void append(std::vector<std::uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

std::string itemName(const Item& it) {
  static const char* names[] = {"BYTE", "SHORT", "INT", "LONG", "FLOAT", "DOUBLE", "POINT10",
                                "GPSTIME11", "RGB12", "WAVEPACKET13", "POINT14", "RGB14",
                                "RGBNIR14", "WAVEPACKET14", "BYTE14"};
  const std::string name = it.type < 15 ? names[it.type] : "type " + std::to_string(it.type);
  return name + " version " + std::to_string(it.version);
}

// One item of a point-wise chunk: its decoder/encoder state and its place in the record.
struct PointwiseItem {
  std::uint16_t type;
  std::size_t offset, size;
  std::unique_ptr<Point10v2> point10;
  std::unique_ptr<GpsTime11v2> gps;
  std::unique_ptr<Rgb12v2> rgb;
  std::unique_ptr<Bytev2> bytes;
};

std::vector<PointwiseItem> pointwiseItems(const LaszipVlr& v, bool forDecoding) {
  std::vector<PointwiseItem> items;
  std::size_t offset = 0;
  for (const Item& it : v.items) {
    PointwiseItem p{it.type, offset, it.size, nullptr, nullptr, nullptr, nullptr};
    switch (it.type) {
      case Point10: p.point10 = std::make_unique<Point10v2>(forDecoding); break;
      case GpsTime11: p.gps = std::make_unique<GpsTime11v2>(forDecoding); break;
      case Rgb12: p.rgb = std::make_unique<Rgb12v2>(forDecoding); break;
      default: p.bytes = std::make_unique<Bytev2>(it.size, forDecoding); break;
    }
    offset += it.size;
    items.push_back(std::move(p));
  }
  return items;
}

class PointwiseDecoder : public ChunkDecoder {
 public:
  PointwiseDecoder(const LaszipVlr& v, int recordLength)
      : items_(pointwiseItems(v, true)), length_(std::size_t(recordLength)) {}

  std::size_t decode(const std::uint8_t* data, std::size_t size, std::size_t n,
                     std::uint8_t* out) override {
    if (n == 0) return 0;
    if (size < length_)
      throw CorruptData("chunk of " + std::to_string(size) + " bytes, shorter than its first point (" +
                        std::to_string(length_) + " bytes)", true);
    std::memcpy(out, data, length_);  // the first point is stored raw
    for (PointwiseItem& it : items_) {
      const std::uint8_t* p = out + it.offset;
      if (it.point10) it.point10->init(p);
      else if (it.gps) it.gps->init(p);
      else if (it.rgb) it.rgb->init(p);
      else it.bytes->init(p);
    }
    Decoder dec;  // started even for a lone point: the encoder flushed an (empty) stream too
    dec.init(data + length_, data + size);
    for (std::size_t i = 1; i < n; ++i) {
      std::uint8_t* rec = out + i * length_;
      for (PointwiseItem& it : items_) {
        std::uint8_t* p = rec + it.offset;
        if (it.point10) it.point10->decode(dec, p);
        else if (it.gps) it.gps->decode(dec, p);
        else if (it.rgb) it.rgb->decode(dec, p);
        else it.bytes->decode(dec, p);
      }
      // A valid stream never needs bytes beyond its end (the encoder pads its flush); a
      // desynchronised one wanders on: stop it early instead of decoding garbage to the end.
      if (dec.overrun() > 4)
        throw CorruptData("compressed data ends after point " + std::to_string(i) + " of " +
                          std::to_string(n) + " (corrupt or truncated chunk)", true);
    }
    return length_ + dec.position();
  }

 private:
  std::vector<PointwiseItem> items_;
  std::size_t length_;
};

class PointwiseEncoder : public ChunkEncoder {
 public:
  PointwiseEncoder(const LaszipVlr& v, int recordLength)
      : items_(pointwiseItems(v, false)), length_(std::size_t(recordLength)) {}

  void encode(const std::uint8_t* records, std::size_t n, std::vector<std::uint8_t>& out) override {
    if (n == 0) return;
    out.insert(out.end(), records, records + length_);
    for (PointwiseItem& it : items_) {
      const std::uint8_t* p = records + it.offset;
      if (it.point10) it.point10->init(p);
      else if (it.gps) it.gps->init(p);
      else if (it.rgb) it.rgb->init(p);
      else it.bytes->init(p);
    }
    enc_.init();
    for (std::size_t i = 1; i < n; ++i) {
      const std::uint8_t* rec = records + i * length_;
      for (PointwiseItem& it : items_) {
        const std::uint8_t* p = rec + it.offset;
        if (it.point10) it.point10->encode(enc_, p);
        else if (it.gps) it.gps->encode(enc_, p);
        else if (it.rgb) it.rgb->encode(enc_, p);
        else it.bytes->encode(enc_, p);
      }
    }
    enc_.done();
    out.insert(out.end(), enc_.bytes().begin(), enc_.bytes().end());
  }

 private:
  std::vector<PointwiseItem> items_;
  std::size_t length_;
  Encoder enc_;
};

}  // namespace

LaszipVlr parseVlr(const std::vector<std::uint8_t>& d) {
  if (d.size() < 34)
    throw FormatError("laszip VLR of " + std::to_string(d.size()) + " bytes, expected at least 34");
  LaszipVlr v;
  v.compressor = load<std::uint16_t>(&d[0]);
  v.coder = load<std::uint16_t>(&d[2]);
  v.versionMajor = d[4];
  v.versionMinor = d[5];
  v.versionRevision = load<std::uint16_t>(&d[6]);
  v.options = load<std::uint32_t>(&d[8]);
  v.chunkSize = load<std::uint32_t>(&d[12]);
  v.specialEvlrCount = load<std::int64_t>(&d[16]);
  v.specialEvlrOffset = load<std::int64_t>(&d[24]);
  const std::uint16_t count = load<std::uint16_t>(&d[32]);
  if (d.size() < 34 + 6 * std::size_t(count))
    throw FormatError("laszip VLR lists " + std::to_string(count) + " items but holds " +
                      std::to_string((d.size() - 34) / 6));
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* p = &d[34 + 6 * i];
    v.items.push_back({load<std::uint16_t>(p), load<std::uint16_t>(p + 2), load<std::uint16_t>(p + 4)});
  }
  return v;
}

std::vector<std::uint8_t> serializeVlr(const LaszipVlr& v) {
  std::vector<std::uint8_t> d;
  append(d, v.compressor);
  append(d, v.coder);
  d.push_back(v.versionMajor);
  d.push_back(v.versionMinor);
  append(d, v.versionRevision);
  append(d, v.options);
  append(d, v.chunkSize);
  append(d, v.specialEvlrCount);
  append(d, v.specialEvlrOffset);
  append(d, std::uint16_t(v.items.size()));
  for (const Item& it : v.items) {
    append(d, it.type);
    append(d, it.size);
    append(d, it.version);
  }
  return d;
}

LaszipVlr vlrFor(int pf, int extraBytes) {
  LaszipVlr v;
  if (pf >= 6) {
    v.compressor = std::uint16_t(Compressor::LayeredChunked);
    v.items.push_back({Point14, 30, 3});
    if (pf == 7) v.items.push_back({Rgb14, 6, 3});
    if (pf == 8) v.items.push_back({RgbNir14, 8, 3});
    if (extraBytes) v.items.push_back({Byte14, std::uint16_t(extraBytes), 3});
  } else {
    v.compressor = std::uint16_t(Compressor::PointwiseChunked);
    v.items.push_back({Point10, 20, 2});
    if (pf == 1 || pf == 3) v.items.push_back({GpsTime11, 8, 2});
    if (pf == 2 || pf == 3) v.items.push_back({Rgb12, 6, 2});
    if (extraBytes) v.items.push_back({Byte, std::uint16_t(extraBytes), 2});
  }
  return v;
}

void checkItems(const LaszipVlr& v, int pf, int recordLength) {
  if (v.coder != 0)
    throw FormatError("laszip VLR: unknown coder " + std::to_string(v.coder) + " (0 = arithmetic)");
  const bool layered = v.compressor == std::uint16_t(Compressor::LayeredChunked);
  if (v.compressor != std::uint16_t(Compressor::Pointwise) &&
      v.compressor != std::uint16_t(Compressor::PointwiseChunked) && !layered)
    throw FormatError("laszip VLR: unknown compressor " + std::to_string(v.compressor) +
                      " (expected 1, 2 or 3)");
  if (v.items.empty()) throw FormatError("laszip VLR lists no items");
  int total = 0;
  for (std::size_t i = 0; i < v.items.size(); ++i) {
    const Item& it = v.items[i];
    const bool first = i == 0;
    bool ok;
    if (layered) {
      const bool v3 = it.version == 3 || it.version == 4;  // v4 = v3's layout under a new number
      ok = v3 && ((first && it.type == Point14 && it.size == 30) ||
                  (!first && it.type == Rgb14 && it.size == 6) ||
                  (!first && it.type == RgbNir14 && it.size == 8) ||
                  (!first && it.type == Byte14 && it.size > 0));
    } else {
      ok = it.version == 2 && ((first && it.type == Point10 && it.size == 20) ||
                               (!first && it.type == GpsTime11 && it.size == 8) ||
                               (!first && it.type == Rgb12 && it.size == 6) ||
                               (!first && it.type == Byte && it.size > 0));
    }
    if (!ok)
      throw FormatError("unsupported LAZ item " + itemName(it) + " of " + std::to_string(it.size) +
                        " bytes (compressor " + std::to_string(v.compressor) +
                        "; readable: POINT10/GPSTIME11/RGB12/BYTE version 2, POINT14/RGB14/"
                        "RGBNIR14/BYTE14 version 3)");
    total += it.size;
  }
  if (total != recordLength)
    throw FormatError("laszip items add up to " + std::to_string(total) +
                      " bytes per point but the header's point data record length is " +
                      std::to_string(recordLength));
  if ((pf >= 6) != layered)
    throw FormatError("point format " + std::to_string(pf) + " with compressor " +
                      std::to_string(v.compressor) + " (LAS 1.4 formats 6-10 use 3, 0-5 use 1 or 2)");
}

std::unique_ptr<ChunkDecoder> makeDecoder(const LaszipVlr& v, int recordLength) {
  if (v.compressor == std::uint16_t(Compressor::LayeredChunked))
    return makeLayeredDecoder(v, recordLength);
  return std::make_unique<PointwiseDecoder>(v, recordLength);
}

std::unique_ptr<ChunkEncoder> makeEncoder(const LaszipVlr& v, int recordLength) {
  if (v.compressor == std::uint16_t(Compressor::LayeredChunked))
    return makeLayeredEncoder(v, recordLength);
  return std::make_unique<PointwiseEncoder>(v, recordLength);
}

ChunkTable decodeChunkTable(const std::uint8_t* data, std::size_t size, std::uint32_t chunks,
                            bool variable, std::uint32_t chunkSize) {
  ChunkTable t;
  t.points.resize(chunks);
  t.bytes.resize(chunks);
  Decoder dec;
  dec.init(data, data + size);
  IntegerCodec ic(32, 2);
  ic.initDecoding();
  std::int32_t prevCount = 0, prevBytes = 0;
  for (std::uint32_t i = 0; i < chunks; ++i) {
    prevCount = variable ? ic.decode(dec, prevCount, 0) : std::int32_t(chunkSize);
    prevBytes = ic.decode(dec, prevBytes, 1);
    t.points[i] = std::uint32_t(prevCount);
    t.bytes[i] = std::uint32_t(prevBytes);
    if (dec.overrun() > 4) throw CorruptData("chunk table truncated after entry " + std::to_string(i));
  }
  return t;
}

std::vector<std::uint8_t> encodeChunkTable(const ChunkTable& t, bool variable) {
  Encoder enc;
  enc.init();
  IntegerCodec ic(32, 2);
  ic.initEncoding();
  for (std::size_t i = 0; i < t.bytes.size(); ++i) {
    if (variable)
      ic.encode(enc, i ? std::int32_t(t.points[i - 1]) : 0, std::int32_t(t.points[i]), 0);
    ic.encode(enc, i ? std::int32_t(t.bytes[i - 1]) : 0, std::int32_t(t.bytes[i]), 1);
  }
  enc.done();
  std::vector<std::uint8_t> out;
  append(out, std::uint32_t(0));
  append(out, std::uint32_t(t.bytes.size()));
  out.insert(out.end(), enc.bytes().begin(), enc.bytes().end());
  return out;
}

}  // namespace dc3dcd::laz
