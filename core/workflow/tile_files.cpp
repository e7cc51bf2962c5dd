#include "workflow/tile_files.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>

#include "common/error.h"
#include "io/cloud_io.h"
#include "io/file_kind.h"
#include "workflow/epoch_files.h"

namespace dc3dcd {

namespace fs = std::filesystem;

namespace {

bool contains(const std::string& s, const char* word) { return s.find(word) != std::string::npos; }

// Two files of one folder in epoch order, by the names the datasets use; else sorted order.
std::pair<std::string, std::string> orderPair(std::string a, std::string b) {
  const std::string na = fs::path(a).filename().string(), nb = fs::path(b).filename().string();
  for (auto [first, second] : {std::pair{"pointCloud0", "pointCloud1"}, std::pair{"AHN3", "AHN4"},
                               std::pair{"epoch1", "epoch2"}}) {
    if (contains(na, first) && contains(nb, second)) return {a, b};
    if (contains(nb, first) && contains(na, second)) return {b, a};
  }
  return a < b ? std::pair{a, b} : std::pair{b, a};
}

// The pair of a folder: of its point-cloud files, the first format (LAS/LAZ, then PLY, then
// text) that has exactly two. Empty when none.
std::optional<PairFiles> pairInFolder(const fs::path& dir) {
  std::vector<std::string> byFormat[3];
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const FileFormat f = formatFromExtension(e.path().string());
    const int slot = f == FileFormat::Las || f == FileFormat::Laz ? 0 : f == FileFormat::Ply ? 1 : f == FileFormat::Xyz ? 2 : -1;
    if (slot >= 0) byFormat[slot].push_back(e.path().string());
  }
  for (auto& files : byFormat) {
    if (files.size() != 2) continue;
    auto [e1, e2] = orderPair(files[0], files[1]);
    return PairFiles{e1, e2, dir.filename().string()};
  }
  return std::nullopt;
}

bool isCloudFormat(FileFormat f) { return f == FileFormat::Las || f == FileFormat::Laz || f == FileFormat::Ply; }

bool isTextColumn(const fs::path& p) { return p.extension() == ".txt"; }

// The sub-directory pairs of `dir` (findEpochPairs' first form).
std::vector<PairFiles> subDirectoryPairs(const fs::path& dir) {
  std::vector<fs::path> subdirs;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) subdirs.push_back(e.path());
  std::sort(subdirs.begin(), subdirs.end());
  std::vector<PairFiles> pairs;
  for (const fs::path& d : subdirs)
    if (auto p = pairInFolder(d)) pairs.push_back(*p);
  return pairs;
}

}  // namespace

std::vector<PairFiles> findEpochPairs(const std::string& dir) {
  if (!fs::is_directory(dir)) throwFileError(dir, "not a directory of epoch pairs");
  std::vector<PairFiles> pairs = subDirectoryPairs(dir);
  if (pairs.empty())
    if (auto p = pairInFolder(dir)) pairs.push_back(*p);
  if (pairs.empty())
    throwFileError(dir, "no epoch pair found (expected sub-folders holding two point-cloud files each, e.g. "
                        "pointCloud0.ply and pointCloud1.ply)");
  return pairs;
}

std::vector<PairFiles> epochPairsFromArguments(const std::vector<std::string>& inputs) {
  if (inputs.size() == 1) return findEpochPairs(inputs[0]);
  if (inputs.size() == 2) return {PairFiles{inputs[0], inputs[1], fs::path(inputs[1]).stem().string()}};
  throw UsageError("give two epoch files (E1 E2) or one directory of pairs");
}

TileSelection separateSliverTiles(const std::vector<PairFiles>& tiles) {
  if (tiles.size() < 2) return {tiles, {}};
  std::vector<std::pair<std::uint64_t, std::uint64_t>> points;
  std::uint64_t largest = 0;
  for (const PairFiles& t : tiles) {
    points.emplace_back(pointCountOf(t.epoch1), pointCountOf(t.epoch2));
    largest = std::max({largest, points.back().first, points.back().second});
  }
  const std::uint64_t least = std::max<std::uint64_t>(100, largest / 100);
  TileSelection out;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    const auto [p1, p2] = points[t];
    if (p1 >= least && p2 >= least) out.kept.push_back(tiles[t]);
    else out.slivers.push_back({tiles[t], p1, p2, least});
  }
  return out;
}

