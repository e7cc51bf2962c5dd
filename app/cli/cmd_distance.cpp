// dc3dcd distance c2c|m3c2 E1 E2: change distances on epoch 2 (C2C, M3C2 with radii), optional
// Otsu binarisation of C2C (the paper's y_sim source).
#include <cstdio>

#include "baselines/c2c.h"
#include "baselines/m3c2.h"
#include "baselines/otsu.h"
#include "cli_support.h"
#include "common/log.h"
#include "geometry/grid_subsampling.h"
#include "features/hand_crafted.h"
#include "io/cloud_io.h"
#include "registration/coverage.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

namespace {

struct PairArgs {
  std::string e1, e2, out, txt;
  bool reproject = false;
  PairPreparationOptions prep;
};

void addPairArgs(CLI::App* cmd, PairArgs& a) {
  cmd->add_option("epoch1", a.e1, "First epoch (the reference)")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", a.e2, "Second epoch (distances computed for its points)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", a.out, "Copy of epoch 2 (or of the core points) with the distances as extra dimensions");
  cmd->add_option("--txt", a.txt, "The distance, one per line (nan = no data)");
  cmd->add_flag("--reproject", a.reproject, "When the epochs' CRSs differ, transform epoch 2 into epoch 1's CRS (PROJ) instead of refusing");
  addPairPreparationOptions(cmd, a.prep);
}

// The pair, read, cleaned and registered as the options say (workflow/epoch_files.h).
PreparedPair loadPair(PairArgs& a, Progress& progress) {
  a.prep.preparation.reprojectEpoch2 = a.reproject;
  return loadPreparedPair(a.e1, a.e2, resolvePairPreparation(a.prep), progress);
}

void requireOutput(const PairArgs& a) {
  if (a.out.empty() && a.txt.empty()) throw UsageError("distance: give -o FILE and/or --txt FILE");
}

void registerC2C(CLI::App* parent) {
  auto* cmd = parent->add_subcommand("c2c", "Cloud-to-cloud distance of every epoch-2 point to epoch 1");
  struct Opts {
    PairArgs pair;
    std::string model = "nn";
    C2COptions c2c;
    bool otsu = false, includeUncovered = false;
    float coverageRadius = FeatureOptions{}.radius;
  };
  auto o = std::make_shared<Opts>();
  addPairArgs(cmd, o->pair);
  cmd->add_option("--coverage-radius", o->coverageRadius, "Covered: epoch 1 has a point this close in plan, m (the features' radius)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("--include-uncovered", o->includeUncovered,
                "Let the points without epoch-1 data within the coverage radius count in the Otsu threshold");
  cmd->add_option("--model", o->model, "nn: nearest point; plane: least-squares plane on the k nearest (CloudCompare's local model)")
      ->check(CLI::IsMember({"nn", "plane"}))->capture_default_str();
  cmd->add_option("--k", o->c2c.localModelNeighbours, "Neighbours of the local plane")->capture_default_str()->check(CLI::Range(3, 1000));
  cmd->add_flag("--split", o->c2c.splitComponents, "Also write c2c_dz (signed vertical) and c2c_dxy (horizontal)");
  cmd->add_flag("--otsu", o->otsu, "Also write c2c_otsu_changed: 1 where the distance is above its Otsu threshold");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      requireOutput(o->pair);
      o->c2c.model = o->model == "nn" ? C2CModel::NearestNeighbour : C2CModel::LeastSquaresPlane;
      ProgressBar bar("c2c");
      PreparedPair prepared = loadPair(o->pair, bar);
      EpochPair& pair = prepared.pair;
      const C2CResult r = computeC2C(pair, o->c2c, bar);
      PointCloud& e2 = pair.epoch2();
      addC2CChannels(e2, r);
      // Uncovered points measure the distance to epoch 1's edge, not change: reported, flagged,
      // and kept out of the threshold unless asked.
      const std::vector<std::uint8_t> coverage = epoch2Coverage(pair, o->coverageRadius);
      addCoverageChannel(e2, coverage);
      const std::size_t uncovered = uncoveredCount(coverage);
      logInfo(std::to_string(uncovered) + " of " + std::to_string(e2.size()) +
              " epoch-2 points outside epoch 1's coverage (no epoch-1 point within " + std::to_string(o->coverageRadius) + " m in plan)");
      nlohmann::json config = {{"model", o->model}, {"k", o->c2c.localModelNeighbours}, {"preparation", prepared.record},
                               {"coverage", {{"radius_m", o->coverageRadius}, {"uncovered", uncovered}}}};
      if (o->otsu) {
        const std::vector<float> counted = o->includeUncovered ? r.distance : coveredOnly(r.distance, coverage);
        const double t = otsuThreshold(counted);
        addOtsuChangedChannel(e2, changedAbove(counted, t));
        logInfo("Otsu threshold on C2C: " + std::to_string(t) + " m" +
                (o->includeUncovered ? std::string(" (uncovered points included)") : std::string(" (covered points only)")));
        config["otsu"] = {{"threshold_m", t}, {"include_uncovered", o->includeUncovered}};
      }
      attachRunRecord(e2, makeRunRecord("distance c2c", 0, config));
      if (!o->pair.out.empty()) writeCloud(e2, o->pair.out, {}, bar);
      if (!o->pair.txt.empty()) writePerPointValues(o->pair.txt, r.distance);
    });
  });
}

