// dc3dcd simulate: the embedded default data, a synthetic labelled bi-temporal city.
#include <cstdio>

#include "cli_support.h"
#include "common/log.h"
#include "workflow/simulate_job.h"

namespace dc3dcd::cli {

void addSimulationOptions(CLI::App* cmd, SimulationOptions& o) {
  cmd->add_option("--seed", o.sim.seed, "Random seed: lays out the city (same seed, same pair)")->capture_default_str();
  o.vary = cmd->add_option("--vary", o.varySeed,
                           "Draw every survey and city parameter from broad ranges with this seed (options given "
                           "explicitly win; the description lists what was drawn)");
  for (const CitySimParameter& p : citySimParameters()) {
    CLI::Option* option = cmd->add_option(std::string("--") + p.name, o.sim.*p.field, p.help);
    if (p.nanWord) {
      const std::string word = p.nanWord;
      option->transform([word](std::string v) { return v == word ? std::string("nan") : v; }, "", "");
    } else {
      option->capture_default_str();
    }
    o.fields.emplace_back(option, p.field);
  }
  o.edgeChanges = cmd->add_flag("--edge-changes,!--no-edge-changes", o.sim.edgeChanges,
                                "Changes also from objects at the tile's edge when those inside are too few (on "
                                "with --vary)");
}

CitySimOptions SimulationOptions::resolve() const {
  if (vary->count() == 0) return sim;
  CitySimOptions drawn = variedCitySimOptions(varySeed, sim);
  for (const auto& [option, field] : fields)
    if (option->count() > 0) drawn.*field = sim.*field;
  if (edgeChanges->count() > 0) drawn.edgeChanges = sim.edgeChanges;
  return drawn;
}

void registerSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a labelled epoch pair of a synthetic city (LAS + Urb3DCD-style PLY)");
  struct Opts {
    SimulationOptions sim;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  addSimulationOptions(cmd, o->sim);
  cmd->add_option("-o,--out", o->out, "Output folder")->required();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      const CitySimOptions sim = o->sim.resolve();
      validateCitySimOptions(sim);
      ProgressBar bar("simulate");
      const SimulatedPair pair = simulateCityPair(sim, bar);
      const SimulatedFiles files = writeSimulatedPair(pair, o->out, bar);
      logInfo(pair.description);
      logInfo("wrote " + files.epoch1Las + ", " + files.epoch2Las + ", " + files.epoch1Ply + ", " +
              files.epoch2Ply + ", " + files.truthTxt + ", " + files.recordJson);
    });
  });
}

}  // namespace dc3dcd::cli