std::string tileOutputPath(const std::string& dir, const std::string& tile, const std::string& suffix) {
  return outputPath(dir, tile + suffix);
}

std::vector<TileFile> perTileFiles(const std::string& dir) {
  if (!fs::is_directory(dir)) throwFileError(dir, "not a directory of per-tile files");
  // By name: the text column first, else the first cloud in name order (.las before .laz, .ply).
  std::map<std::string, std::string> text, cloud;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const fs::path& p = e.path();
    const std::string name = p.stem().string();
    if (isTextColumn(p)) text[name] = p.string();
    else if (isCloudFormat(formatFromExtension(p.string())) && (!cloud.count(name) || p.string() < cloud[name]))
      cloud[name] = p.string();
  }
  for (const auto& [name, path] : text) cloud[name] = path;
  if (cloud.empty())
    throwFileError(dir, "no per-tile file found (expected <tile>.txt, one value per line, or <tile>.las with the "
                        "per-point attribute)");
  std::vector<TileFile> out;
  for (const auto& [name, path] : cloud) out.push_back({name, path});
  return out;
}

std::vector<TileFile> truthFilesByTile(const std::string& dir) {
  if (!fs::is_directory(dir)) throwFileError(dir, "not a directory of tiles");
  bool clouds = false, texts = false;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    clouds |= isCloudFormat(formatFromExtension(e.path().string()));
    texts |= isTextColumn(e.path());
  }
  if (texts && !clouds && subDirectoryPairs(dir).empty()) return perTileFiles(dir);
  std::vector<TileFile> out;
  for (const PairFiles& p : findEpochPairs(dir)) out.push_back({p.name, p.epoch2});
  return out;
}

std::vector<TileFile> filesForTiles(const std::vector<std::string>& names, const std::vector<TileFile>& files,
                                    const std::string& where, const std::string& what) {
  std::vector<TileFile> out;
  for (const std::string& name : names) {
    const auto it = std::find_if(files.begin(), files.end(), [&](const TileFile& f) { return f.name == name; });
    if (it == files.end()) throwFileError(where, "no " + what + " for tile '" + name + "'");
    out.push_back(*it);
  }
  return out;
}

std::vector<std::vector<std::int32_t>> readTileValues(const std::vector<TileFile>& files, const std::string& attribute,
                                                      const std::vector<std::size_t>& expectedCounts) {
  std::vector<std::vector<std::int32_t>> out;
  for (std::size_t t = 0; t < files.size(); ++t) {
    out.push_back(readPerPointValues(files[t].path, attribute));
    if (t < expectedCounts.size() && out.back().size() != expectedCounts[t])
      throwFileError(files[t].path, "tile '" + files[t].name + "': " + std::to_string(out.back().size()) +
                                        " values for " + std::to_string(expectedCounts[t]) + " epoch-2 points");
  }
  return out;
}

std::vector<TileLabels> readTileLabels(const std::string& predDir, const std::string& truthDir,
                                       const std::string& predAttribute, const std::string& truthAttribute) {
  const std::vector<TileFile> pred = perTileFiles(predDir), truthFiles = truthFilesByTile(truthDir);
  std::vector<std::string> predNames, truthNames;
  for (const TileFile& f : pred) predNames.push_back(f.name);
  for (const TileFile& f : truthFiles) truthNames.push_back(f.name);
  filesForTiles(truthNames, pred, predDir, "prediction");
  const std::vector<TileFile> truth = filesForTiles(predNames, truthFiles, truthDir, "truth");
  std::vector<TileLabels> out;
  for (std::size_t t = 0; t < pred.size(); ++t) {
    TileLabels tile{pred[t].name, readPerPointValues(pred[t].path, predAttribute),
                    readPerPointValues(truth[t].path, truthAttribute)};
    if (tile.clusters.size() != tile.truthIds.size())
      throwFileError(pred[t].path, "tile '" + tile.name + "': " + std::to_string(tile.clusters.size()) +
                                       " predictions, but " + truth[t].path + " has " +
                                       std::to_string(tile.truthIds.size()) + " labels");
    out.push_back(std::move(tile));
  }
  return out;
}

}  // namespace dc3dcd
