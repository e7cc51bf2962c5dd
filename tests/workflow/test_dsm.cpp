// DSMs of a pair on one grid: the grid's edges and geotransform, the highest point per cell,
// gaps filled as the DTM fills its own, non-finite points left out, the GeoTIFF read back
// through GDAL (geotransform, CRS, values) and the PNG preview read back by GDAL's PNG driver.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "raster/dsm.h"
#include "raster/geotiff.h"
#include "raster/png.h"
#include "testing.h"
#include "workflow/dsm_job.h"

#ifdef DC3DCD_TEST_GDAL
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#endif

using namespace dc3dcd;

namespace {

// A cloud at a large origin (as LAS coordinates are), points given in absolute coordinates.
PointCloud cloudOf(const std::vector<std::array<double, 3>>& points, const Eigen::Vector3d& origin = {652000, 6862000, 40}) {
  PointCloud c;
  c.setOrigin(origin);
  c.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int d = 0; d < 3; ++d) c.positions()[3 * i + d] = float(points[i][d] - origin[d]);
  return c;
}

// Point (col + 0.5, row + 0.5) cells of a grid whose left/top is (x0, y1) at 1 m.
std::array<double, 3> inCell(double x0, double y1, int col, int row, double z) {
  return {x0 + col + 0.5, y1 - row - 0.5, z};
}

#ifdef DC3DCD_TEST_GDAL
struct Read {
  int cols = 0, rows = 0;
  std::array<double, 6> gt{};
  std::vector<float> values;
  std::string epsg;
};

Read readRaster(const std::string& path) {
  GDALAllRegister();
  Read r;
  GDALDataset* ds = GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
  REQUIRE(ds != nullptr);
  r.cols = ds->GetRasterXSize();
  r.rows = ds->GetRasterYSize();
  ds->GetGeoTransform(r.gt.data());
  if (const OGRSpatialReference* srs = ds->GetSpatialRef())
    if (const char* code = srs->GetAuthorityCode(nullptr)) r.epsg = code;
  r.values.resize(std::size_t(r.cols) * r.rows);
  CHECK(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, r.cols, r.rows, r.values.data(), r.cols, r.rows, GDT_Float32, 0, 0) ==
        CE_None);
  GDALClose(ds);
  return r;
}
#endif

}  // namespace

TEST_CASE("grid: edges on multiples of the resolution, rows from the top, GDAL's geotransform") {
  const RasterGrid g = rasterGridCovering({{100.2, 200.3, 104.9, 203.1}, {101.0, 199.8, 109.9, 204.9}}, 0.5);
  CHECK_NEAR(g.left, 100.0, 1e-9);
  CHECK_NEAR(g.top, 205.0, 1e-9);
  CHECK_EQ(g.cols, 20);  // 100.0 .. 110.0
  CHECK_EQ(g.rows, 11);  // 199.5 .. 205.0
  const std::array<double, 6> gt = g.geoTransform();
  CHECK_NEAR(gt[0], 100.0, 1e-9);
  CHECK_NEAR(gt[1], 0.5, 0);
  CHECK_NEAR(gt[3], 205.0, 1e-9);
  CHECK_NEAR(gt[5], -0.5, 0);
  CHECK_EQ(g.cellOf(100.1, 204.9), std::int64_t(0));
  CHECK_EQ(g.cellOf(100.6, 204.4), std::int64_t(g.cols + 1));
  CHECK_EQ(g.cellOf(110.0, 199.5), std::int64_t(g.cells() - 1));  // far edges clamp into the last cell
  CHECK_EQ(g.cellOf(std::nan(""), 200), std::int64_t(-1));
  CHECK_THROWS_WITH(rasterGridCovering({{0, 0, 1, 1}}, 0.0), "resolution");
  CHECK_THROWS_WITH(rasterGridCovering({{0, 0, 1e6, 1e6}}, 0.01), "coarser --resolution");
}

