// LAS 1.0–1.4 reader and writer (our own: Debian 12 has no PDAL, LASzip or libLAS).
// Point formats 0–10 are read (waveform packets ignored with a warning); 0–3 and 6–8 written.
// VLRs/EVLRs are kept and written back; the extra-bytes VLR is read into typed attribute
// channels and regenerated from them on write. LAZ gets a clear "compressed, not yet readable".
#pragma once

#include "io/cloud_io.h"

namespace dc3dcd {

PointCloud readLas(const std::string& path, Progress& progress = noProgress());
// Header, VLRs and extra-bytes schema only, validated against the file size (for `info`).
CloudInfo inspectLas(const std::string& path);
void writeLas(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {},
              Progress& progress = noProgress());

}  // namespace dc3dcd
