// dc3dcd predict MODEL (E1 E2 | DIR): a DC3DCD cluster for every epoch-2 point (overlapping grid
// cylinders, summed log-probabilities), its confidence, and the per-cluster statistics; a
// supervised model's or a random forest's class for every point instead (the change map). A
// directory of pairs is predicted one tile at a time (one model load, one tile in memory), each
// tile's outputs under its name — LAS/LAZ tiles that do not overlap as one mosaic, each tile
// among its neighbours' points (predictMosaic); --tile-size cuts one pair into tiles with buffers.
// --tiles I/N, or the ranks of mpirun, share the tiles out (cloud/pair_tiles.h: tilesOfPart).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>

#include "common/atomic_file.h"
#include "common/log.h"
#include "common/stopwatch.h"
#include "dl_workflow/dsm_network_job.h"
#include "network_commands.h"
#include "trained_baseline.h"
#include "cloud/pair_tiles.h"
#include "common/process_group.h"
#include "nn/change_segmentation_model.h"
#include "workflow/baseline_job.h"
#include "workflow/change_map_export.h"
#include "workflow/forest_job.h"
#include "workflow/run_record.h"
#include "io/file_kind.h"
#include "io/las.h"
#include "workflow/streamed_pair.h"

namespace dc3dcd::cli {

namespace {

// "Unchanged 81234, New building 2345, ..." from a change map's report.
std::string classCounts(const nlohmann::json& report) {
  std::string s;
  for (const nlohmann::json& c : report["classes"])
    s += (s.empty() ? "" : ", ") + c["name"].get<std::string>() + " " + std::to_string(c["points"].get<std::int64_t>());
  return s;
}

void printWritten(const PredictOutputs& out) {
  for (const std::string* f : {&out.cloudPath, &out.textPath, &out.statsPath})
    if (!f->empty()) std::printf("wrote %s\n", f->c_str());
  std::fflush(stdout);
}

// `predict MODEL` of a model that gives classes outside the KPConv path (a random forest, a DSM
// network), one pair at a time.
void predictClassMaps(const std::string& modelPath, const std::string& method, const ClassSchema& schema,
                      const nlohmann::json& trainedWith, const std::function<ClassMapPrediction(EpochPair&, Progress&)>& classify,
                      const std::vector<PairFiles>& pairs, bool tiles, const PredictOutputs& dirs,
                      const PairPreparation& preparation, Progress& bar) {
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t t = 0; t < pairs.size(); ++t) {
    const PairFiles& f = pairs[t];
    SubProgress tile(bar, double(t) / double(pairs.size()), double(t + 1) / double(pairs.size()));
    SubProgress prepare(tile, 0.0, 0.2), predict(tile, 0.2, 0.9), write(tile, 0.9, 1.0);
    PreparedPair prepared = loadPreparedPair(f.epoch1, f.epoch2, preparation, prepare);
    const ClassMapPrediction p = classify(prepared.pair, predict);
    const PredictOutputs out = tiles ? tileOutputs(dirs, f.name) : dirs;
    const ChangeMapExportOptions x =
        predictMapOptions(out, {{"model", modelPath}, {"method", method}, {"epoch1", f.epoch1}, {"epoch2", f.epoch2},
                                {"preparation", prepared.record}, {"trained_with", trainedWith}});
    const ChangeMapExportResult r = exportClassMap(std::move(prepared.pair.epoch2()), p.code, schema, {{}, p.confidence}, x, {}, write);
    if (!out.textPath.empty()) writePerPointValues(out.textPath, std::vector<std::int32_t>(p.code.begin(), p.code.end()));
    std::printf("%s: classified %zu epoch-2 points by the %s: %s\n", (tiles ? "tile " + f.name : f.epoch2).c_str(),
                p.code.size(), method.c_str(), classCounts(r.report).c_str());
    printWritten(out);
  }
  std::printf("predicted %zu tile%s in %.1f s\n", pairs.size(), pairs.size() == 1 ? "" : "s", secondsSince(t0));
}

void predictWithForest(const std::string& modelPath, const std::vector<PairFiles>& pairs, bool tiles,
                       const PredictOutputs& dirs, const PairPreparation& preparation, Progress& bar) {
  const ForestModel forest = ForestModel::load(modelPath);
  predictClassMaps(modelPath, "random forest", forest.schema, forest.header.value("forest", nlohmann::json()),
                   [&](EpochPair& pair, Progress& p) {
                     ForestPrediction f = predictForest(forest, pair, p);
                     return ClassMapPrediction{std::move(f.code), std::move(f.confidence)};
                   },
                   pairs, tiles, dirs, preparation, bar);
}

void predictWithDsmNetwork(const std::string& modelPath, const std::vector<PairFiles>& pairs, bool tiles,
                           const PredictOutputs& dirs, const PairPreparation& preparation, Progress& bar) {
  DsmNetworkModel model = DsmNetworkModel::load(modelPath);
  predictClassMaps(modelPath, dsmArchitectureName(model.options.architecture) + " network", model.schema,
                   model.header.value("options", nlohmann::json()),
                   [&](EpochPair& pair, Progress&) {
                     DsmPrediction d = predictDsmNetwork(model, pair);
                     return ClassMapPrediction{std::move(d.code), std::move(d.confidence)};
                   },
                   pairs, tiles, dirs, preparation, bar);
}

// The data of one tile and the run record's preparation: how predictCutTiles gets its tiles.
using TileSource = std::function<TrainingData(const PlanTile&, Progress&)>;

// `predict --tile-size`: the pair cut into tiles with buffers, one tile indexed and predicted at a
// time; part `part` of the tiles only. LAS/LAZ pairs are streamed (workflow/streamed_pair.h: a
// tile and its buffer in memory, never the pair); other formats, and the preparations that need
// the whole pair (outliers, registration, reprojection), read the pair once (its input features
// computed whole) and cut it.
void predictCutTiles(ChangeSegmentationModel& model, const std::string& modelPath, const ModelConfig& grid,
                     const PairFiles& f, double tileSize, std::pair<int, int> part, const PredictOutputs& dirs,
                     const PairPreparation& preparation, Progress& bar) {
  SubProgress prepare(bar, 0.0, 0.2), rest(bar, 0.2, 1.0);
  const double buffer = predictionBuffer(grid);
  const bool wholePairNeeded = preparation.removeOutliers || preparation.registerEpochs || preparation.reprojectEpoch2;
  std::optional<StreamedPair> streamed;
  std::optional<PreparedPair> whole;
  std::vector<PlanTile> all;
  nlohmann::json prepared;
  TileSource tileData;
  if (!wholePairNeeded && StreamedPair::canStream(f.epoch1, f.epoch2)) {
    streamed.emplace(f.epoch1, f.epoch2, tileSize, grid.network.inputFeatures, FeatureOptions{}, prepare);
    streamed->setChangeContext(grid.network.takesChangeContext(), grid.network.changeContextOptions());
    all = streamed->tiles();
    prepared = streamed->record();
    tileData = [&](const PlanTile& tile, Progress& p) {
      SubProgress read(p, 0.0, 0.5), index(p, 0.5, 1.0);
      const EpochPair window = streamed->window(tile, buffer, read);
      return tilePredictionData(window, tile, grid, {f.epoch1, f.epoch2, tile.name}, index);
    };
  } else {
    whole.emplace(loadPreparedPair(f.epoch1, f.epoch2, preparation, prepare));
    ensureNetworkInputs(whole->pair, grid.network, {}, prepare);
    all = planTiles(whole->pair, tileSize);
    prepared = whole->record;
    tileData = [&](const PlanTile& tile, Progress& p) {
      return tilePredictionData(whole->pair, tile, grid, {f.epoch1, f.epoch2, tile.name}, p);
    };
  }
  const std::vector<std::size_t> mine = tilesOfPart(all.size(), part.first, part.second);
  const nlohmann::json config = nlohmann::json::parse(model.config().toJson());
  double predictSeconds = 0, statsSeconds = 0;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const PlanTile& tile = all[mine[k]];
    SubProgress step(rest, double(k) / double(mine.size()), double(k + 1) / double(mine.size()));
    SubProgress index(step, 0.0, 0.3), predict(step, 0.3, 1.0);
    TrainingData data = tileData(tile, index);
    const nlohmann::json record = makeRunRecord(
        "predict", model.seed(),
        {{"model", modelPath}, {"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"tile", tile.name},
         {"tile_size_m", tileSize}, {"tile_buffer_m", buffer}, {"tiles_part", std::to_string(part.first) + "/" + std::to_string(part.second)},
         {"grid_spacing_m", grid.data.gridSpacing}, {"preparation", prepared}, {"config", config}});
    const PredictOutputs out = tileOutputs(dirs, tile.name);
    const PredictJobResult r = runPredictJob(model, data, out, record, predict);
    printPrediction(r, 0, "tile " + std::to_string(mine[k] + 1) + "/" + std::to_string(all.size()) + " " + tile.name, out);
    predictSeconds += r.predictSeconds;
    statsSeconds += r.statsSeconds;
  }
  printPredictionTime(mine.size(), predictSeconds, statsSeconds);
}

}  // namespace

