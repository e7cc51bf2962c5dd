// PLY reader and writer: ascii, binary little and big endian; any vertex properties in any order
// and type; the point element may be called `vertex` or `params` (Urb3DCD: x y z label_ch,
// feature files add f0..f9); faces and other elements are skipped.
#pragma once

#include "io/cloud_io.h"

namespace dc3dcd {

PointCloud readPly(const std::string& path, Progress& progress = noProgress());
void writePly(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {},
              Progress& progress = noProgress());

}  // namespace dc3dcd
