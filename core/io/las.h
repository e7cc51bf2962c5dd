// LAS 1.0–1.4 reader and writer (our own: Debian 12 has no PDAL, LASzip or libLAS).
// Point formats 0–10 are read (waveform packets ignored with a warning); 0–3 and 6–8 written.
// VLRs/EVLRs are kept and written back; the extra-bytes VLR is read into typed attribute
// channels and regenerated from them on write. LAZ gets a clear "compressed, not yet readable".
#pragma once

#include <functional>

#include "io/cloud_io.h"

namespace dc3dcd {

PointCloud readLas(const std::string& path, Progress& progress = noProgress());
// Header, VLRs and extra-bytes schema only, validated against the file size (for `info`).
CloudInfo inspectLas(const std::string& path);
// Reads the records a block at a time (tens of thousands of points, never the whole file) and
// hands each block to `visit` in file order, as a cloud with readLas's channels, origin and
// positions for those points (visit may rebase or move it; the next block starts afresh). A grid
// finer than float32 offsets hold (where readLas keeps the X, Y, Z records) is an Error naming
// the file. `warn`: log the header's warnings and a header box that differs from the points'.
// `wanted` (if set) is asked of each block (its first point, its count): false skips it, unread
// where the format allows (LAS; LAZ with a chunk table: not decompressed); a block it accepts is
// visited before the next is asked of. The blocks are the same at every scan of the file by one
// process.
using BlockFilter = std::function<bool(std::size_t first, std::size_t count)>;
void scanLas(const std::string& path, const std::function<void(PointCloud&)>& visit,
             Progress& progress = noProgress(), bool warn = true, const BlockFilter& wanted = nullptr);
void writeLas(const PointCloud& cloud, const std::string& path, const WriteOptions& options = {},
              Progress& progress = noProgress());

}  // namespace dc3dcd