void printPrediction(const PredictJobResult& r, std::size_t tile, const std::string& name, const PredictOutputs& out) {
  const RawPrediction& p = r.tiles[tile];
  if (r.stats[tile].contains("classes"))  // a supervised model: a class per point
    std::printf("%s: classified %zu epoch-2 points: %s; %zu points outside every prediction cylinder (flagged "
                "covered = 0)\n",
                name.c_str(), p.cluster.size(), classCounts(r.stats[tile]).c_str(), p.uncoveredPoints);
  else
    std::printf("%s: predicted %zu epoch-2 points into %zu non-empty clusters; "
                "%zu points outside every prediction cylinder (flagged covered = 0)\n",
                name.c_str(), p.cluster.size(), r.stats[tile]["clusters"].size(), p.uncoveredPoints);
  printWritten(out);
}

PredictJobResult predictPairWhole(ChangeSegmentationModel& model, const ModelConfig& config, const PairFiles& pair,
                                  const FeatureOptions& features, const PairPreparation& preparation,
                                  const PredictOutputs& out, nlohmann::json record, const std::string& label,
                                  Progress& progress) {
  SubProgress prepare(progress, 0.0, 0.3), predict(progress, 0.3, 1.0);
  TrainingData data = prepareTrainingData({pair}, config, features, prepare, &preparation);
  record["config"]["preparation"] = data.preparations[0];
  PredictJobResult r = runPredictJob(model, data, out, record, predict);
  printPrediction(r, 0, label, out);
  return r;
}

