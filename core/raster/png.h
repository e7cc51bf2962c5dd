// Preview images: an 8-bit PNG written without any library (zlib "stored" blocks, no
// compression: a preview of a 150 m tile at 0.5 m is 90 kB), so that `dc3dcd dsm` writes its
// previews in a build without GDAL too; and the grey rendering of a height raster.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dc3dcd {

// `pixels`: width × height × channels bytes row by row from the top; channels 1 (grey) or 3
// (RGB). Written atomically; throws Error naming the file.
void writePng(const std::string& path, int width, int height, int channels, const std::vector<std::uint8_t>& pixels);

// Heights to grey: `lo` black, `hi` white, linear between, NaN black.
std::vector<std::uint8_t> greyOfHeights(const std::vector<double>& heights, double lo, double hi);

}  // namespace dc3dcd
