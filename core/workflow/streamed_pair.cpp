#include "workflow/streamed_pair.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "common/error.h"
#include "common/log.h"
#include "features/change_context.h"
#include "geometry/smrf.h"
#include "io/crs.h"
#include "io/las.h"

namespace dc3dcd {

namespace {

double absolute(const PointCloud& c, std::size_t i, int axis) { return c.origin()[axis] + double(c.positions()[3 * i + axis]); }

// One file's first pass: its channels and header (no points), and the float box of its points
// on the origin its reader chose.
struct FileBox {
  PointCloud head;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
  bool any = false;
  StreamedPair::BlockBoxes blocks;
  std::size_t points = 0;
};

FileBox scanBox(const std::string& path, Progress& progress) {
  FileBox b;
  std::size_t first = 0;
  scanLas(path, [&](PointCloud& block) {
    if (!b.any) b.head = block.subset({});
    b.any = true;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (std::size_t i = 0; i < block.size(); ++i) {
      lo = lo.cwiseMin(block.offsetAt(i));
      hi = hi.cwiseMax(block.offsetAt(i));
    }
    b.lo = b.lo.cwiseMin(lo);
    b.hi = b.hi.cwiseMax(hi);
    Box3d box;
    box.min = block.origin() + lo.cast<double>();
    box.max = block.origin() + hi.cast<double>();
    b.blocks.push_back({first, box});
    first += block.size();
  }, progress);
  b.points = first;
  if (!b.any) throwFileError(path, "the epoch has no points");
  return b;
}

// A float offset moved to another origin, as PointCloud::rebase moves it. Rounding is monotone,
// so the moved box of the points is the box of the moved points.
float moved(float f, double shift) { return float(double(f) + shift); }

}  // namespace

bool StreamedPair::canStream(const std::string& path1, const std::string& path2) {
  return canStream(std::vector<std::string>{path1}, std::vector<std::string>{path2});
}

bool StreamedPair::canStream(const std::vector<std::string>& files1, const std::vector<std::string>& files2) {
  const auto las = [](const std::string& p) {
    const FileFormat f = sniffFormat(p);
    return f == FileFormat::Las || f == FileFormat::Laz;
  };
  return !files1.empty() && !files2.empty() && std::all_of(files1.begin(), files1.end(), las) &&
         std::all_of(files2.begin(), files2.end(), las);
}

namespace {

std::string mosaicName(const std::vector<std::string>& files) {
  if (files.size() == 1) return files[0];
  return files[0] + " (and " + std::to_string(files.size() - 1) + " more tile" + (files.size() > 2 ? "s" : "") + ")";
}

// A mosaic's files of one epoch are read as one cloud: the same channels, in the same order, and
// the same scale (the windows carry the first file's header), the same CRS.
void requireOneCloud(PointCloud& first, PointCloud& other, const std::string& firstPath, const std::string& otherPath) {
  bool same = first.attributes().size() == other.attributes().size();
  for (std::size_t a = 0; same && a < first.attributes().size(); ++a)
    same = first.attributes()[a].name() == other.attributes()[a].name() && first.attributes()[a].type() == other.attributes()[a].type();
  if (!same) throw MosaicMismatch(otherPath + ": its point channels differ from " + firstPath + "'s");
  if (first.header().scale != other.header().scale) throw MosaicMismatch(otherPath + ": its scale differs from " + firstPath + "'s");
  reconcileEpochCrs(first, other, firstPath, otherPath, false);
}

// Tiles whose epoch-2 points overlap in plan (tiles cut with buffers, a part of a tile beside
// it) hold points twice: read as one cloud, their neighbourhoods would count them twice.
void requireApart(const std::vector<Box3d>& boxes, const std::vector<std::string>& paths) {
  for (std::size_t a = 0; a < boxes.size(); ++a)
    for (std::size_t b = a + 1; b < boxes.size(); ++b)
      if (boxes[a].interiorsOverlapXY(boxes[b]))
        throw MosaicMismatch(paths[b] + " overlaps " + paths[a] + " in plan (tiles with buffers?)");
}

}  // namespace

StreamedPair::StreamedPair(std::string path1, std::string path2, double tileSize, bool features,
                           const FeatureOptions& options, Progress& progress)
    : StreamedPair(std::vector<std::string>{std::move(path1)}, std::vector<std::string>{std::move(path2)}, tileSize,
                   features, options, progress) {}

StreamedPair::StreamedPair(std::vector<std::string> files1, std::vector<std::string> files2, double tileSize,
                           bool features, const FeatureOptions& options, Progress& progress, const Box3d* dtmArea)
    : files_{std::move(files1), std::move(files2)}, features_(features), options_(options) {
  if (files_[0].empty() || files_[1].empty()) throw Error("streamed pair: an epoch without files (internal)");
  path1_ = mosaicName(files_[0]);
  path2_ = mosaicName(files_[1]);
  SubProgress boxes(progress, 0.0, 0.2), dtms(progress, 0.2, 1.0);
  std::vector<FileBox> files[2];
  for (int e = 0; e < 2; ++e)
    for (const std::string& f : files_[e]) files[e].push_back(scanBox(f, boxes));
  Box3d box[2];
  for (int e = 0; e < 2; ++e)
    for (std::size_t f = 0; f < files[e].size(); ++f) {
      Box3d b;
      b.min = files[e][f].head.origin() + files[e][f].lo.cast<double>();
      b.max = files[e][f].head.origin() + files[e][f].hi.cast<double>();
      fileBoxes_[e].push_back(b);
      if (f == 0) box[e] = b;
      else box[e].extend(b);
    }
  origin_ = EpochPair::sharedOrigin(box[0], box[1], path1_, path2_);
  requireApart(fileBoxes_[1], files_[1]);
  for (int e = 0; e < 2; ++e) {
    for (std::size_t f = 1; f < files[e].size(); ++f)
      requireOneCloud(files[e][0].head, files[e][f].head, files_[e][0], files_[e][f]);
    for (FileBox& f : files[e]) blocks_[e].push_back(std::move(f.blocks)), filePoints_[e].push_back(f.points);
    heads_[e] = files[e][0].head;
    heads_[e].setOrigin(origin_);  // no points: the origin windows are read on
  }
  pairBox_ = box[0];
  pairBox_.extend(box[1]);
  reconcileEpochCrs(files[0][0].head, files[1][0].head, files_[0][0], files_[1][0], false);

  // Each epoch's float box on the pair's origin: where the whole pair's rasters lie. Rounding is
  // monotone, so the smallest moved corner of the files is the moved corner of all their points.
  DtmExtent extent[2];
  for (int e = 0; e < 2; ++e)
    for (std::size_t f = 0; f < files[e].size(); ++f) {
      const Eigen::Vector3d shift = files[e][f].head.origin() - origin_;
      for (int d = 0; d < 3; ++d) {
        const float lo = moved(files[e][f].lo[d], shift[d]), hi = moved(files[e][f].hi[d], shift[d]);
        extent[e].lo[d] = f == 0 ? lo : std::min<double>(extent[e].lo[d], lo);
        if (d < 2) extent[e].hi[d] = f == 0 ? hi : std::max<double>(extent[e].hi[d], hi);
      }
    }
  // A tile's neighbourhood: its DTMs over the area alone (the moved floats of its corners).
  if (dtmArea)
    for (int e = 0; e < 2; ++e)
      for (int d = 0; d < 2; ++d) {
        extent[e].lo[d] = std::max<double>(extent[e].lo[d], float(dtmArea->min[d] - origin_[d]));
        extent[e].hi[d] = std::min<double>(extent[e].hi[d], float(dtmArea->max[d] - origin_[d]));
        if (!(extent[e].lo[d] <= extent[e].hi[d])) throw Error("streamed pair: the DTM area misses the epoch's points (internal)");
      }
  const auto inDtm = [&](int e, const float* p) {
    return !dtmArea || (p[0] >= extent[e].lo[0] && p[0] <= extent[e].hi[0] && p[1] >= extent[e].lo[1] && p[1] <= extent[e].hi[1]);
  };
  Box3d pairBox2;
  pairBox2.min = origin_ + Eigen::Vector3d(extent[1].lo[0], extent[1].lo[1], extent[1].lo[2]);
  pairBox2.max = origin_ + Eigen::Vector3d(extent[1].hi[0], extent[1].hi[1], extent[1].lo[2]);  // plan only
  std::optional<TilePlanner> planner;
  if (tileSize > 0) planner.emplace(pairBox2, tileSize);

  for (int e = 0; e < 2; ++e) {
    SubProgress step(dtms, 0.5 * e, 0.5 * (e + 1));
    const bool dtm = features_ && !hasFeatureChannels(files[e][0].head);
    if (!dtm && (e == 0 || !planner)) continue;
    // The minimum z per SMRF cell (and epoch 2's tiles), then the surface, then the ground points.
    // The points' z are floats: so is their minimum, exactly (4 bytes a cell).
    SmrfGrid grid;
    std::vector<float> zMin;
    if (dtm) {
      grid = smrfGrid(extent[e].lo[0], extent[e].lo[1], extent[e].hi[0], extent[e].hi[1], options_.dtm.smrf);
      zMin.assign(grid.size(), std::numeric_limits<float>::quiet_NaN());
    }
    scanEpoch(e, [&](PointCloud& block) {
      block.rebase(origin_);
      const float* p = block.positions();
      for (std::size_t i = 0; i < block.size(); ++i) {
        if (e == 1 && planner) planner->add(absolute(block, i, 0), absolute(block, i, 1));
        if (!dtm || !inDtm(e, p + 3 * i)) continue;
        float& v = zMin[grid.cellOf(p[3 * i], p[3 * i + 1])];
        const float z = p[3 * i + 2];
        if (std::isnan(v) || z < v) v = z;
      }
    }, step, planner ? nullptr : dtmArea);
    if (!dtm) continue;
    // In strips of rows: SMRF's working rasters for one strip at a time, not the campaign; its
    // ground test in 8 bytes a cell.
    const SmrfGroundBand surface = smrfGroundBandInStrips(grid, zMin, options_.dtm.smrf, step);
    zMin = {};
    DtmRaster raster(extent[e], options_.dtm.cell);
    scanEpoch(e, [&](PointCloud& block) {
      block.rebase(origin_);
      const float* p = block.positions();
      for (std::size_t i = 0; i < block.size(); ++i)
        if (inDtm(e, p + 3 * i) && surface.isGround(p[3 * i], p[3 * i + 1], p[3 * i + 2]))
          raster.addGround(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    }, step, dtmArea);
    raster.finish();
    dtm_.resize(2, DtmRaster(DtmExtent{}, 1.0));
    dtm_[std::size_t(e)] = std::move(raster);
  }
  if (planner) tiles_ = planner->tiles();
}

void StreamedPair::scanEpoch(int epoch, const std::function<void(PointCloud&)>& visit, Progress& progress,
                             const Box3d* area) const {
  const std::vector<std::string>& files = files_[std::size_t(epoch)];
  for (std::size_t f = 0; f < files.size(); ++f) {
    SubProgress part(progress, double(f) / double(files.size()), double(f + 1) / double(files.size()));
    if (!area) {
      scanLas(files[f], visit, part, false);
      continue;
    }
    const double x0 = area->min.x(), y0 = area->min.y(), x1 = area->max.x(), y1 = area->max.y();
    if (!blockMeets(epoch, f, std::size_t(-1), x0, y0, x1, y1)) continue;
    scanLas(files[f], visit, part, false, [&](std::size_t at, std::size_t) { return blockMeets(epoch, f, at, x0, y0, x1, y1); });
  }
}

bool StreamedPair::blockMeets(int epoch, std::size_t file, std::size_t at, double x0, double y0, double x1, double y1) const {
  const auto meets = [&](const Box3d& box) {  // a metre wider for the rebasing's rounding
    return box.min.x() - 1 < x1 && box.max.x() + 1 >= x0 && box.min.y() - 1 < y1 && box.max.y() + 1 >= y0;
  };
  if (at == std::size_t(-1)) return meets(fileBoxes_[std::size_t(epoch)][file]);  // the whole file
  const BlockBoxes& boxes = blocks_[std::size_t(epoch)][file];
  const auto b = std::lower_bound(boxes.begin(), boxes.end(), at, [](const auto& e, std::size_t v) { return e.first < v; });
  return b == boxes.end() || b->first != at || meets(b->second);
}

PointCloud StreamedPair::readWindow(int epoch, double x0, double y0, double x1, double y1, Progress& progress,
                                   std::vector<std::uint32_t>* fileOf, std::vector<std::uint32_t>* pointOf) const {
  PointCloud out = heads_[epoch];
  if (fileOf) fileOf->clear();
  if (pointOf) pointOf->clear();
  std::vector<std::uint32_t> keep;
  const std::vector<std::string>& files = files_[std::size_t(epoch)];
  for (std::size_t f = 0; f < files.size(); ++f) {
    // A file or a block whose box (from the first pass) misses the window is not decoded.
    if (!blockMeets(epoch, f, std::size_t(-1), x0, y0, x1, y1)) continue;
    std::size_t first = 0;  // the visited block's first point (scanLas visits a wanted block before asking of the next)
    const auto wanted = [&](std::size_t at, std::size_t) {
      first = at;
      return blockMeets(epoch, f, at, x0, y0, x1, y1);
    };
    scanLas(files[f], [&](PointCloud& block) {
      block.rebase(origin_);
      keep.clear();
      for (std::size_t i = 0; i < block.size(); ++i) {
        const double x = absolute(block, i, 0), y = absolute(block, i, 1);
        if (x >= x0 && x < x1 && y >= y0 && y < y1) keep.push_back(std::uint32_t(i));
      }
      out.append(block, keep);
      if (fileOf) fileOf->insert(fileOf->end(), keep.size(), std::uint32_t(f));
      if (pointOf)
        for (const std::uint32_t i : keep) pointOf->push_back(std::uint32_t(first + i));
    }, progress, false, wanted);
  }
  return out;
}

EpochPair StreamedPair::window(const PlanTile& tile, double buffer, Progress& progress,
                               std::vector<std::uint32_t>* fileOf2, std::vector<std::uint32_t>* pointOf2) const {
  const double x0 = tile.x0 - buffer, y0 = tile.y0 - buffer, x1 = tile.x0 + tile.size + buffer, y1 = tile.y0 + tile.size + buffer;
  // The window is read with a margin beyond the stability radius, so that f9 of every point of
  // the tile and its buffer is the whole cloud's; the change context's own-epoch top reaches as
  // far (a few metres, within the margin's 5). f0-f7 below.
  const double reach = std::max(options_.radius, changeContext_ ? contextOptions_.ownTopRadius : 0.0f);
  const double margin = features_ ? reach + 5.0 : 0.0;
  const auto inside = [&](const PointCloud& c, std::size_t i) {
    const double x = absolute(c, i, 0), y = absolute(c, i, 1);
    return x >= x0 && x < x1 && y >= y0 && y < y1;
  };
  // A window over the whole pair holds every neighbour.
  const auto coversPair = [&](double m) {
    return x0 - m <= pairBox_.min.x() && y0 - m <= pairBox_.min.y() && x1 + m > pairBox_.max.x() && y1 + m > pairBox_.max.y();
  };
  // Of `points` (of the tile and its buffer), those whose k nearest neighbours may pass the edge
  // of the window read with margin `m`.
  const auto pastEdge = [&](const PointCloud& c, const FeatureSet& f, const std::vector<std::uint32_t>& points, double m) {
    std::vector<std::uint32_t> out;
    if (coversPair(m)) return out;
    for (const std::uint32_t i : points) {
      const double x = absolute(c, i, 0), y = absolute(c, i, 1);
      const double edge = std::min({x - (x0 - m), x1 + m - x, y - (y0 - m), y1 + m - y});
      if (!(f.reach[i] < edge)) out.push_back(i);
    }
    return out;
  };
  PointCloud e[2];
  std::vector<std::uint32_t> fileOf, pointOf;
  for (int k = 0; k < 2; ++k)
    e[k] = readWindow(k, x0 - margin, y0 - margin, x1 + margin, y1 + margin, progress, k == 1 ? &fileOf : nullptr,
                      k == 1 && pointOf2 ? &pointOf : nullptr);
  for (int k = 0; k < 2 && features_; ++k) {
    if (hasFeatureChannels(e[k]) || e[k].empty() || e[1 - k].empty()) continue;
    FeatureOptions o = options_;
    o.givenDtm = &dtm_[std::size_t(k)];
    o.keepReach = true;
    FeatureSet f = computeHandCraftedFeatures(e[k], e[1 - k], o, progress);
    std::vector<std::uint32_t> tilePoints;
    for (std::size_t i = 0; i < e[k].size(); ++i)
      if (inside(e[k], i)) tilePoints.push_back(std::uint32_t(i));
    // f0-f7 are the whole cloud's where a point's k nearest neighbours all lie in the window
    // (closer than its edge); the few whose neighbourhood passes it take theirs from the epoch
    // read again with the margin doubled, until none does. f8 is the campaign's DTM, and f9's
    // radius is inside the margin: neither changes.
    std::vector<std::uint32_t> past = pastEdge(e[k], f, tilePoints, margin);
    for (double wider = margin; !past.empty();) {
      wider *= 2;
      logInfo("tile " + tile.name + ": " + std::to_string(past.size()) + " point" + (past.size() > 1 ? "s'" : "'s") +
              " neighbours reach beyond the window; theirs from a " + std::to_string(int(wider)) + " m margin");
      const PointCloud more = readWindow(k, x0 - wider, y0 - wider, x1 + wider, y1 + wider, progress);
      recomputeNeighbourhoodFeatures(f, e[k].positions(), past, more.positions(), more.size(), o);
      past = pastEdge(e[k], f, past, wider);
    }
    addFeatureChannels(e[k], f);
  }
  // f8 comes from the campaign's DTM and f9 is complete 5 m inside the margin, so the context
  // of a point of the tile and its buffer (epoch 1's f8, its own f9 or top within a few metres)
  // is the pair's.
  if (changeContext_ && features_ && !e[0].empty() && !e[1].empty())
    ensureChangeContextChannels(e[0], e[1], contextOptions_, path1_, path2_, progress);
  // The margin served the features only: the window is the tile and its buffer.
  for (int k = 0; k < 2; ++k) {
    PointCloud& c = e[k];
    std::vector<std::uint32_t> kept;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (inside(c, i)) kept.push_back(std::uint32_t(i));
    if (kept.size() < c.size()) c = c.subset(kept);
    if (k == 1 && fileOf2) {
      fileOf2->clear();
      for (const std::uint32_t i : kept) fileOf2->push_back(fileOf[i]);
    }
    if (k == 1 && pointOf2) {
      pointOf2->clear();
      for (const std::uint32_t i : kept) pointOf2->push_back(pointOf[i]);
    }
  }
  if (e[0].empty() || e[1].empty())
    throw Error("tile " + tile.name + ": " + (e[0].empty() ? path1_ : path2_) +
                " has no point within the tile and its buffer");
  return EpochPair(std::move(e[0]), std::move(e[1]), path1_, path2_, EpochPair::KeepOrigin{});
}

EpochPair StreamedPair::fileWindow(std::size_t file, const std::string& name, double buffer,
                                   std::vector<std::uint32_t>& core2, Progress& progress) const {
  const Box3d& box = fileBoxes_[1].at(file);
  const PlanTile tile{name, box.min.x(), box.min.y(), std::max(box.max.x() - box.min.x(), box.max.y() - box.min.y()) + 0.01};
  std::vector<std::uint32_t> fileOf2;
  EpochPair w = window(tile, buffer, progress, &fileOf2);
  core2.clear();
  for (std::size_t i = 0; i < fileOf2.size(); ++i)
    if (fileOf2[i] == file) core2.push_back(std::uint32_t(i));
  return w;
}

namespace {

// The cell of a given tile's point (on the pair's origin): its offset from the file's corner in
// cells of `size`, those a rounding past the first pass's box in the edge cells. fileCells and
// fileCellWindow both ask this, so that every point is in one cell.
std::size_t cellOf(const PointCloud& c, std::size_t i, const Box3d& box, double size, std::size_t nx, std::size_t ny) {
  const auto along = [&](int axis, std::size_t cells) {
    const double k = std::floor((absolute(c, i, axis) - box.min[axis]) / size);
    return std::size_t(std::clamp(k, 0.0, double(cells - 1)));
  };
  return along(1, ny) * nx + along(0, nx);
}

}  // namespace

std::vector<StreamedPair::FileCell> StreamedPair::fileCells(std::size_t file, double size, Progress& progress,
                                                           const std::function<void(const PointCloud&)>& visit) const {
  const Box3d& box = fileBoxes_[1].at(file);
  if (!(size > 0)) throw Error("streamed pair: a cell size not > 0 (internal)");
  if (filePoints_[1][file] > std::numeric_limits<std::uint32_t>::max())
    throw Error(files_[1][file] + ": more than 2^32 points in one tile; cut it with dc3dcd tile");
  // A centimetre past the points, as fileWindow's square, so that those on the east and north
  // edges are inside a cell.
  const auto cellsOver = [&](int d) { return std::max<std::size_t>(1, std::size_t(std::ceil((box.max[d] - box.min[d] + 0.01) / size))); };
  const std::size_t nx = cellsOver(0), ny = cellsOver(1);
  if (double(nx) * double(ny) > double(1 << 24))
    throw Error(files_[1][file] + ": cells of " + std::to_string(size) + " m over its points would be more than 2^24");
  std::vector<std::size_t> count(nx * ny, 0);
  scanLas(files_[1][file], [&](PointCloud& block) {
    block.rebase(origin_);
    for (std::size_t i = 0; i < block.size(); ++i) ++count[cellOf(block, i, box, size, nx, ny)];
    if (visit) visit(block);
  }, progress, false);
  std::vector<FileCell> cells;
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i)
      if (count[j * nx + i])
        cells.push_back({PlanTile{std::to_string(i) + "_" + std::to_string(j), box.min.x() + double(i) * size,
                                  box.min.y() + double(j) * size, size},
                         count[j * nx + i], j * nx + i, nx, ny});
  return cells;
}

EpochPair StreamedPair::fileCellWindow(std::size_t file, const FileCell& cell, double buffer, std::vector<std::uint32_t>& core2,
                                       std::vector<std::uint32_t>& at, Progress& progress) const {
  std::vector<std::uint32_t> fileOf2, pointOf2;
  EpochPair w = window(cell.tile, buffer, progress, &fileOf2, &pointOf2);
  const Box3d& box = fileBoxes_[1].at(file);
  const double size = cell.tile.size;
  const std::size_t nx = cell.nx, ny = cell.ny;
  core2.clear();
  at.clear();
  const PointCloud& e2 = w.epoch2();
  for (std::size_t i = 0; i < fileOf2.size(); ++i)
    if (fileOf2[i] == file && cellOf(e2, i, box, size, nx, ny) == cell.index) core2.push_back(std::uint32_t(i)), at.push_back(pointOf2[i]);
  if (core2.size() != cell.points)
    throw Error(files_[1][file] + ": cell " + cell.tile.name + " read with " + std::to_string(core2.size()) +
                " of its points, counted " + std::to_string(cell.points) + " (the file changed?)");
  return w;
}

PointCloud StreamedPair::epochWindow(int epoch, const PlanTile& tile, double buffer, Progress& progress) const {
  return readWindow(epoch, tile.x0 - buffer, tile.y0 - buffer, tile.x0 + tile.size + buffer, tile.y0 + tile.size + buffer,
                    progress);
}

nlohmann::json StreamedPair::record() const {
  nlohmann::json r = {{"streamed", true}, {"tiles", tiles_.size()}};
  if (features_) r["feature_margin_m"] = double(options_.radius) + 5.0;
  for (std::size_t e = 0; e < dtm_.size(); ++e) r["dtm_cells"].push_back(std::size_t(dtm_[e].cols()) * std::size_t(dtm_[e].rows()));
  return r;
}

}  // namespace dc3dcd
