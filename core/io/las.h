// LAS 1.0–1.4 reader and writer (our own: Debian 12 has no PDAL, LASzip or libLAS).
// Point formats 0–10 are read (waveform packets ignored with a warning); 0–3 and 6–8 written.
// VLRs/EVLRs are kept and written back; the extra-bytes VLR is read into typed attribute
// channels and regenerated from them on write. LAZ gets a clear "compressed, not yet readable".
#pragma once

#include <functional>
#include <memory>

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

// What writeLas chooses a point format, version, scale and offset from, merged over a cloud's
// parts as over the whole: the standard fields' largest values, whether GPS time, RGB or NIR is
// present, the count and absolute box of the points, and the box of those that are off their
// source's records (all of them when the cloud keeps none).
struct LasContent {
  std::size_t points = 0;
  double maxClass = 0, maxReturn = 0, maxReturns = 0, maxChannel = 0, maxOverlap = 0;
  bool gps = false, rgb = false, nir = false;
  Box3d box, offGrid;
  static LasContent of(const PointCloud& cloud);
  void merge(const LasContent& other);
};

// A LAS/LAZ file written from parts of a cloud: part point k goes to point at[k] of the file.
// commit() leaves what writeLas writes of the whole cloud, byte for byte, while only one part is
// held. LAS records go straight to their places; LAZ records go to a scratch file beside the
// output and are compressed in order at commit.
// - `layout`: any part, for the channels, header, origin rule and source grid that every part
//   shares (each part is checked against it).
// - `planned`: the whole cloud's LasContent, known before its points (for example from a scan of
//   the file they were read from). It chooses the format.
// commit() throws Error naming `path` when the parts' own content would have chosen another format,
// scale or offset, or when a point was not written exactly once. Nothing is at `path` unless
// commit() succeeds.
class LasPartsWriter {
 public:
  LasPartsWriter(const PointCloud& layout, const LasContent& planned, const std::string& path,
                 const WriteOptions& options = {});
  ~LasPartsWriter();
  LasPartsWriter(const LasPartsWriter&) = delete;
  LasPartsWriter& operator=(const LasPartsWriter&) = delete;
  void write(const PointCloud& part, const std::vector<std::uint32_t>& at);
  void commit(Progress& progress = noProgress());

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace dc3dcd