void printPredictionTime(std::size_t tiles, double predictSeconds, double statsSeconds) {
  std::printf("predicted %zu tile%s in %.1f s (statistics %.1f s)\n", tiles, tiles == 1 ? "" : "s", predictSeconds,
              statsSeconds);
}

namespace {

// How far past a tile's buffer its neighbourhood reaches: the features' margin and SMRF's halo
// (2 × 66 rows of 1 m cells: the opening of radius 33 m and its inpainting), so that the DTM and
// the features of the tile and its buffer are those of the campaign read whole.
constexpr double kNeighbourhoodReach = 150.0;

// A given tile of more epoch-2 points than this is predicted cell by cell (predictFileInCells), in
// squares of at most about as many, so that memory is bounded by a cell's window rather than by
// the tile: the 1 km tiles of the simulated pair (6.2 M points) in 9 cells of 333 m (1.01 GB peak
// against 3.14 GB in one window), LiDAR HD's of 10-40 M points in 16 to 49. Cells are written as
// they come, so a larger tile adds only its clusters (4 B a point) and area terms.
constexpr double kCellPoints = 1'000'000;

// The cells' side for a tile of `points` epoch-2 points over `box` (0: one window): `asked` (> 0,
// --tile-size) where the tile's square is wider; otherwise its square cut into m × m cells, m the
// least that gives cells of at most kCellPoints at its mean density.
double cellSize(const Box3d& box, std::size_t points, double asked) {
  const double side = std::max(box.max.x() - box.min.x(), box.max.y() - box.min.y()) + 0.01;  // fileWindow's square
  if (asked > 0) return side > asked ? asked : 0;
  if (double(points) <= kCellPoints) return 0;
  const double area = std::max(1.0, (box.max.x() - box.min.x()) * (box.max.y() - box.min.y()));
  const double perCell = kCellPoints / (double(points) / area);  // m² a cell may cover
  const double m = std::ceil(side / std::sqrt(perCell));
  return m <= 1 ? 0 : side / m;
}

// preparePair's ground-offset check for a tile predicted from its files, on a square of about
// kCellPoints epoch-2 points at the centre of its epoch-2 file (the whole tile where it is
// smaller): a cell's memory, and ground enough for a median.
nlohmann::json checkTileGroundOffset(const StreamedPair& mosaic, const PairFiles& f, const PairPreparation& preparation,
                                     Progress& progress) {
  const Box3d& box = mosaic.fileBox2(0);
  const double w = box.max.x() - box.min.x(), h = box.max.y() - box.min.y(), whole = std::max(w, h) + 0.01;
  const double density = double(mosaic.filePoints2(0)) / std::max(1.0, w * h);
  const double side = std::min(whole, std::sqrt(kCellPoints / density));
  const PlanTile centre{"", 0.5 * (box.min.x() + box.max.x() - side), 0.5 * (box.min.y() + box.max.y() - side), side};
  SubProgress read(progress, 0.0, 0.3), check(progress, 0.3, 1.0);
  std::optional<EpochPair> sample;
  try {
    sample.emplace(mosaic.epochWindow(0, centre, 0, read), mosaic.epochWindow(1, centre, 0, read), f.epoch1, f.epoch2);
  } catch (const Error& e) {  // no epoch-1 point at the centre
    return groundOffsetUnchecked(f.epoch2, e.what());
  }
  const std::string where = side < whole ? ", on a " + std::to_string(std::lround(side)) + " m square at its centre" : "";
  return checkGroundOffset(*sample, preparation, check, where);
}

}  // namespace

