// The entropy coder of the LASzip format: a 32-bit range coder (base/length, carry propagation on
// encode) with adaptive symbol and bit models, and the integer corrector codec built on them.
// Every constant and update rule must match LASzip bit for bit, or files become unreadable by
// (and from) other software; the models halve their counts and recompute their distribution on the
// same schedule in the encoder and the decoder.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace dc3dcd::laz {

// Thrown by the coders on impossible input; the LAZ reader turns it into "<file>: chunk <i>: ...".
// `truncated`: the bytes ran out (a file cut short keeps the chunks before it when the chunks are
// read one after another); otherwise the data itself is impossible.
struct CorruptData : std::runtime_error {
  explicit CorruptData(const std::string& what, bool truncated = false)
      : std::runtime_error(what), truncated(truncated) {}
  bool truncated;
};

inline constexpr std::uint32_t kMinLength = 0x01000000u;  // renormalise below this
inline constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;
inline constexpr int kBitLengthShift = 13;     // bit model probabilities are 13-bit
inline constexpr int kSymbolLengthShift = 15;  // symbol distributions are 15-bit

class BitModel {
 public:
  BitModel() { reset(); }
  void reset() {
    bit0Count_ = 1;
    bitCount_ = 2;
    bit0Prob_ = 1u << (kBitLengthShift - 1);
    updateCycle_ = untilUpdate_ = 4;
  }

 private:
  friend class Decoder;
  friend class Encoder;
  void update();
  std::uint32_t bit0Prob_, bit0Count_, bitCount_, updateCycle_, untilUpdate_;
};

class SymbolModel {
 public:
  // `forDecoding`: alphabets above 16 symbols get the decoder's lookup table (speed only).
  SymbolModel(std::uint32_t symbols, bool forDecoding);
  void reset();
  std::uint32_t symbols() const { return symbols_; }

 private:
  friend class Decoder;
  friend class Encoder;
  void update();
  std::uint32_t symbols_, lastSymbol_, tableSize_ = 0, tableShift_ = 0;
  std::uint32_t totalCount_ = 0, updateCycle_ = 0, untilUpdate_ = 0;
  std::vector<std::uint32_t> distribution_, count_, table_;
};

// Reads one arithmetic-coded stream from [begin, end). Reading past the end yields zero bytes (the
// encoder's flush is shorter than the decoder's look-ahead) and is counted, so the caller can tell
// a stream that ran far beyond its bytes (corrupt) from a normal one.
//
// Memory safety rests on one invariant: value_ < length_. Every decode step keeps it (a symbol's
// interval lies inside the current one, renormalising scales both alike), so the table look-up
// of decodeSymbol stays inside the model's table and length_ never reaches 0 (renormalize would
// spin). Only the first four bytes can break it (FF FF FF FF, which no encoder writes: the coded
// value lies below the initial length 2^32 - 1): init() refuses them.
class Decoder {
 public:
  // Throws CorruptData when the stream cannot be one an encoder wrote.
  void init(const std::uint8_t* begin, const std::uint8_t* end);
  std::uint32_t decodeBit(BitModel& m);
  std::uint32_t decodeSymbol(SymbolModel& m);
  std::uint32_t readBits(int bits);
  std::uint32_t readShort() { return readBitsSmall(16); }
  std::uint32_t readInt() {
    const std::uint32_t lo = readShort();
    return (readShort() << 16) | lo;
  }
  std::uint64_t readInt64() {
    const std::uint64_t lo = readInt();
    return (std::uint64_t(readInt()) << 32) | lo;
  }
  // Bytes taken beyond the end of the stream.
  std::size_t overrun() const { return overrun_; }
  // Bytes taken from the start, the look-ahead included. A stream that LASzip's encoder flushed
  // ends exactly there once its last symbol is decoded: chunks follow one another without gaps.
  std::size_t position() const { return std::size_t(p_ - begin_) + overrun_; }