TEST_CASE("DSM: highest point per cell, a hole inside filled by inverse distance, outside the hull by the lowest") {
  // 4 × 4 cells of 1 m at (652000, 6862004) top-left. Measured: a ring of 8 cells around the
  // centre cell (1, 1) with known heights, and (3, 0). Cell (1, 1) is a hole inside the hull.
  const double x0 = 652000, y1 = 6862004;
  std::vector<std::array<double, 3>> pts;
  const double ring[3][3] = {{10, 11, 12}, {13, 0, 14}, {15, 16, 17}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      if (r == 1 && c == 1) continue;
      pts.push_back(inCell(x0, y1, c, r, ring[r][c]));
      pts.push_back(inCell(x0, y1, c, r, ring[r][c] - 3));  // a lower point in the same cell
    }
  pts.push_back(inCell(x0, y1, 3, 0, 20));
  pts.push_back({x0 + 3.99, y1 - 3.99, 5});  // cell (3, 3): the far corner, so the grid is 4 × 4
  pts.push_back({x0 + 1.5, y1 - 1.5, std::numeric_limits<double>::quiet_NaN()});  // no cell
  const PointCloud cloud = cloudOf(pts);
  const RasterGrid g = rasterGridCovering({{x0, y1 - 4, x0 + 4, y1}}, 1.0);
  REQUIRE(g.cols == 4 && g.rows == 4);
  const Dsm d = rasteriseHighest(cloud, g, "ring.las");
  CHECK_EQ(d.skippedPoints, std::size_t(1));
  CHECK_EQ(d.measuredCells, std::size_t(10));
  const auto at = [&](int c, int r) { return d.height[std::size_t(r) * 4 + c]; };
  CHECK_NEAR(at(0, 0), 10, 1e-4);
  CHECK_NEAR(at(2, 2), 17, 1e-4);
  CHECK_NEAR(at(3, 0), 20, 1e-4);
  CHECK(!d.measured[5]);
  // The hole's 8 nearest measured cells are the ring: weight 1 at distance 1, 1/2 at √2.
  const double edge = 11 + 13 + 14 + 16, corner = 10 + 12 + 15 + 17;
  CHECK_NEAR(at(1, 1), (edge + corner / 2) / (4 + 4 * 0.5), 1e-4);
  // (0, 3), bottom left, lies outside the hull of the measured cells ((0,0) (3,0) (3,3) (0,2)):
  // the lowest measured cell, 5.
  CHECK_NEAR(at(0, 3), 5, 1e-4);
  for (double h : d.height) CHECK(std::isfinite(h));
}

TEST_CASE("DSM pair: one grid over both epochs, each filled from its own cells; no finite point is an error") {
  const double x0 = 652000, y1 = 6862010;
  std::vector<std::array<double, 3>> a, b;
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 10; ++c) {
      a.push_back(inCell(x0, y1, c, r, 1.0));
      // Epoch 2: a 4 × 4 m block of 9 m appears, and its points stop short of the last column.
      if (c < 9) b.push_back(inCell(x0, y1, c, r, (c >= 3 && c < 7 && r >= 3 && r < 7) ? 9.0 : 1.0));
    }
  const EpochPair pair(cloudOf(a), cloudOf(b, {652003, 6862001, 0}), "e1.las", "e2.las");
  const DsmPair d = buildDsmPair(pair, 1.0);
  REQUIRE(d.grid.cols == 10 && d.grid.rows == 10);
  CHECK_NEAR(d.grid.left, x0, 1e-9);
  CHECK_NEAR(d.grid.top, y1, 1e-9);
  std::size_t changed = 0;
  for (std::size_t k = 0; k < d.grid.cells(); ++k) changed += std::fabs(d.epoch2.height[k] - d.epoch1.height[k]) > 4;
  CHECK_EQ(changed, std::size_t(16));
  CHECK_EQ(d.epoch2.measuredCells, std::size_t(90));
  CHECK_NEAR(d.epoch2.height[9], 1.0, 1e-4);  // the unmeasured last column: outside the hull → lowest, 1 m
  // Every epoch-2 point goes back to its own cell.
  const std::vector<std::int64_t> cells = cellsOfPoints(pair.epoch2(), d.grid);
  CHECK_EQ(cells[0], std::int64_t(0));
  CHECK_EQ(cells[9], std::int64_t(10));  // the second row starts after 9 points

  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rasteriseHighest(cloudOf({{x0, y1, nan}}), d.grid, "nan.las"), "nan.las");
}