bool predictMosaic(ChangeSegmentationModel& model, const ModelConfig& grid, const std::vector<PairFiles>& all,
                   const std::vector<std::size_t>& mine, const PredictOutputs& dirs, const PairPreparation& preparation,
                   const MosaicRecord& record, const MosaicAlone& alone, Progress& bar, const MosaicTileDone& done,
                   double cellSide, bool outputsAsGiven) {
  std::vector<std::string> files1, files2;
  for (const PairFiles& f : all) files1.push_back(f.epoch1), files2.push_back(f.epoch2);
  if (all.empty() || preparation.removeOutliers || preparation.registerEpochs || preparation.reprojectEpoch2 ||
      !StreamedPair::canStream(files1, files2))
    return false;
  // One tile has no neighbours: it is a mosaic only to be predicted cell by cell.
  if (all.size() == 1 && cellSide <= 0 && double(inspectLas(files2[0]).pointCount) <= kCellPoints) return false;
  // The headers' boxes choose each tile's neighbours (no point is decoded for that). Tiles whose
  // epoch-2 boxes overlap (cut with buffers) are predicted each alone.
  std::vector<Box3d> box1, box2;
  for (std::size_t t = 0; t < all.size(); ++t) {
    box1.push_back(inspectLas(files1[t]).bounds);
    box2.push_back(inspectLas(files2[t]).bounds);
  }
  for (std::size_t a = 0; a < all.size(); ++a)
    for (std::size_t b = a + 1; b < all.size(); ++b)
      if (box2[a].interiorsOverlapXY(box2[b])) {
        logWarning("the tiles are predicted each alone, without their neighbours' points at their edges: " + files2[b] +
                   " overlaps " + files2[a] + " in plan (tiles with buffers?)");
        return false;
      }
  const double buffer = predictionBuffer(grid);
  double predictSeconds = 0, statsSeconds = 0;
  std::size_t predicted = 0;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const PairFiles& f = all[mine[k]];
    SubProgress step(bar, double(k) / double(mine.size()), double(k + 1) / double(mine.size()));
    SubProgress prepare(step, 0.0, 0.25), offset(step, 0.25, 0.3), read(step, 0.3, 0.4), index(step, 0.4, 0.5),
        predict(step, 0.5, 1.0);
    // The tile and its neighbours within reach, as one mosaic (workflow/streamed_pair.h); the
    // tile first.
    std::vector<std::string> near1{files1[mine[k]]}, near2{files2[mine[k]]};
    for (std::size_t t = 0; t < all.size(); ++t)
      if (t != mine[k] && (box2[mine[k]].interiorsOverlapXY(box1[t], buffer + kNeighbourhoodReach) ||
                           box2[mine[k]].interiorsOverlapXY(box2[t], buffer + kNeighbourhoodReach)))
        near1.push_back(files1[t]), near2.push_back(files2[t]);
    std::optional<StreamedPair> mosaic;
    std::optional<TrainingData> data;
    std::optional<PredictJobResult> r;
    const PredictOutputs out = outputsAsGiven ? dirs : tileOutputs(dirs, f.name);
    nlohmann::json r0 = record(f);
    try {
      // The DTMs over the tile and its reach, not over the neighbours' whole extent.
      Box3d area = box2[mine[k]];
      area.min -= Eigen::Vector3d::Constant(buffer + kNeighbourhoodReach);
      area.max += Eigen::Vector3d::Constant(buffer + kNeighbourhoodReach);
      mosaic.emplace(near1, near2, 0.0, grid.network.inputFeatures, FeatureOptions{}, prepare, &area);
      mosaic->setChangeContext(grid.network.takesChangeContext(), grid.network.changeContextOptions());
      r0["config"]["mosaic"] = {{"tiles", near2.size()}, {"tile_buffer_m", buffer}, {"streamed", mosaic->record()}};
      if (preparation.offsetWarning > 0)
        r0["preparation"] = {{"ground_dz_median_m", checkTileGroundOffset(*mosaic, f, preparation, offset)}};
      if (const double size = cellSize(mosaic->fileBox2(0), mosaic->filePoints2(0), cellSide); size > 0) {
        try {
          SubProgress inCells(step, 0.3, 1.0);
          nlohmann::json r1 = r0;
          r1["config"]["mosaic"]["cell_m"] = size;
          r.emplace(predictFileInCells(model, *mosaic, 0, f, size, out, r1, inCells));
        } catch (const CellUnreadable& e) {
          // A cell's window with no epoch-1 point (where epoch 1 did not survey): the tile's
          // one window predicts such points from the cylinders around them.
          logWarning("tile " + f.name + " is predicted in one window, not cell by cell: " + e.what());
        }
      }
      if (!r) {
        std::vector<std::uint32_t> core2;
        EpochPair window = mosaic->fileWindow(0, f.name, buffer, core2, read);
        data.emplace(windowPredictionData(std::move(window), std::move(core2), grid, f, index));
      }
    } catch (const Cancelled&) {
      throw;
    } catch (const MosaicMismatch& e) {
      logWarning("tile " + f.name + " is predicted alone, without its neighbours' points at its edges: " + e.what());
      predicted += alone(f, step);
      continue;
    } catch (const Error& e) {
      // A neighbour's file unreadable, a sliver with no neighbour near it: said, then the tile
      // alone (which names what is wrong with the tile itself, or that a sliver gets no output).
      logWarning("tile " + f.name + " is predicted alone: " + e.what());
      predicted += alone(f, step);
      continue;
    }
    if (!r) r.emplace(runPredictJob(model, *data, out, r0, predict));
    printPrediction(*r, 0, outputsAsGiven ? f.epoch2 : "tile " + std::to_string(k + 1) + "/" + std::to_string(mine.size()) + " " + f.name, out);
    predictSeconds += r->predictSeconds;
    statsSeconds += r->statsSeconds;
    if (done) done(mine[k], *r);
    ++predicted;
  }
  printPredictionTime(predicted, predictSeconds, statsSeconds);
  return true;
}

