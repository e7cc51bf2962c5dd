#include "raster/png.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "common/atomic_file.h"
#include "common/error.h"

namespace dc3dcd {

namespace {

std::uint32_t crc32(const std::uint8_t* p, std::size_t n, std::uint32_t crc = 0) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

void putBigEndian(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(std::uint8_t(v >> s));
}

void chunk(std::vector<std::uint8_t>& png, const char type[4], const std::vector<std::uint8_t>& data) {
  putBigEndian(png, std::uint32_t(data.size()));
  const std::size_t start = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  putBigEndian(png, crc32(png.data() + start, png.size() - start));
}

// A zlib stream of stored (uncompressed) deflate blocks.
std::vector<std::uint8_t> zlibStored(const std::vector<std::uint8_t>& raw) {
  std::vector<std::uint8_t> z{0x78, 0x01};
  std::size_t at = 0;
  do {
    const std::size_t n = std::min<std::size_t>(raw.size() - at, 65535);
    z.push_back(at + n == raw.size() ? 1 : 0);  // BFINAL, BTYPE 00
    z.push_back(std::uint8_t(n));
    z.push_back(std::uint8_t(n >> 8));
    z.push_back(std::uint8_t(~n));
    z.push_back(std::uint8_t(~n >> 8));
    z.insert(z.end(), raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(at + n));
    at += n;
  } while (at < raw.size());
  std::uint32_t a = 1, b = 0;  // Adler-32
  for (std::uint8_t c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  putBigEndian(z, (b << 16) | a);
  return z;
}

}  // namespace

void writePng(const std::string& path, int width, int height, int channels, const std::vector<std::uint8_t>& pixels) {
  if (width < 1 || height < 1 || (channels != 1 && channels != 3) ||
      pixels.size() != std::size_t(width) * std::size_t(height) * std::size_t(channels))
    throw Error(path + ": a PNG of " + std::to_string(width) + " x " + std::to_string(height) + " x " +
                std::to_string(channels) + " from " + std::to_string(pixels.size()) + " bytes");
  const std::size_t stride = std::size_t(width) * std::size_t(channels);
  std::vector<std::uint8_t> raw;
  raw.reserve((stride + 1) * std::size_t(height));
  for (int r = 0; r < height; ++r) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), pixels.begin() + std::ptrdiff_t(r * stride), pixels.begin() + std::ptrdiff_t((r + 1) * stride));
  }
  std::vector<std::uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  putBigEndian(ihdr, std::uint32_t(width));
  putBigEndian(ihdr, std::uint32_t(height));
  ihdr.insert(ihdr.end(), {8, std::uint8_t(channels == 1 ? 0 : 2), 0, 0, 0});
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", zlibStored(raw));
  chunk(png, "IEND", {});
  AtomicFile f(path);
  f.stream().write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  f.commit();
}

std::vector<std::uint8_t> greyOfHeights(const std::vector<double>& heights, double lo, double hi) {
  std::vector<std::uint8_t> g(heights.size(), 0);
  const double span = hi > lo ? hi - lo : 1.0;
  for (std::size_t i = 0; i < heights.size(); ++i)
    if (std::isfinite(heights[i])) g[i] = std::uint8_t(std::lround(255.0 * std::clamp((heights[i] - lo) / span, 0.0, 1.0)));
  return g;
}

}  // namespace dc3dcd