TEST_CASE("outputs: GeoTIFFs with the LAS CRS and geotransform read back through GDAL; previews on one scale") {
  const double x0 = 652000, y1 = 6862006;
  std::vector<std::array<double, 3>> a, b;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 8; ++c) {
      a.push_back(inCell(x0, y1, c, r, 2.0 + 0.25 * c));
      b.push_back(inCell(x0, y1, c, r, 2.0 + 0.25 * c + (c == 4 && r == 2 ? 6 : 0)));
    }
  const EpochPair pair(cloudOf(a), cloudOf(b), "e1.las", "e2.las");
  const DsmPair d = buildDsmPair(pair, 1.0);
  const std::string dir = test::tempDir() + "/dsm_out";
  std::filesystem::remove_all(dir);
  const DsmOutputs out = writeDsmOutputs(d, "EPSG:2154", dir);
  CHECK(std::filesystem::exists(dir + "/dsm_epoch1.png"));
  CHECK(std::filesystem::exists(dir + "/dsm_epoch2.png"));
  std::ifstream js(dir + "/dsm.json");
  const nlohmann::json summary = nlohmann::json::parse(js);
  CHECK_EQ(summary["grid"]["cols"].get<int>(), 8);
  CHECK_EQ(summary["crs"].get<std::string>(), std::string("EPSG:2154"));
#ifdef DC3DCD_TEST_GDAL
  REQUIRE(out.geoTiffMissing.empty());
  const Read r = readRaster(dir + "/dsm_epoch2.tif");
  CHECK_EQ(r.cols, 8);
  CHECK_EQ(r.rows, 6);
  CHECK_NEAR(r.gt[0], x0, 1e-6);
  CHECK_NEAR(r.gt[1], 1.0, 0);
  CHECK_NEAR(r.gt[3], y1, 1e-6);
  CHECK_NEAR(r.gt[5], -1.0, 0);
  CHECK_EQ(r.epsg, std::string("2154"));
  CHECK_NEAR(r.values[2 * 8 + 4], 2.0 + 0.25 * 4 + 6, 1e-4);
  CHECK_NEAR(r.values[5 * 8 + 7], 2.0 + 0.25 * 7, 1e-4);
  CHECK_EQ(readRaster(dir + "/dsm_epoch1.tif").values[2 * 8 + 4], float(3.0));
  // The PNG preview, through GDAL's PNG driver: both previews on one scale, so the unchanged
  // cell is the same grey in both and the new block is white in epoch 2.
  const Read p1 = readRaster(dir + "/dsm_epoch1.png"), p2 = readRaster(dir + "/dsm_epoch2.png");
  CHECK_EQ(p2.cols, 8);
  CHECK_EQ(p1.values[3], p2.values[3]);
  CHECK(p1.values[3] > 0.0f);
  CHECK_EQ(p2.values[2 * 8 + 4], 255.0f);
  CHECK(p1.values[2 * 8 + 4] < 200.0f);
  // A CRS GDAL cannot read: the GeoTIFF is written without one, and the warning says so.
  const std::string warning = writeGeoTiff(dir + "/nocrs.tif", d.grid, std::vector<float>(d.grid.cells(), 1.0f), "not a crs");
  CHECK(warning.find("CRS") != std::string::npos);
  CHECK(readRaster(dir + "/nocrs.tif").epsg.empty());
  CHECK_THROWS_WITH(writeGeoTiff(dir + "/missing/x.tif", d.grid, std::vector<float>(d.grid.cells(), 1.0f), ""), "x.tif");
  CHECK_THROWS_WITH(writeGeoTiff(dir + "/short.tif", d.grid, std::vector<float>(3, 1.0f), ""), "short.tif");
#else
  CHECK(!out.geoTiffMissing.empty());
  CHECK(out.geoTiffMissing.find("GDAL") != std::string::npos);
#endif
}

TEST_CASE("PNG: the signature, chunk layout and a preview larger than one stored block") {
  const int w = 300, h = 260;  // 78,260 bytes of scanlines: two stored deflate blocks
  std::vector<std::uint8_t> px(std::size_t(w) * h);
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = std::uint8_t(i * 7);
  const std::string path = test::tempDir() + "/big.png";
  writePng(path, w, h, 1, px);
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  REQUIRE(bytes.size() > 8);
  CHECK(std::string(bytes.data() + 1, 3) == "PNG");
  CHECK_EQ(bytes.size(), std::size_t(8 + 25 + 12 + 2 + 2 * 5 + (w + 1) * h + 4 + 12));
#ifdef DC3DCD_TEST_GDAL
  const Read r = readRaster(path);
  CHECK_EQ(r.cols, w);
  CHECK_EQ(r.rows, h);
  CHECK_EQ(r.values[std::size_t(w) * h - 1], float(px.back()));
  CHECK_EQ(r.values[12345], float(px[12345]));
#endif
  CHECK_THROWS_WITH(writePng(path, w, h, 2, px), "big.png");
}
