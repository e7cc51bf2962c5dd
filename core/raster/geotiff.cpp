#include "raster/geotiff.h"

#include <filesystem>

#include "common/engine_module.h"
#include "common/error.h"
#include "raster/geotiff_backend.h"

namespace dc3dcd {

namespace {

using Loaded = LoadedBackend<geotiff::GeoTiffBackend>;

const Loaded& module() {
  static const Loaded loaded = loadBackend<geotiff::GeoTiffBackend>(
      geotiff::kModuleFile, geotiff::kEntry, geotiff::kBackendVersion,
      "GeoTIFF needs GDAL, and this dc3dcd was built without it (install libgdal-dev and rebuild; "
      "packaging/install-deps.sh does)");
  return loaded;
}

const geotiff::GeoTiffBackend& backend() {
  const Loaded& l = module();
  if (!l.backend) throw Error(l.why);
  return *l.backend;
}

}  // namespace

bool geoTiffAvailable(std::string* why) {
  if (why) *why = module().why;
  return module().backend != nullptr;
}

std::string geoTiffLibrary() { return backend().library(); }

std::string writeGeoTiff(const std::string& path, const RasterGrid& grid, const std::vector<float>& values,
                         const std::string& crs, double noData) {
  if (values.size() != grid.cells())
    throw Error(path + ": " + std::to_string(values.size()) + " values for a " + std::to_string(grid.cols) + " x " +
                std::to_string(grid.rows) + " raster");
  const geotiff::GeoTiffBackend& b = backend();
  // GDAL writes in place; the temporary keeps a failure from leaving half a GeoTIFF under `path`.
  const std::filesystem::path target(path);
  const std::string tmp = (target.parent_path() / ("." + target.filename().string() + ".tmp.tif")).string();
  const std::array<double, 6> gt = grid.geoTransform();
  std::string warning, error;
  if (!b.write(tmp, grid.cols, grid.rows, gt.data(), values.data(), noData, crs, &warning, &error)) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw Error(path + ": cannot write the GeoTIFF: " + error);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw Error(path + ": cannot write the GeoTIFF: " + why);
  }
  return warning;
}

}  // namespace dc3dcd
