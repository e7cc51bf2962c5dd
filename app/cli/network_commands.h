// The network commands (train, predict, run, demo, refine): built into the dc3dcd-network module, which
// `dc3dcd` loads only when one of them runs (command_modules.h), so that LibTorch is loaded only
// then. Declarations shared by the module's files.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "cli_support.h"
#include "dl_workflow/dc3dcd_job.h"

namespace dc3dcd::cli {

void registerTrain(CLI::App& app);
void registerPredict(CLI::App& app);
void registerRun(CLI::App& app);
void registerDemo(CLI::App& app);
void registerRefine(CLI::App& app);

// Options of train, shared by run: the raw words, and the job they resolve to.
struct TrainCommandOptions {
  std::vector<std::string> inputs;
  std::string backbone;
  bool withFeatures = false, withoutFeatures = false;
  int clusters = 0, epochs = 0, clusterCylinders = -1;
  std::string residentTiles = "auto";  // --resident-tiles: auto, 0 (all, read whole) or N
  // --tile-size: one LAS/LAZ pair (or each given tile) cut into tiles of this size first; 0: read
  // whole; < 0 (the default): a pair of more than kWholeTrainingPoints epoch-2 points is cut at
  // trainingTileSize (workflow/tile_cut.h), anything else read whole (resolveTrainingTiles).
  double tileSize = -1;
  dc3dcd::TrainJobOptions job;
  PairPreparationOptions prep;  // --register [METHOD] & co
  std::vector<dc3dcd::SliverTile> slivers;  // a directory's tiles left out of training (trainingPairsOfThisRank)
};
void addTrainOptions(CLI::App* cmd, TrainCommandOptions& o);
void applyTrainOverrides(TrainCommandOptions& o);

// train/run --tile-size: the pair (E1 E2), or (train) each given tile of a directory, cut as `dc3dcd tile`
// cuts it (no buffer) into a directory beside the model, which o.inputs then names: trained as
// that directory is (streamed, --resident-tiles), removed when this goes. The same model as `tile`
// then `train DIR`; memory bounded by the resident tiles instead of the pair. Without
// --tile-size, one LAS/LAZ pair of more than kWholeTrainingPoints epoch-2 points is cut so at
// trainingTileSize (said), unless something needs it whole (mpirun, --register, --remove-outliers,
// --reproject, labels or truth in a file: said too).
class CutPairForTraining {
 public:
  // `pairOnly` (run): a directory is never cut (its outputs are per given tile; --tile-size refused).
  CutPairForTraining(TrainCommandOptions& o, dc3dcd::Progress& progress, bool pairOnly = false);
  ~CutPairForTraining();
  CutPairForTraining(const CutPairForTraining&) = delete;
  CutPairForTraining& operator=(const CutPairForTraining&) = delete;
  // Whether one pair (E1 E2) was cut: its files are then `pair`.
  bool cutOnePair() const { return !pair_.epoch2.empty(); }
  const dc3dcd::PairFiles& pair() const { return pair_; }

