// dc3dcd features E1 E2 -o DIR: the 10 hand-crafted features of both epochs as extra dimensions.
#include <filesystem>

#include "cli_support.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd::cli {

void addFeatureOptions(CLI::App* cmd, FeatureOptions& o) {
  cmd->add_option("--knn", o.knn, "Neighbours of the eigen-features, the point included (reference: 10)")
      ->capture_default_str()->check(CLI::Range(3, 1000));
  cmd->add_option("--radius", o.radius, "Radius of the stability ball / cylinder, m (reference: 5)")
      ->capture_default_str()->check(CLI::PositiveNumber);
}

void registerFeatures(CLI::App& app) {
  auto* cmd = app.add_subcommand("features", "The 10 hand-crafted features (f0..f9) of both epochs, as extra dimensions");
  struct Opts {
    std::string e1, e2, out, format = "las";
    FeatureOptions features;
    PairPreparationOptions prep;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("epoch1", o->e1, "First epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->e2, "Second epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "Output folder: <name>_features.<format> per epoch")->required();
  cmd->add_option("--format", o->format, "Output format")->check(CLI::IsMember({"las", "ply", "txt"}))->capture_default_str();
  addFeatureOptions(cmd, o->features);
  addPairPreparationOptions(cmd, o->prep);
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("features");
      PreparedPair prepared = loadPreparedPair(o->e1, o->e2, resolvePairPreparation(o->prep), bar);
      EpochPair& pair = prepared.pair;
      for (PointCloud* c : {&pair.epoch1(), &pair.epoch2()})
        for (int f = 0; f < kHandCraftedFeatures; ++f) c->removeAttribute(featureName(f));  // recompute
      ensureFeatureChannels(pair, o->features, bar);
      const nlohmann::json record = makeRunRecord("features", 0, {{"knn", o->features.knn}, {"radius_m", o->features.radius},
                                                                  {"preparation", prepared.record}});
      const std::string* inputs[2] = {&o->e1, &o->e2};
      PointCloud* epochs[2] = {&pair.epoch1(), &pair.epoch2()};
      for (int e = 0; e < 2; ++e) {
        const std::string stem = std::filesystem::path(*inputs[e]).stem().string();
        const std::string path = outputPath(o->out, stem + "_features." + o->format);
        attachRunRecord(*epochs[e], record);
        writeCloud(*epochs[e], path, {}, bar);
        logInfo("wrote " + path);
      }
    });
  });
}

}  // namespace dc3dcd::cli
