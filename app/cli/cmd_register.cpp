// dc3dcd register E1 E2 -o E2_aligned.las: estimates the transform that moves epoch 2 onto epoch 1
// (vertical shift, then rigid ICP / GICP on stable surfaces with PCL), applies it to epoch 2 and
// writes it atomically with a `coverage` dimension; the run record (transform, residuals before
// and after) goes into the LAS and beside the output as JSON.
#include <cstdio>
#include <filesystem>

#include "cli_support.h"
#include "common/log.h"
#include "features/hand_crafted.h"
#include "io/cloud_io.h"
#include "registration/coverage.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

namespace {

void printStats(const char* what, const ResidualStats& before, const ResidualStats& after) {
  std::printf("  %-16s median %+8.3f -> %+8.3f m   NMAD %7.3f -> %7.3f m   RMS %7.3f -> %7.3f m   (%zu -> %zu)\n", what,
              before.median, after.median, before.nmad, after.nmad, before.rms, after.rms, before.count, after.count);
}

void printResult(const RegistrationResult& r, std::size_t uncovered, std::size_t points) {
  const Eigen::Vector3d t = r.translation(), a = r.rotationDegrees();
  std::printf("registration (%s%s): %zu / %zu ground and %zu / %zu stable points (epoch 1 / epoch 2)\n",
              registrationMethodName(r.method), r.converged ? "" : ", NOT converged", r.groundPoints1, r.groundPoints2,
              r.stablePoints1, r.stablePoints2);
  std::printf("  transform of epoch 2 about the origin (%.2f, %.2f, %.2f):\n", r.origin.x(), r.origin.y(), r.origin.z());
  for (int i = 0; i < 4; ++i)
    std::printf("    %12.8f %12.8f %12.8f %10.4f\n", r.transform(i, 0), r.transform(i, 1), r.transform(i, 2), r.transform(i, 3));
  std::printf("  translation %+.3f %+.3f %+.3f m, rotation about x y z %+.4f %+.4f %+.4f deg\n", t.x(), t.y(), t.z(),
              a.x(), a.y(), a.z());
  printStats("ground dz", r.groundDzBefore, r.groundDzAfter);
  printStats("point-to-plane", r.planeBefore, r.planeAfter);
  std::printf("  coverage: %zu of %zu epoch-2 points have no epoch-1 data within the feature radius\n", uncovered, points);
}

}  // namespace

void registerRegister(CLI::App& app) {
  auto* cmd = app.add_subcommand("register", "Align epoch 2 on epoch 1 (vertical shift, ICP / GICP on ground and planar surfaces)");
  struct Opts {
    std::string e1, e2, out;
    PairPreparationOptions prep;
    float coverageRadius = FeatureOptions{}.radius;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("epoch1", o->e1, "First epoch (the reference, not moved)")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->e2, "Second epoch (moved onto epoch 1)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "Aligned epoch 2 (.las .ply .txt), with `coverage`; the run record beside it as .json")->required();
  addPairPreparationOptions(cmd, o->prep, true);
  cmd->add_option("--coverage-radius", o->coverageRadius, "Covered: epoch 1 has a point this close in plan, m (the features' radius)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("--json", o->json, "Print the run record as JSON");
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const PairPreparation& prep = resolvePairPreparation(o->prep);
      ProgressBar bar("register");
      PreparedPair p = loadPreparedPair(o->e1, o->e2, prep, bar);
      PointCloud& e2 = p.pair.epoch2();
      const std::vector<std::uint8_t> coverage = epoch2Coverage(p.pair, o->coverageRadius);
      addCoverageChannel(e2, coverage);
      nlohmann::json config = p.record;
      config["coverage"] = {{"radius_m", o->coverageRadius}, {"uncovered", uncoveredCount(coverage)}, {"points", e2.size()}};
      const nlohmann::json record = makeRunRecord("register", 0, config);
      attachRunRecord(e2, record);
      writeCloud(e2, o->out, {}, bar);
      writeJsonFile(std::filesystem::path(o->out).replace_extension(".json").string(), record);
      if (o->json) {
        std::printf("%s\n", record.dump().c_str());
      } else {
        printResult(*p.registration, uncoveredCount(coverage), e2.size());
      }
    });
  });
}

}  // namespace dc3dcd::cli