 private:
  std::uint32_t readBitsSmall(int bits) {
    const std::uint32_t sym = value_ / (length_ >>= bits);
    value_ -= length_ * sym;
    if (length_ < kMinLength) renormalize();
    return sym;
  }
  std::uint8_t nextByte() {
    if (p_ < end_) return *p_++;
    ++overrun_;
    return 0;
  }
  void renormalize() {
    do {
      value_ = (value_ << 8) | nextByte();
    } while ((length_ <<= 8) < kMinLength);
  }
  const std::uint8_t *begin_ = nullptr, *p_ = nullptr, *end_ = nullptr;
  std::uint32_t value_ = 0, length_ = 0;
  std::size_t overrun_ = 0;
};

// Writes one arithmetic-coded stream into a growing byte vector.
class Encoder {
 public:
  void init();
  void encodeBit(BitModel& m, std::uint32_t bit);
  void encodeSymbol(SymbolModel& m, std::uint32_t sym);
  void writeBits(int bits, std::uint32_t sym);
  void writeShort(std::uint32_t s) { writeBits(16, s & 0xFFFF); }
  void writeInt(std::uint32_t v) {
    writeShort(v & 0xFFFF);
    writeShort(v >> 16);
  }
  void writeInt64(std::uint64_t v) {
    writeInt(std::uint32_t(v));
    writeInt(std::uint32_t(v >> 32));
  }
  // Flushes the coder state; the stream's bytes are then complete.
  void done();
  const std::vector<std::uint8_t>& bytes() const { return out_; }
  std::vector<std::uint8_t>& bytes() { return out_; }