 private:
  std::size_t cutEachTile(const std::vector<dc3dcd::PairFiles>& given, double tileSize, dc3dcd::Progress& progress);
  std::string dir_;
  dc3dcd::PairFiles pair_;
};
// The pairs of `train`/`run` this process trains on: a directory's tiles less its slivers
// (workflow/tile_files.h: separateSliverTiles; each named in a warning, kept in o.slivers), then
// all of them, or under mpirun with several
// ranks its own (the tiles of a directory round robin over the ranks; fewer tiles than ranks:
// every rank all of them, sharing the grid) with o.job set for data-parallel training; ranks
// other than 0 then print nothing but warnings and errors.
std::vector<dc3dcd::PairFiles> trainingPairsOfThisRank(TrainCommandOptions& o);
// The training data of `train`/`run` for this rank: its pairs read whole (one pair, --resident-tiles
// 0, or --truth/--supervised/--contrastive with auto), or as streamed tiles (--resident-tiles N;
// auto: as many as fit in 512 MiB, every tile when they all fit). Streamed data has no `pairs`.
dc3dcd::TrainingData trainingDataOfThisRank(TrainCommandOptions& o, const dc3dcd::ModelConfig& config,
                                            dc3dcd::Progress& progress);
// One tile's prediction: its counts and the files written (stdout); then the time of all tiles.
void printPrediction(const dc3dcd::PredictJobResult& r, std::size_t tile, const std::string& name,
                     const dc3dcd::PredictOutputs& out);
void printPredictionTime(std::size_t tiles, double predictSeconds, double statsSeconds);
// One pair read whole (prepared as `preparation` says) and predicted into `out`, said as `label`:
// the tiles predicted alone (streamed, slivers, a mosaic's misfits) and a pair whose cells cannot
// all be read. `record` gets the pair's preparation under config.preparation.
dc3dcd::PredictJobResult predictPairWhole(dc3dcd::ChangeSegmentationModel& model, const dc3dcd::ModelConfig& config,
                                          const dc3dcd::PairFiles& pair, const dc3dcd::FeatureOptions& features,
                                          const dc3dcd::PairPreparation& preparation, const dc3dcd::PredictOutputs& out,
                                          nlohmann::json record, const std::string& label, dc3dcd::Progress& progress);
// Runs `predict` on `tile`. A sliver (one of `slivers`) is predicted alone when it can be; when it
// cannot (its epochs a point or two, apart in plan), one warning names it and says its points get
// no output, and this returns false. Any other tile's error goes on up.
bool predictTile(const dc3dcd::PairFiles& tile, const std::vector<dc3dcd::SliverTile>& slivers,
                 const std::function<void()>& predict);
// A directory's LAS/LAZ tiles read as a campaign, for predict DIR and run DIR: each tile of
// `mine` (indices into `all`) read with its neighbours within reach as one mosaic
// (workflow/streamed_pair.h; neighbours chosen by their headers' boxes) and predicted among their
// points within predictionBuffer(grid), so that it gets the clusters of the tiles read whole (but
// for float rounding: the points come tile by tile). Its outputs go under its name in `dirs`
// (tileOutputs), record(tile) is its run record (the mosaic added to its config), then
// done(index, prediction). A tile of more than 1 M epoch-2 points is predicted cell by cell
// (predictFileInCells: memory bounded by a cell's window, not by the tile); `cellSide` > 0: every
// tile wider than it, in cells of that side (predict DIR --tile-size). A tile whose
// neighbourhood cannot be one cloud (MosaicMismatch: channels or scales differ) is said and given
// to alone() (false: it got no output). False, having predicted nothing, when the tiles are not a
// campaign: one tile of at most 1 M points, PLY, a preparation that needs each pair whole, or
// tiles whose epoch-2 boxes overlap (cut with buffers: said). Each tile's median ground dz is
// checked (--offset-warning) as preparePair checks a pair read whole, on about 1 M epoch-2 points
// at its centre. `outputsAsGiven`: `dirs` are one tile's own outputs (predict E1 E2 of
// a pair of more than 1 M epoch-2 points: one file each, as of the pair read whole).
using MosaicRecord = std::function<nlohmann::json(const dc3dcd::PairFiles&)>;
using MosaicAlone = std::function<bool(const dc3dcd::PairFiles&, dc3dcd::Progress&)>;  // false: no output
using MosaicTileDone = std::function<void(std::size_t, dc3dcd::PredictJobResult&)>;
bool predictMosaic(dc3dcd::ChangeSegmentationModel& model, const dc3dcd::ModelConfig& grid,
                   const std::vector<dc3dcd::PairFiles>& all, const std::vector<std::size_t>& mine,
                   const dc3dcd::PredictOutputs& dirs, const dc3dcd::PairPreparation& preparation,
                   const MosaicRecord& record, const MosaicAlone& alone, dc3dcd::Progress& bar,
                   const MosaicTileDone& done = {}, double cellSide = 0, bool outputsAsGiven = false);
// UsageError when an output path given for a directory of pairs looks like a file (x.las, x.txt).
void requireOutputDirectories(const char* command, const std::vector<std::string>& paths);
// One line per finished epoch on stderr (unless --quiet).
void printEpoch(const std::vector<dc3dcd::EpochRecord>& log);

}  // namespace dc3dcd::cli
