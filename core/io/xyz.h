// Text point clouds (XYZ / CSV / TXT / PTS): optional header line of column names, columns
// separated by spaces, tabs, commas or semicolons; the first three columns are x y z unless the
// header names them; other named columns become attributes (standard names mapped: Intensity,
// ReturnNumber, Classification, R G B, ...).
#pragma once

#include "io/cloud_io.h"

namespace dc3dcd {

PointCloud readXyz(const std::string& path, Progress& progress = noProgress());
void writeXyz(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {},
              Progress& progress = noProgress());

}  // namespace dc3dcd
