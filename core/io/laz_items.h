// The LASzip "version 2" item codecs of LAS 1.0–1.3 point records (point formats 0–5): POINT10
// (the 20 standard bytes), GPSTIME11, RGB12 and BYTE (extra bytes). Each keeps the previous item
// and its contexts; init() starts a chunk from the first point, which a chunk stores raw. The same
// class decodes and encodes: both sides must evolve identical state.
#pragma once

#include <array>
#include <cstring>
#include <cstdint>
#include <memory>
#include <vector>

#include "io/laz_coder.h"

namespace dc3dcd::laz {

// Running median of the last five values (LASzip's StreamingMedian5), the x/y predictor.
class Median5 {
 public:
  void init() {
    v_ = {0, 0, 0, 0, 0};
    high_ = true;
  }
  void add(std::int32_t v);
  std::int32_t get() const { return v_[2]; }

 private:
  std::array<std::int32_t, 5> v_{};
  bool high_ = true;
};

// Contexts per (number of returns n, return number r): 16 for x/y/intensity, 8 levels for z.
extern const std::uint8_t kNumberReturnMap[8][8];
extern const std::uint8_t kNumberReturnLevel[8][8];

class Point10v2 {
 public:
  explicit Point10v2(bool forDecoding);
  void init(const std::uint8_t* item);
  void decode(Decoder& dec, std::uint8_t* item);
  void encode(Encoder& enc, const std::uint8_t* item);

 private:
  SymbolModel& lazy(std::vector<std::unique_ptr<SymbolModel>>& models, std::uint8_t at);
  bool forDecoding_;
  std::uint8_t last_[20];
  std::uint16_t lastIntensity_[16];
  std::int32_t lastHeight_[8];
  Median5 lastXDiff_[16], lastYDiff_[16];
  SymbolModel changed_;
  SymbolModel scanAngle_[2];
  std::vector<std::unique_ptr<SymbolModel>> bitByte_, classification_, userData_;  // per last value
  IntegerCodec intensity_, pointSource_, dx_, dy_, z_;
};

// Also the GPS time layer of point14 v3 (`layered`): the same coder without the "unchanged"
// symbols (a layered point says whether its time changed), so its codes sit one lower.
class GpsTime11v2 {
 public:
  explicit GpsTime11v2(bool forDecoding, bool layered = false);
  void init(const std::uint8_t* item);
  void decode(Decoder& dec, std::uint8_t* item);
  void encode(Encoder& enc, const std::uint8_t* item);

 private:
  void decodeNewSequence(Decoder& dec);
  bool forDecoding_, layered_;
  SymbolModel multi_, zeroDiff_;
  IntegerCodec ic_;
  std::uint32_t last_ = 0, next_ = 0;
  std::int64_t lastTime_[4];
  std::int32_t lastDiff_[4];
  std::int32_t extremeCounter_[4];
};

class Rgb12v2 {
 public:
  explicit Rgb12v2(bool forDecoding);
  void init(const std::uint8_t* item);
  void decode(Decoder& dec, std::uint8_t* item) {
    decodeFrom(dec, last_, item);
    std::memcpy(last_, item, 6);
  }
  void encode(Encoder& enc, const std::uint8_t* item) {
    encodeFrom(enc, last_, item);
    std::memcpy(last_, item, 6);
  }
  // With the previous colour given (point14 v3 predicts from another channel's colour at times).
  void decodeFrom(Decoder& dec, const std::uint16_t* last, std::uint8_t* item);
  void encodeFrom(Encoder& enc, const std::uint16_t* last, const std::uint8_t* item);
  const std::uint16_t* last() const { return last_; }

 private:
  SymbolModel used_;
  std::vector<SymbolModel> diff_;  // 6: low and high byte of r, g, b
  std::uint16_t last_[3];
};

class Bytev2 {
 public:
  Bytev2(std::size_t count, bool forDecoding);
  void init(const std::uint8_t* item);
  void decode(Decoder& dec, std::uint8_t* item);
  void encode(Encoder& enc, const std::uint8_t* item);

 private:
  bool forDecoding_;
  std::vector<SymbolModel> models_;
  std::vector<std::uint8_t> last_;
};

}  // namespace dc3dcd::laz