 private:
  void propagateCarry();
  void renormalize() {
    do {
      out_.push_back(std::uint8_t(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < kMinLength);
  }
  std::vector<std::uint8_t> out_;
  std::uint32_t base_ = 0, length_ = 0;
};

// LASzip's IntegerCompressor: codes real - pred as (k = bit length class, then the bits), the
// class adaptively per context, the low bits of large corrections raw.
class IntegerCodec {
 public:
  IntegerCodec(std::uint32_t bits = 16, std::uint32_t contexts = 1, std::uint32_t bitsHigh = 8,
               std::uint32_t range = 0);
  void initDecoding();
  void initEncoding();
  std::int32_t decode(Decoder& dec, std::int32_t pred, std::uint32_t context = 0);
  void encode(Encoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context = 0);
  std::uint32_t k() const { return k_; }  // the bit length class of the last correction

 private:
  void init(bool forDecoding);
  std::int32_t decodeCorrector(Decoder& dec, SymbolModel& bits);
  void encodeCorrector(Encoder& enc, std::int32_t c, SymbolModel& bits);
  std::uint32_t bits_, contexts_, bitsHigh_, range_;
  std::uint32_t corrBits_, corrRange_;
  std::int32_t corrMin_, corrMax_;
  std::uint32_t k_ = 0;
  std::vector<SymbolModel> mBits_;
  BitModel corrector0_;
  std::vector<SymbolModel> corrector_;  // index k-1 for k = 1..corrBits
};

// --- hot paths, inline -------------------------------------------------------------------------

inline std::uint32_t Decoder::decodeBit(BitModel& m) {
  const std::uint32_t x = m.bit0Prob_ * (length_ >> kBitLengthShift);
  const std::uint32_t sym = value_ >= x;
  if (sym == 0) {
    length_ = x;
    ++m.bit0Count_;
  } else {
    value_ -= x;
    length_ -= x;
  }
  if (length_ < kMinLength) renormalize();
  if (--m.untilUpdate_ == 0) m.update();
  return sym;
}

inline std::uint32_t Decoder::decodeSymbol(SymbolModel& m) {
  std::uint32_t n, sym, x, y = length_;
  const std::uint32_t* dist = m.distribution_.data();
  if (!m.table_.empty()) {
    const std::uint32_t dv = value_ / (length_ >>= kSymbolLengthShift);
    const std::uint32_t t = dv >> m.tableShift_;
    sym = m.table_[t];
    n = m.table_[t + 1] + 1;
    while (n > sym + 1) {  // binary search in the table's small interval
      const std::uint32_t k = (sym + n) >> 1;
      if (dist[k] > dv)
        n = k;
      else
        sym = k;
    }
    x = dist[sym] * length_;
    if (sym != m.lastSymbol_) y = dist[sym + 1] * length_;
  } else {
    x = sym = 0;
    length_ >>= kSymbolLengthShift;
    n = m.symbols_;
    std::uint32_t k = n >> 1;
    do {
      const std::uint32_t z = length_ * dist[k];
      if (z > value_) {
        n = k;
        y = z;
      } else {
        sym = k;
        x = z;
      }
    } while ((k = (sym + n) >> 1) != sym);
  }
  value_ -= x;
  length_ = y - x;
  if (length_ < kMinLength) renormalize();
  ++m.count_[sym];
  if (--m.untilUpdate_ == 0) m.update();
  return sym;
}

inline std::uint32_t Decoder::readBits(int bits) {
  if (bits > 19) {
    const std::uint32_t lo = readShort();
    return (readBits(bits - 16) << 16) | lo;
  }
  return readBitsSmall(bits);
}

inline void Encoder::encodeBit(BitModel& m, std::uint32_t bit) {
  const std::uint32_t x = m.bit0Prob_ * (length_ >> kBitLengthShift);
  if (bit == 0) {
    length_ = x;
    ++m.bit0Count_;
  } else {
    const std::uint32_t before = base_;
    base_ += x;
    length_ -= x;
    if (before > base_) propagateCarry();
  }
  if (length_ < kMinLength) renormalize();
  if (--m.untilUpdate_ == 0) m.update();
}

inline void Encoder::encodeSymbol(SymbolModel& m, std::uint32_t sym) {
  const std::uint32_t before = base_;
  if (sym == m.lastSymbol_) {
    const std::uint32_t x = m.distribution_[sym] * (length_ >> kSymbolLengthShift);
    base_ += x;
    length_ -= x;
  } else {
    const std::uint32_t x = m.distribution_[sym] * (length_ >>= kSymbolLengthShift);
    base_ += x;
    length_ = m.distribution_[sym + 1] * length_ - x;
  }
  if (before > base_) propagateCarry();
  if (length_ < kMinLength) renormalize();
  ++m.count_[sym];
  if (--m.untilUpdate_ == 0) m.update();
}

inline void Encoder::writeBits(int bits, std::uint32_t sym) {
  if (bits > 19) {
    writeShort(sym & 0xFFFF);
    sym >>= 16;
    bits -= 16;
  }
  const std::uint32_t before = base_;
  base_ += sym * (length_ >>= bits);
  if (before > base_) propagateCarry();
  if (length_ < kMinLength) renormalize();
}

inline std::int32_t IntegerCodec::decode(Decoder& dec, std::int32_t pred, std::uint32_t context) {
  // Wrap-around in unsigned arithmetic: corrections are modulo the range (2^32 for 32 bits).
  std::int32_t real = std::int32_t(std::uint32_t(pred) + std::uint32_t(decodeCorrector(dec, mBits_[context])));
  if (real < 0)
    real = std::int32_t(std::uint32_t(real) + corrRange_);
  else if (std::uint32_t(real) >= corrRange_)
    real = std::int32_t(std::uint32_t(real) - corrRange_);
  return real;
}

inline std::int32_t IntegerCodec::decodeCorrector(Decoder& dec, SymbolModel& bits) {
  k_ = dec.decodeSymbol(bits);
  if (k_ == 0) return std::int32_t(dec.decodeBit(corrector0_));
  if (k_ >= 32) return corrMin_;
  std::int32_t c;
  if (k_ <= bitsHigh_) {
    c = std::int32_t(dec.decodeSymbol(corrector_[k_ - 1]));
  } else {
    const int k1 = int(k_ - bitsHigh_);
    c = std::int32_t(dec.decodeSymbol(corrector_[k_ - 1]));
    c = std::int32_t((std::uint32_t(c) << k1) | dec.readBits(k1));
  }
  // c is in [0, 2^k): the upper half are positive corrections, the lower half negative ones.
  if (c >= (1 << (k_ - 1)))
    c = std::int32_t(std::uint32_t(c) + 1);
  else
    c -= std::int32_t((1u << k_) - 1);
  return c;
}

}  // namespace dc3dcd::laz
