// `dc3dcd dsm E1 E2 -o DIR`: the DSMs of both epochs on one grid (raster/dsm.h) written as
// GeoTIFFs with the epochs' CRS (dsm_epoch1.tif, dsm_epoch2.tif; GDAL, optional) and as grey
// previews on one height scale (dsm_epoch1.png, dsm_epoch2.png), with dsm.json saying what was
// done. Without GDAL the previews and the JSON are still written and the result says why the
// GeoTIFFs are not.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "raster/dsm.h"

namespace dc3dcd {

struct DsmOutputs {
  std::vector<std::string> written;  // the files, in order
  std::string geoTiffMissing;        // why no GeoTIFF ("" when written)
  std::vector<std::string> warnings;
  nlohmann::json summary;            // what dsm.json holds
};

// The CRS of the pair as the files gave it (epoch 1's; epoch 2's when epoch 1 has none).
std::string pairCrs(const EpochPair& pair);

// Writes the rasters of `dsm` into the folder `dir` (created when missing).
DsmOutputs writeDsmOutputs(const DsmPair& dsm, const std::string& crs, const std::string& dir);

}  // namespace dc3dcd