bool predictTile(const PairFiles& tile, const std::vector<SliverTile>& slivers, const std::function<void()>& predict) {
  const auto sliver = std::find_if(slivers.begin(), slivers.end(), [&](const SliverTile& s) { return s.files.name == tile.name; });
  try {
    predict();
    return true;
  } catch (const Error& e) {
    if (sliver == slivers.end()) throw;
    logWarning("tile " + tile.name + ": " + std::to_string(sliver->points1) + " epoch-1 and " +
               std::to_string(sliver->points2) + " epoch-2 points, too few to predict alone (" + e.what() +
               "): its epoch-2 points get no output (predict E1 E2 --tile-size predicts them with their neighbours')");
    return false;
  }
}

void requireOutputDirectories(const char* command, const std::vector<std::string>& paths) {
  for (const std::string& p : paths)
    if (!p.empty() && std::filesystem::path(p).has_extension() && !std::filesystem::is_directory(p))
      throw UsageError(std::string(command) + ": with a directory of pairs the outputs are directories, one file per "
                       "tile under its name; '" + p + "' looks like a file");
}

void registerPredict(CLI::App& app) {
  auto* cmd = app.add_subcommand("predict", moduleCommandDescription("predict"));
  struct Opts {
    std::string model;
    std::vector<std::string> inputs;
    PredictOutputs out;
    float gridSpacing = 0;
    double tileSize = 0;
    std::string tilePart;
    PairPreparationOptions prep;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("model", o->model,
                  "A model written by dc3dcd train (DC3DCD: clusters; --supervised: classes), a random forest "
                  "or a DSM network (baseline --method rf|dsm-siamese|dsm-fc-ef --save-model)")
      ->required()->check(CLI::ExistingFile);
  cmd->add_option("inputs", o->inputs, "Epoch 1 and epoch 2 files, or one directory of pairs (tiles)")
      ->required()->expected(1, 2)->check(CLI::ExistingPath);
  cmd->add_option("-o,--out", o->out.cloudPath,
                  "Copy of epoch 2 with cluster_id, cluster_margin, covered (a supervised model or a forest: "
                  "change_class, change_confidence): .las .ply .txt (a directory of pairs: a directory, <tile>.las)");
  cmd->add_option("--txt", o->out.textPath,
                  "cluster_id (classes: change_class), one per line in epoch-2 file order (a directory of pairs: a "
                  "directory, <tile>.txt)");
  cmd->add_option("--stats", o->out.statsPath,
                  "Per-cluster statistics (classes: the change map's report), JSON (a directory of pairs: a "
                  "directory, <tile>_stats.json)");
  cmd->add_option("--grid-spacing", o->gridSpacing,
                  "Spacing of the prediction cylinders, m (default: the model's; smaller = more votes per point)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--tile-size", o->tileSize,
                  "Cut the pair E1 E2 into square tiles of this side (m, aligned on its multiples), each predicted "
                  "with a buffer as wide as the network reaches: the outputs are directories, one file per tile "
                  "(<x0>_<y0>), and the clusters are those of the whole pair. With a directory: each given tile "
                  "predicted in cells of this side among its neighbours' points, its outputs one file as before "
                  "(default: cells of about 1 M points for tiles of more)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--tiles", o->tilePart,
                  "I/N: predict only part I of N of the tiles (the directory's, or --tile-size's), tiles I, I + N, ... "
                  "(job arrays: the N parts together write what one process writes)");
  addPairPreparationOptions(cmd, o->prep);
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      if (o->out.cloudPath.empty() && o->out.textPath.empty() && o->out.statsPath.empty())
        throw UsageError("predict: give -o FILE, --txt FILE and/or --stats FILE (directories for a directory of pairs)");
      const bool tiles = o->inputs.size() == 1 || o->tileSize > 0;
      if (tiles) requireOutputDirectories("predict", {o->out.cloudPath, o->out.textPath, o->out.statsPath});
      else
        for (const std::string* p : {&o->out.cloudPath, &o->out.textPath, &o->out.statsPath})
          if (!p->empty()) prepareOutput(*p);  // before the pair is read and predicted
      // Under mpirun, rank r takes part r + 1 of N, as --tiles would.
      const ProcessGroup& ranks = ProcessGroup::world();
      if (ranks.size() > 1 && !o->tilePart.empty())
        throw UsageError("predict: under mpirun the ranks share the tiles; --tiles is for one process");
      if (ranks.size() > 1 && !tiles)
        throw UsageError("predict: under mpirun give a directory of pairs or --tile-size (the ranks share tiles)");
      const auto [part, parts] = ranks.size() > 1      ? std::pair<int, int>{ranks.rank() + 1, ranks.size()}
                                 : o->tilePart.empty() ? std::pair<int, int>{1, 1}
                                                       : parseTilePart(o->tilePart);
      std::vector<PairFiles> pairs = epochPairsFromArguments(o->inputs);
      const std::vector<PairFiles> allTiles = pairs;
      const std::vector<std::size_t> myTiles =
          o->inputs.size() == 1 ? tilesOfPart(pairs.size(), part, parts) : std::vector<std::size_t>{0};
      // The slivers of the whole directory, as training tells them (whatever part is predicted here).
      const std::vector<SliverTile> slivers = o->inputs.size() == 1 ? separateSliverTiles(pairs).slivers : std::vector<SliverTile>();
      if (o->inputs.size() == 1) {
        std::vector<PairFiles> mine;
        for (std::size_t t : myTiles) mine.push_back(pairs[t]);
        pairs = std::move(mine);
      } else if (parts > 1 && o->tileSize <= 0) {
        throw UsageError("predict: --tiles I/N shares tiles: give a directory of pairs, or --tile-size");
      }
      ProgressBar bar("predict");
      if (RandomForest::isForestFile(o->model)) {
        if (o->gridSpacing > 0) throw UsageError("predict: --grid-spacing is for network models, not a random forest");
        if (o->tileSize > 0) throw UsageError("predict: --tile-size is for network models, not a random forest");
        return predictWithForest(o->model, pairs, tiles, o->out, resolvePairPreparation(o->prep), bar);
      }
      if (DsmChangeNetwork::isDsmNetworkFile(o->model)) {
        if (o->gridSpacing > 0) throw UsageError("predict: --grid-spacing is for KPConv models, not a DSM network");
        if (o->tileSize > 0) throw UsageError("predict: --tile-size is for KPConv models, not a DSM network");
        return predictWithDsmNetwork(o->model, pairs, tiles, o->out, resolvePairPreparation(o->prep), bar);
      }
      ChangeSegmentationModel model = ChangeSegmentationModel::load(o->model);
      ModelConfig grid = model.config();  // the weights do not depend on the grid of the passes
      if (o->gridSpacing > 0) grid.data.gridSpacing = o->gridSpacing;
      const nlohmann::json config = nlohmann::json::parse(model.config().toJson());
      const PairPreparation& preparation = resolvePairPreparation(o->prep);
      if (o->tileSize > 0 && o->inputs.size() == 2)
        return predictCutTiles(model, o->model, grid, pairs[0], o->tileSize, {part, parts}, o->out, preparation, bar);
      const auto mosaicRecord = [&](const PairFiles& f) {
        return makeRunRecord("predict", model.seed(),
                             {{"model", o->model}, {"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"tile", f.name},
                              {"grid_spacing_m", grid.data.gridSpacing}, {"config", config}});
      };
      double predictSeconds = 0, statsSeconds = 0;
      // One tile in memory at a time: its data goes when the next one is read.
      const auto predictAlone = [&](const PairFiles& f, const std::string& label, Progress& tile) {
        return predictTile(f, slivers, [&] {
          const nlohmann::json record = makeRunRecord(
              "predict", model.seed(),
              {{"model", o->model}, {"epoch1", f.epoch1}, {"epoch2", f.epoch2}, {"tile", f.name},
               {"grid_spacing_m", grid.data.gridSpacing}, {"config", config}});
          const PredictOutputs out = tiles ? tileOutputs(o->out, f.name) : o->out;
          const PredictJobResult r = predictPairWhole(model, grid, f, {}, preparation, out, record, label, tile);
          predictSeconds += r.predictSeconds;
          statsSeconds += r.statsSeconds;
        });
      };
      if (o->inputs.size() == 1 &&
          predictMosaic(model, grid, allTiles, myTiles, o->out, preparation, mosaicRecord,
                        [&](const PairFiles& f, Progress& p) { return predictAlone(f, "tile " + f.name, p); }, bar,
                        {}, o->tileSize))
        return;
      if (o->tileSize > 0)
        throw UsageError("predict: --tile-size on a directory cuts its tiles into cells, which needs LAS/LAZ tiles "
                         "that do not overlap, without --remove-outliers, --register or --reproject");
      // A pair of more than 1 M epoch-2 points, as a given tile: cell by cell (memory of a cell's
      // window, not of the pair), into the files asked for. A cloud written cell by cell is LAS/LAZ.
      const FileFormat cloudFormat = o->out.cloudPath.empty() ? FileFormat::Las : formatFromExtension(o->out.cloudPath);
      if (o->inputs.size() == 2 && (cloudFormat == FileFormat::Las || cloudFormat == FileFormat::Laz) &&
          predictMosaic(model, grid, pairs, {0}, o->out, preparation, mosaicRecord,
                        [&](const PairFiles& f, Progress& p) { return predictAlone(f, f.epoch2, p); }, bar, {}, 0, true))
        return;
      std::size_t predicted = 0;
      for (std::size_t t = 0; t < pairs.size(); ++t) {
        const PairFiles& f = pairs[t];
        const double n = double(pairs.size());
        SubProgress tile(bar, double(t) / n, double(t + 1) / n);
        predicted += predictAlone(
            f, tiles ? "tile " + std::to_string(t + 1) + "/" + std::to_string(pairs.size()) + " " + f.name : f.epoch2, tile);
      }
      printPredictionTime(predicted, predictSeconds, statsSeconds);
    });
  });
}

}  // namespace dc3dcd::cli