void registerM3C2(CLI::App* parent) {
  auto* cmd = parent->add_subcommand("m3c2",
      "M3C2 distance at core points. All lengths are RADII: CloudCompare's dialog asks for diameters "
      "(its normal scale D = 2 x --normal-radius, projection scale d = 2 x --cylinder-radius)");
  struct Opts {
    PairArgs pair;
    std::string core, normalSource = "epoch1", convention = "dc3dcd";
    double coreSpacing = 0;
    bool median = false, vertical = false;
    M3C2Options m3c2;
  };
  auto o = std::make_shared<Opts>();
  addPairArgs(cmd, o->pair);
  cmd->add_option("--normal-radius", o->m3c2.normalRadius, "RADIUS of the normal sphere, m")->required()->check(CLI::PositiveNumber);
  cmd->add_option("--cylinder-radius", o->m3c2.cylinderRadius, "RADIUS of the projection cylinder, m")->required()->check(CLI::PositiveNumber);
  cmd->add_option("--cylinder-half-length", o->m3c2.cylinderHalfLength, "HALF-length of the cylinder along the normal, m")
      ->required()->check(CLI::PositiveNumber);
  cmd->add_option("--core", o->core, "Core points file (default: every epoch-2 point)")->check(CLI::ExistingFile);
  cmd->add_option("--core-spacing", o->coreSpacing, "Core points = epoch 2 subsampled on this grid, m")->check(CLI::PositiveNumber);
  cmd->add_option("--normal-source", o->normalSource, "Points the normals come from")
      ->check(CLI::IsMember({"epoch1", "epoch2", "both"}))->capture_default_str();
  cmd->add_flag("--vertical", o->vertical, "Vertical normals (no PCA): a DEM of difference on points");
  cmd->add_flag("--median", o->median, "Median and interquartile range instead of mean and std dev");
  cmd->add_option("--registration-error", o->m3c2.registrationError, "Registration error added to the LoD, m")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--convention", o->convention,
                  "dc3dcd (as CloudCompare's qM3C2) or pdal (as PDAL's filters.m3c2 computes it: its normal "
                  "neighbourhood and zero normal, one-pass variance, a LoD from 1 point per cylinder, core points "
                  "from epoch 1, its dimension names; README 'M3C2 conventions')")
      ->check(CLI::IsMember({"dc3dcd", "pdal"}))->capture_default_str();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      requireOutput(o->pair);
      if (!o->core.empty() && o->coreSpacing > 0) throw UsageError("distance m3c2: --core and --core-spacing exclude each other");
      auto& m = o->m3c2;
      m.normalSource = o->normalSource == "epoch1" ? M3C2NormalSource::Epoch1
                       : o->normalSource == "epoch2" ? M3C2NormalSource::Epoch2 : M3C2NormalSource::Both;
      if (o->vertical) m.orientation = M3C2Orientation::Vertical;
      if (o->median) m.statistic = M3C2Statistic::Median;
      const M3C2Convention convention = o->convention == "pdal" ? M3C2Convention::Pdal : M3C2Convention::Dc3dcd;
      applyM3C2Convention(m, convention);
      checkM3C2Options(m);
      ProgressBar bar("m3c2");
      PreparedPair prepared = loadPair(o->pair, bar);
      EpochPair& pair = prepared.pair;
      // PDAL's core points are a subset of the reference cloud, ours of epoch 2.
      const PointCloud& coreSource = convention == M3C2Convention::Pdal ? pair.epoch1() : pair.epoch2();
      PointCloud core = !o->core.empty()      ? readCloud(o->core)
                        : o->coreSpacing > 0 ? gridSubsample(coreSource, o->coreSpacing).cloud
                                             : coreSource;
      const M3C2Result r = computeM3C2(pair, core, m, bar);
      addM3C2Channels(core, r, convention);
      logInfo("M3C2: " + std::to_string(r.size()) + " core points, " + std::to_string(r.significantCount) +
              " significant, " + std::to_string(r.emptyCylinderCount) + " without data");
      if (r.degenerateNormalCount)
        logWarning("M3C2 (pdal): " + std::to_string(r.degenerateNormalCount) +
                   " core points have fewer than 3 epoch-1 points within the normal radius (or only coincident "
                   "ones): PDAL's zero normal makes their cylinder a sphere of the cylinder radius, distance 0");
      attachRunRecord(core, makeRunRecord("distance m3c2", 0,
                                          {{"normal_radius_m", m.normalRadius}, {"cylinder_radius_m", m.cylinderRadius},
                                           {"cylinder_half_length_m", m.cylinderHalfLength}, {"normal_source", o->normalSource},
                                           {"registration_error_m", m.registrationError}, {"median", o->median},
                                           {"convention", o->convention}, {"preparation", prepared.record}}));
      if (!o->pair.out.empty()) writeCloud(core, o->pair.out, {}, bar);
      if (!o->pair.txt.empty()) writePerPointValues(o->pair.txt, r.distance);
    });
  });
}

}  // namespace

void registerDistance(CLI::App& app) {
  auto* cmd = app.add_subcommand("distance", "Change distances on epoch 2: c2c or m3c2");
  cmd->require_subcommand(1);
  registerC2C(cmd);
  registerM3C2(cmd);
}

}  // namespace dc3dcd::cli
