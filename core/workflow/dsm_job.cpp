#include "workflow/dsm_job.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "raster/geotiff.h"
#include "raster/png.h"

namespace dc3dcd {

namespace {

// The 2nd and 98th percentiles of both DSMs: one grey scale for both previews, so that a
// building that appears is a patch that turns white, not a rescaled picture.
std::pair<double, double> previewRange(const DsmPair& d) {
  std::vector<double> all;
  all.reserve(2 * d.grid.cells());
  for (const Dsm* e : {&d.epoch1, &d.epoch2})
    for (double h : e->height)
      if (std::isfinite(h)) all.push_back(h);
  if (all.empty()) return {0, 1};
  const auto at = [&](double q) {
    const std::size_t k = std::size_t(q * double(all.size() - 1));
    std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(k), all.end());
    return all[k];
  };
  return {at(0.02), at(0.98)};
}

nlohmann::json gridJson(const RasterGrid& g) {
  const std::array<double, 6> gt = g.geoTransform();
  return {{"cols", g.cols}, {"rows", g.rows}, {"resolution_m", g.resolution}, {"left", g.left}, {"top", g.top},
          {"geotransform", std::vector<double>(gt.begin(), gt.end())}};
}

}  // namespace

std::string pairCrs(const EpochPair& pair) {
  const std::string& c1 = pair.epoch1().header().crs;
  return c1.empty() ? pair.epoch2().header().crs : c1;
}

DsmOutputs writeDsmOutputs(const DsmPair& dsm, const std::string& crs, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) throw Error(dir + ": cannot create the output folder: " + ec.message());
  const std::filesystem::path out(dir);
  DsmOutputs r;
  const bool tiff = geoTiffAvailable(&r.geoTiffMissing);
  const auto [lo, hi] = previewRange(dsm);
  nlohmann::json epochs = nlohmann::json::array();
  for (int e = 0; e < 2; ++e) {
    const Dsm& d = e == 0 ? dsm.epoch1 : dsm.epoch2;
    const std::string stem = "dsm_epoch" + std::to_string(e + 1);
    nlohmann::json je{{"measured_cells", d.measuredCells}, {"filled_cells", dsm.grid.cells() - d.measuredCells},
                      {"skipped_points", d.skippedPoints}};
    if (tiff) {
      const std::string path = (out / (stem + ".tif")).string();
      const std::vector<float> values(d.height.begin(), d.height.end());
      const std::string warning = writeGeoTiff(path, dsm.grid, values, crs);
      if (!warning.empty()) r.warnings.push_back(path + ": " + warning);
      r.written.push_back(path);
      je["geotiff"] = path;
    }
    const std::string png = (out / (stem + ".png")).string();
    writePng(png, dsm.grid.cols, dsm.grid.rows, 1, greyOfHeights(d.height, lo, hi));
    r.written.push_back(png);
    je["preview"] = png;
    epochs.push_back(je);
  }
  r.summary = {{"grid", gridJson(dsm.grid)},
               {"crs", crs},
               {"cell_value", "highest z"},
               {"gap_fill", "inverse-distance mean of the 8 nearest measured cells inside their convex hull, "
                            "the lowest measured cell outside"},
               {"preview_range_m", {lo, hi}},
               {"epochs", epochs},
               {"geotiff", tiff ? nlohmann::json(geoTiffLibrary()) : nlohmann::json(nullptr)}};
  if (!tiff) r.summary["geotiff_missing"] = r.geoTiffMissing;
  const std::string json = (out / "dsm.json").string();
  writeTextFileAtomically(json, r.summary.dump(2) + "\n");
  r.written.push_back(json);
  return r;
}

}  // namespace dc3dcd
