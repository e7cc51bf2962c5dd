// The seam between raster/geotiff.h and GDAL, which lives in the module dc3dcd-gdal.so
// (raster/gdal/) so that only the commands writing a GeoTIFF load GDAL and its ~100 libraries.
// The module exports one C function returning a GeoTiffBackend; nothing else crosses, no
// exception either (a call reports its failure in `error`), and it needs no symbol of the engine.
#pragma once

#include <string>

namespace dc3dcd::geotiff {

inline constexpr int kBackendVersion = 1;
inline constexpr const char* kModuleFile = "dc3dcd-gdal.so";
inline constexpr const char* kEntry = "dc3dcd_geotiff_backend";

class GeoTiffBackend {
 public:
  virtual ~GeoTiffBackend() = default;
  virtual int version() const = 0;
  virtual std::string library() const = 0;  // e.g. "GDAL 3.6.2"
  // One Float32 band, cols × rows row by row from the top, `noData` declared when finite;
  // geoTransform as GDAL's; `crs` WKT or "EPSG:n" ("" for none: written without a CRS; one GDAL
  // cannot read is reported in `warning` and left out). Deflate-compressed, tiled.
  virtual bool write(const std::string& path, int cols, int rows, const double geoTransform[6], const float* values,
                     double noData, const std::string& crs, std::string* warning, std::string* error) const = 0;
};

}  // namespace dc3dcd::geotiff

extern "C" const dc3dcd::geotiff::GeoTiffBackend* dc3dcd_geotiff_backend();
