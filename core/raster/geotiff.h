// GeoTIFF output of a raster (QGIS and every GIS open it), through GDAL in the optional module
// dc3dcd-gdal.so (raster/geotiff_backend.h). A build without libgdal-dev has no module: then
// geoTiffAvailable() is false and says why, and writeGeoTiff throws that as an Error.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "raster/dsm.h"

namespace dc3dcd {

bool geoTiffAvailable(std::string* why = nullptr);
std::string geoTiffLibrary();  // "GDAL 3.6.2"

// One Float32 band on `grid`, written atomically (a temporary beside `path`, renamed on success).
// `crs` as the LAS gave it (WKT or "EPSG:n"; "" for none). Returns a warning ("" when none),
// e.g. a CRS GDAL could not read.
std::string writeGeoTiff(const std::string& path, const RasterGrid& grid, const std::vector<float>& values,
                         const std::string& crs, double noData = std::numeric_limits<double>::quiet_NaN());

}  // namespace dc3dcd
