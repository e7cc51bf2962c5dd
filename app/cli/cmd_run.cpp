// dc3dcd run (E1 E2 | DIR) -o DIR: train, predict and, with --truth, score — the whole DC3DCD
// method in one command on the same data in memory. A directory of pairs is predicted and scored
// whole: every tile it trains on gets its outputs under its name, and one cumulative report.
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <map>

#include "common/freed_memory.h"
#include "common/process_group.h"
#include "eval/tile_eval.h"
#include "network_commands.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

namespace {

// With --truth: the tiles' clusters scored together under one mapping (report.json and a table).
void scoreClusters(std::vector<TileLabels> labels, const TrainJobOptions& job, const ModelConfig& config,
                   const std::string& dir, const std::string& what) {
  EvalOptions eo;
  eo.clusters = config.network.clusters;
  eo.seed = job.settings.seed;
  const TiledEvalReport report = evaluateTiles(std::move(labels), ClassSchema::load(job.truthSchema), eo);
  writeJsonFile(outputPath(dir, "report.json"), report.toJson());
  std::printf("\nDC3DCD (%s, K = %d, majority mapping on epoch 2 of %s)\n%s", backboneName(config.network.backbone).c_str(),
              config.network.clusters, what.c_str(), report.table().c_str());
}

// A big pair trained on the tiles it was cut into: predicted from its files cell by cell, as
// `predict MODEL E1 E2` predicts it, into the run's files; with --truth (an epoch-2 attribute,
// CutPairForTraining) scored against the epoch-2 file's values.
void predictCutPair(ChangeSegmentationModel& model, const ModelConfig& config, const PairFiles& f, const std::string& dir,
                    const std::string& txt, const TrainJobOptions& job, const nlohmann::json& record,
                    const PairPreparation& preparation, Progress& progress) {
  const PredictOutputs out{outputPath(dir, "clusters.las"), txt, outputPath(dir, "clusters_stats.json")};
  std::vector<std::int32_t> clusters;
  const auto keep = [&](std::size_t, PredictJobResult& r) { clusters = std::move(r.tiles[0].cluster); };
  // A pair whose cells cannot all be read (a cell with no epoch-1 point) is predicted in one window there.
  const auto whole = [&](const PairFiles& pair, Progress& p) {
    PredictJobResult r = predictPairWhole(model, config, pair, job.settings.features, preparation, out, record, pair.epoch2, p);
    keep(0, r);
    return true;
  };
  if (!predictMosaic(model, config, {f}, {0}, out, preparation, [&](const PairFiles&) { return record; }, whole, progress,
                     keep, 0, true))
    whole(f, progress);
  if (job.truth.empty()) return;
  std::vector<std::int32_t> truth = readPerPointValues(f.epoch2, job.truth);
  if (truth.size() != clusters.size())
    throwFileError(f.epoch2, std::to_string(truth.size()) + " " + job.truth + " values for " + std::to_string(clusters.size()) +
                                 " predicted points (internal)");
  scoreClusters({{f.name, std::move(clusters), std::move(truth)}}, job, config, dir, f.name);
}

}  // namespace

