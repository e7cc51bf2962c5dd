// Model updates, stream start/flush and the integer codec's set-up (LASzip's rules, see laz_coder.h).
#include "io/laz_coder.h"

namespace dc3dcd::laz {

namespace {
constexpr std::uint32_t kBitMaxCount = 1u << kBitLengthShift;
constexpr std::uint32_t kSymbolMaxCount = 1u << kSymbolLengthShift;
}  // namespace

void BitModel::update() {
  if ((bitCount_ += updateCycle_) > kBitMaxCount) {
    bitCount_ = (bitCount_ + 1) >> 1;
    bit0Count_ = (bit0Count_ + 1) >> 1;
    if (bit0Count_ == bitCount_) ++bitCount_;
  }
  const std::uint32_t scale = 0x80000000u / bitCount_;
  bit0Prob_ = (bit0Count_ * scale) >> (31 - kBitLengthShift);
  updateCycle_ = (5 * updateCycle_) >> 2;
  if (updateCycle_ > 64) updateCycle_ = 64;
  untilUpdate_ = updateCycle_;
}

SymbolModel::SymbolModel(std::uint32_t symbols, bool forDecoding) : symbols_(symbols) {
  if (symbols < 2 || symbols > 2048) throw std::logic_error("LAZ symbol model: bad alphabet size");
  lastSymbol_ = symbols - 1;
  if (forDecoding && symbols > 16) {
    std::uint32_t tableBits = 3;
    while (symbols > (1u << (tableBits + 2))) ++tableBits;
    tableSize_ = 1u << tableBits;
    tableShift_ = kSymbolLengthShift - tableBits;
    table_.assign(tableSize_ + 2, 0);
  }
  distribution_.assign(symbols, 0);
  count_.assign(symbols, 0);
  reset();
}

void SymbolModel::reset() {
  totalCount_ = 0;
  updateCycle_ = symbols_;
  for (std::uint32_t& c : count_) c = 1;
  update();
  untilUpdate_ = updateCycle_ = (symbols_ + 6) >> 1;
}

void SymbolModel::update() {
  if ((totalCount_ += updateCycle_) > kSymbolMaxCount) {
    totalCount_ = 0;
    for (std::uint32_t& c : count_) totalCount_ += (c = (c + 1) >> 1);
  }
  std::uint32_t sum = 0, s = 0;
  const std::uint32_t scale = 0x80000000u / totalCount_;
  if (table_.empty()) {
    for (std::uint32_t k = 0; k < symbols_; ++k) {
      distribution_[k] = (scale * sum) >> (31 - kSymbolLengthShift);
      sum += count_[k];
    }
  } else {
    for (std::uint32_t k = 0; k < symbols_; ++k) {
      distribution_[k] = (scale * sum) >> (31 - kSymbolLengthShift);
      sum += count_[k];
      const std::uint32_t w = distribution_[k] >> tableShift_;
      while (s < w) table_[++s] = k - 1;
    }
    table_[0] = 0;
    while (s <= tableSize_) table_[++s] = symbols_ - 1;
  }
  updateCycle_ = (5 * updateCycle_) >> 2;
  const std::uint32_t maxCycle = (symbols_ + 6) << 3;
  if (updateCycle_ > maxCycle) updateCycle_ = maxCycle;
  untilUpdate_ = updateCycle_;
}

void Decoder::init(const std::uint8_t* begin, const std::uint8_t* end) {
  begin_ = p_ = begin;
  end_ = end;
  overrun_ = 0;
  length_ = kMaxLength;
  value_ = 0;
  for (int i = 0; i < 4; ++i) value_ = (value_ << 8) | nextByte();
  if (value_ >= length_)
    throw CorruptData("an arithmetic-coded stream starts with FF FF FF FF, which no LAZ encoder writes");
}

void Encoder::init() {
  out_.clear();
  base_ = 0;
  length_ = kMaxLength;
}

void Encoder::propagateCarry() {
  for (std::size_t i = out_.size(); i-- > 0;) {
    if (out_[i] != 0xFF) {
      ++out_[i];
      return;
    }
    out_[i] = 0;
  }
}

void Encoder::done() {
  const std::uint32_t before = base_;
  bool anotherByte = true;
  if (length_ > 2 * kMinLength) {
    base_ += kMinLength;
    length_ = kMinLength >> 1;
  } else {
    base_ += kMinLength >> 1;
    length_ = kMinLength >> 9;
    anotherByte = false;
  }
  if (before > base_) propagateCarry();
  renormalize();
  // Padding so that the decoder's 4-byte look-ahead stays inside the stream.
  out_.push_back(0);
  out_.push_back(0);
  if (anotherByte) out_.push_back(0);
}

IntegerCodec::IntegerCodec(std::uint32_t bits, std::uint32_t contexts, std::uint32_t bitsHigh,
                           std::uint32_t range)
    : bits_(bits), contexts_(contexts), bitsHigh_(bitsHigh), range_(range) {
  if (range) {
    corrBits_ = 0;
    corrRange_ = range;
    while (range) {
      range >>= 1;
      ++corrBits_;
    }
    if (corrRange_ == (1u << (corrBits_ - 1))) --corrBits_;
    corrMin_ = -std::int32_t(corrRange_ / 2);
    corrMax_ = std::int32_t(std::int64_t(corrMin_) + corrRange_ - 1);
  } else if (bits && bits < 32) {
    corrBits_ = bits;
    corrRange_ = 1u << bits;
    corrMin_ = -std::int32_t(corrRange_ / 2);
    corrMax_ = std::int32_t(std::int64_t(corrMin_) + corrRange_ - 1);
  } else {
    corrBits_ = 32;
    corrRange_ = 0;
    corrMin_ = INT32_MIN;
    corrMax_ = INT32_MAX;
  }
}

void IntegerCodec::init(bool forDecoding) {
  mBits_.clear();
  corrector_.clear();
  mBits_.reserve(contexts_);
  for (std::uint32_t i = 0; i < contexts_; ++i) mBits_.emplace_back(corrBits_ + 1, forDecoding);
  corrector0_.reset();
  corrector_.reserve(corrBits_);
  for (std::uint32_t i = 1; i <= corrBits_; ++i)
    corrector_.emplace_back(i <= bitsHigh_ ? 1u << i : 1u << bitsHigh_, forDecoding);
}

void IntegerCodec::initDecoding() { init(true); }
void IntegerCodec::initEncoding() { init(false); }

void IntegerCodec::encode(Encoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context) {
  std::int32_t corr = std::int32_t(std::uint32_t(real) - std::uint32_t(pred));
  if (corr < corrMin_)
    corr = std::int32_t(std::uint32_t(corr) + corrRange_);
  else if (corr > corrMax_)
    corr = std::int32_t(std::uint32_t(corr) - corrRange_);
  encodeCorrector(enc, corr, mBits_[context]);
}

void IntegerCodec::encodeCorrector(Encoder& enc, std::int32_t c, SymbolModel& bits) {
  // k = number of bits of |c| (of c - 1 for positive c): the symbol of the class model.
  std::uint32_t c1 = c <= 0 ? std::uint32_t(0) - std::uint32_t(c) : std::uint32_t(c) - 1;
  k_ = 0;
  while (c1) {
    c1 >>= 1;
    ++k_;
  }
  enc.encodeSymbol(bits, k_);
  if (k_ == 0) {
    enc.encodeBit(corrector0_, std::uint32_t(c));
    return;
  }
  if (k_ >= 32) return;
  std::uint32_t v = c < 0 ? std::uint32_t(c) + ((1u << k_) - 1) : std::uint32_t(c) - 1;
  if (k_ <= bitsHigh_) {
    enc.encodeSymbol(corrector_[k_ - 1], v);
  } else {
    const int k1 = int(k_ - bitsHigh_);
    const std::uint32_t low = v & ((1u << k1) - 1);
    enc.encodeSymbol(corrector_[k_ - 1], v >> k1);
    enc.writeBits(k1, low);
  }
}

}  // namespace dc3dcd::laz
