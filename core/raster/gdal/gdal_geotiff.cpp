// The GeoTIFF writer on GDAL (the module dc3dcd-gdal.so; raster/geotiff_backend.h).
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <mutex>

#include "raster/geotiff_backend.h"

namespace {

// GDAL's messages reach the user through `error` (one line naming the file), not its own stderr.
struct QuietGdal {
  QuietGdal() { CPLPushErrorHandler(CPLQuietErrorHandler); }
  ~QuietGdal() { CPLPopErrorHandler(); }
};

class GdalGeoTiff final : public dc3dcd::geotiff::GeoTiffBackend {
 public:
  int version() const override { return dc3dcd::geotiff::kBackendVersion; }
  std::string library() const override { return std::string("GDAL ") + GDALVersionInfo("RELEASE_NAME"); }

  bool write(const std::string& path, int cols, int rows, const double geoTransform[6], const float* values,
             double noData, const std::string& crs, std::string* warning, std::string* error) const override {
    static std::once_flag registered;
    std::call_once(registered, [] { GDALRegister_GTiff(); });
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) return fail(error, "GDAL has no GTiff driver");
    const QuietGdal quiet;
    CPLErrorReset();
    char** options = nullptr;
    options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
    options = CSLSetNameValue(options, "PREDICTOR", "3");  // floating-point predictor
    options = CSLSetNameValue(options, "TILED", "YES");
    GDALDataset* ds = driver->Create(path.c_str(), cols, rows, 1, GDT_Float32, options);
    CSLDestroy(options);
    if (!ds) return fail(error, CPLGetLastErrorMsg());
    bool ok = ds->SetGeoTransform(const_cast<double*>(geoTransform)) == CE_None;
    if (ok && !crs.empty()) {
      OGRSpatialReference srs;
      if (srs.SetFromUserInput(crs.c_str()) == OGRERR_NONE) {
        ok = ds->SetSpatialRef(&srs) == CE_None;
      } else if (warning) {
        *warning = "GDAL cannot read the CRS '" + crs.substr(0, 80) + "': the GeoTIFF has none";
      }
    }
    GDALRasterBand* band = ds->GetRasterBand(1);
    if (ok && std::isfinite(noData)) ok = band->SetNoDataValue(noData) == CE_None;
    if (ok)
      ok = band->RasterIO(GF_Write, 0, 0, cols, rows, const_cast<float*>(values), cols, rows, GDT_Float32, 0, 0) == CE_None;
    const std::string message = ok ? "" : CPLGetLastErrorMsg();
    GDALClose(ds);  // flushes
    if (!ok) return fail(error, message);
    if (CPLGetLastErrorType() >= CE_Failure) return fail(error, CPLGetLastErrorMsg());
    return true;
  }

 private:
  static bool fail(std::string* error, const std::string& why) {
    if (error) *error = why.empty() ? "GDAL failed" : why;
    return false;
  }
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const dc3dcd::geotiff::GeoTiffBackend* dc3dcd_geotiff_backend() {
  static const GdalGeoTiff backend;
  return &backend;
}