void registerRun(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", moduleCommandDescription("run"));
  struct Opts {
    TrainCommandOptions train;
    std::string dir, txt;
  };
  auto o = std::make_shared<Opts>();
  addTrainOptions(cmd, o->train);
  cmd->add_option("-o,--out", o->dir,
                  "Output folder: model.dc3dcd (+ checkpoint, log), clusters.las, clusters_stats.json, report.json "
                  "(a directory of pairs: clusters/<tile>.las and clusters/<tile>_stats.json)")
      ->required();
  cmd->add_option("--txt", o->txt,
                  "Also cluster_id one per line (epoch-2 file order; a directory of pairs: a directory, <tile>.txt)");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      applyTrainOverrides(o->train);
      const bool tiles = o->train.inputs.size() == 1;
      if (tiles) requireOutputDirectories("run", {o->txt});
      TrainJobOptions& job = o->train.job;
      const ModelConfig config = job.settings.resolve();
      job.modelPath = outputPath(o->dir, "model.dc3dcd");
      ProgressBar bar("run");
      SubProgress cutting(bar, 0.0, 0.02), prepare(bar, 0.02, 0.1), train(bar, 0.1, 0.9), predict(bar, 0.9, 1.0);
      const CutPairForTraining cut(o->train, cutting, true);
      TrainingData data = trainingDataOfThisRank(o->train, config, prepare);
      const std::vector<std::vector<std::int32_t>> truth = readTruthPerTile(data, job.truth);
      const TrainJobResult trained = runTrainJob(data, job, train, printEpoch);
      std::printf("trained in %.1f s: %s\n", trained.trainSeconds, job.modelPath.c_str());
      if (job.ranks) {
        // Rank 0 wrote the model; each rank then predicts its own tiles (one pair: rank 0 alone).
        ProcessGroup::world().barrier();
        if (job.sharedTiles && job.ranks->rank() > 0) return;
      }
      ChangeSegmentationModel model = ChangeSegmentationModel::load(job.modelPath);
      if (cut.cutOnePair()) {
        data = TrainingData{};  // its resident tiles (~0.5 GB) are not what the cells are read from
        returnFreedMemory();
        return predictCutPair(model, config, cut.pair(), o->dir, o->txt, job, trained.record,
                              resolvePairPreparation(o->train.prep), predict);
      }
      const std::string tileDir = (std::filesystem::path(o->dir) / "clusters").string();
      std::vector<PredictOutputs> out;
      for (const PairFiles& f : data.files)
        out.push_back(tiles ? tileOutputs({tileDir, o->txt, tileDir}, f.name)
                            : PredictOutputs{outputPath(o->dir, "clusters.las"), o->txt,
                                             outputPath(o->dir, "clusters_stats.json")});
      // A tile read again and predicted alone: streamed tiles, and the slivers left out of training
      // (rank 0 predicts those; one that cannot be predicted alone is named, workflow/tile_files.h).
      double predictSeconds = 0, statsSeconds = 0;
      std::size_t alone = 0;
      const auto predictAlone = [&](const PairFiles& f, const PredictOutputs& outputs, Progress& progress) {
        PredictJobResult r = predictPairWhole(model, config, f, job.settings.features, resolvePairPreparation(o->train.prep),
                                              outputs, trained.record, "tile " + f.name, progress);
        predictSeconds += r.predictSeconds;
        statsSeconds += r.statsSeconds;
        ++alone;
        return r;
      };
      const auto predictSliver = [&](const PairFiles& f, Progress& progress) {
        return predictTile(f, o->train.slivers, [&] { predictAlone(f, tileOutputs({tileDir, o->txt, tileDir}, f.name), progress); });
      };
      const auto predictSlivers = [&] {
        if (job.ranks && job.ranks->rank() > 0) return;
        for (const SliverTile& s : o->train.slivers) predictSliver(s.files, noProgress());
      };
      // With --truth: every trained tile's clusters scored together under one mapping.
      const auto scoreTiles = [&](std::vector<std::vector<std::int32_t>>& clusters) {
        if (truth.empty()) return;
        std::vector<TileLabels> labels;
        for (std::size_t t = 0; t < data.files.size(); ++t) {
          if (clusters[t].size() != truth[t].size())
            throw Error("run: tile " + data.files[t].name + ": " + std::to_string(clusters[t].size()) + " predicted points for " +
                        std::to_string(truth[t].size()) + " truth values (internal)");
          labels.push_back({data.files[t].name, std::move(clusters[t]), truth[t]});
        }
        scoreClusters(std::move(labels), job, config, o->dir,
                      tiles ? "all " + std::to_string(data.files.size()) + " tiles together" : data.files[0].name);
      };
      // LAS/LAZ tiles as one mosaic: this rank's tiles (and rank 0 the slivers) each predicted
      // among its neighbours' points, as predict DIR does.
      std::vector<std::vector<std::int32_t>> mosaicClusters(data.files.size());
      if (tiles) {
        const std::vector<PairFiles> all = epochPairsFromArguments(o->train.inputs);
        std::map<std::string, std::size_t> trainedTile;
        for (std::size_t t = 0; t < data.files.size(); ++t) trainedTile[data.files[t].name] = t;
        std::vector<std::size_t> mine;
        for (std::size_t i = 0; i < all.size(); ++i) {
          const bool sliver = std::any_of(o->train.slivers.begin(), o->train.slivers.end(),
                                          [&](const SliverTile& s) { return s.files.name == all[i].name; });
          if (trainedTile.count(all[i].name) || (sliver && (!job.ranks || job.ranks->rank() == 0))) mine.push_back(i);
        }
        const auto keep = [&](std::size_t i, PredictJobResult& r) {
          if (const auto it = trainedTile.find(all[i].name); it != trainedTile.end()) mosaicClusters[it->second] = std::move(r.tiles[0].cluster);
        };
        const auto withoutNeighbours = [&](const PairFiles& f, Progress& p) {
          const auto it = trainedTile.find(f.name);
          if (it == trainedTile.end()) return predictSliver(f, p);
          mosaicClusters[it->second] = std::move(predictAlone(f, out[it->second], p).tiles[0].cluster);  // kept for --truth
          return true;
        };
        if (predictMosaic(model, config, all, mine, {tileDir, o->txt, tileDir}, resolvePairPreparation(o->train.prep),
                          [&](const PairFiles&) { return trained.record; }, withoutNeighbours, predict, keep)) {
          scoreTiles(mosaicClusters);
          return;
        }
      }
      if (data.pairs.empty()) {  // streamed tiles: read again one at a time (truth is then not read)
        for (std::size_t t = 0; t < data.files.size(); ++t) {
          const double n = double(data.files.size());
          SubProgress tile(predict, double(t) / n, double(t + 1) / n);
          predictAlone(data.files[t], out[t], tile);
        }
        predictSlivers();
        printPredictionTime(alone, predictSeconds, statsSeconds);
        return;
      }
      PredictJobResult predicted = runPredictJob(model, data, out, trained.record, predict);
      for (std::size_t t = 0; t < data.files.size(); ++t)
        printPrediction(predicted, t, tiles ? "tile " + data.files[t].name : data.files[t].epoch2, out[t]);
      predictSlivers();
      printPredictionTime(data.files.size() + alone, predicted.predictSeconds + predictSeconds,
                          predicted.statsSeconds + statsSeconds);
      std::vector<std::vector<std::int32_t>> clusters;
      for (RawPrediction& p : predicted.tiles) clusters.push_back(std::move(p.cluster));
      scoreTiles(clusters);
    });
  });
}

}  // namespace dc3dcd::cli
