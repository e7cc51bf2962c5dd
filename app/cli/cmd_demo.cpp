// dc3dcd demo: the README's main job on the embedded default data.
#include <cstdio>

#include "cli_support.h"
#include "io/cloud_io.h"
#include "workflow/simulate_job.h"

namespace dc3dcd::cli {

void registerDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "The main job on the embedded default data: simulate a labelled pair, inspect it, write LAS and PLY");
  struct Opts {
    CitySimOptions sim;
    std::string out = "demo";
  };
  auto o = std::make_shared<Opts>();
  addSimulationOptions(cmd, o->sim);
  cmd->add_option("-o,--out", o->out, "Output folder")->capture_default_str();
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      validateCitySimOptions(o->sim);
      ProgressBar bar("demo");
      const SimulatedPair pair = simulateCityPair(o->sim, bar);
      const SimulatedFiles files = writeSimulatedPair(pair, o->sim, o->out, bar);
      std::printf("%s\n", pair.description.c_str());
      for (const std::string* f : {&files.epoch1Las, &files.epoch2Las})
        std::printf("\n%s", toText(inspectCloud(*f)).c_str());
      std::printf("\nwrote %s, %s (LAS) and %s, %s (Urb3DCD PLY), truth %s\n", files.epoch1Las.c_str(),
                  files.epoch2Las.c_str(), files.epoch1Ply.c_str(), files.epoch2Ply.c_str(),
                  files.truthTxt.c_str());
    });
  });
}

}  // namespace dc3dcd::cli
