// dc3dcd simulate: the embedded default data, a synthetic labelled bi-temporal city.
#include <cstdio>

#include "cli_support.h"
#include "common/log.h"
#include "workflow/simulate_job.h"

namespace dc3dcd::cli {

void addSimulationOptions(CLI::App* cmd, CitySimOptions& o) {
  cmd->add_option("--seed", o.seed, "Random seed (same seed, same pair)")->capture_default_str();
  cmd->add_option("--size", o.size, "Side of the square tile, metres (20..4000)")->capture_default_str();
  cmd->add_option("--density1", o.density1, "Epoch-1 pulses per m² on open ground")->capture_default_str();
  cmd->add_option("--density2", o.density2, "Epoch-2 pulses per m² on open ground")->capture_default_str();
  cmd->add_option("--noise1", o.noise1, "Epoch-1 range noise, metres (1 sigma)")->capture_default_str();
  cmd->add_option("--noise2", o.noise2, "Epoch-2 range noise, metres (1 sigma)")->capture_default_str();
  cmd->add_option("--building-change-rate", o.buildingChangeRate, "Fraction of buildings demolished (as many new)")
      ->capture_default_str();
  cmd->add_option("--vegetation-change-rate", o.vegetationChangeRate, "Fraction of trees removed / grown / new")
      ->capture_default_str();
  cmd->add_option("--mobile-object-rate", o.mobileObjectRate, "Fraction of parked cars that change")
      ->capture_default_str();
}

void registerSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a labelled epoch pair of a synthetic city (LAS + Urb3DCD-style PLY)");
  struct Opts {
    CitySimOptions sim;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  addSimulationOptions(cmd, o->sim);
  cmd->add_option("-o,--out", o->out, "Output folder")->required();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      validateCitySimOptions(o->sim);
      ProgressBar bar("simulate");
      const SimulatedPair pair = simulateCityPair(o->sim, bar);
      const SimulatedFiles files = writeSimulatedPair(pair, o->sim, o->out, bar);
      logInfo(pair.description);
      logInfo("wrote " + files.epoch1Las + ", " + files.epoch2Las + ", " + files.epoch1Ply + ", " +
              files.epoch2Ply + ", " + files.truthTxt);
    });
  });
}

}  // namespace dc3dcd::cli
