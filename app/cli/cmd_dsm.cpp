// dc3dcd dsm E1 E2 -o DIR: the DSMs of both epochs on one grid (highest point per cell, gaps
// filled), as GeoTIFFs (GDAL) and grey PNG previews (workflow/dsm_job.h).
#include <cstdio>

#include "cli_support.h"
#include "common/log.h"
#include "workflow/dsm_job.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::cli {

void registerDsm(CLI::App& app) {
  auto* cmd = app.add_subcommand("dsm", "DSM rasters of both epochs on one grid (highest point per cell, gaps filled): "
                                        "GeoTIFF (GDAL) and PNG previews");
  struct Opts {
    std::string e1, e2, out;
    double resolution = 0.5;
    bool json = false;
    PairPreparationOptions prep;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("epoch1", o->e1, "First epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("epoch2", o->e2, "Second epoch")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", o->out, "Output folder: dsm_epoch1.tif, dsm_epoch2.tif, their .png previews, dsm.json")
      ->required();
  cmd->add_option("--resolution", o->resolution, "Cell size, m (the paper: 0.5)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag("--json", o->json, "Print dsm.json on stdout");
  addPairPreparationOptions(cmd, o->prep);
  cmd->callback([o] {
    exitCode() = runGuarded([&] {
      ProgressBar bar("dsm");
      PreparedPair prepared = loadPreparedPair(o->e1, o->e2, resolvePairPreparation(o->prep), bar);
      const DsmPair dsm = buildDsmPair(prepared.pair, o->resolution);
      const DsmOutputs r = writeDsmOutputs(dsm, pairCrs(prepared.pair), o->out);
      for (const std::string& w : r.warnings) logWarning(w);
      if (!r.geoTiffMissing.empty()) logWarning("no GeoTIFF written: " + r.geoTiffMissing);
      if (o->json) {
        std::printf("%s\n", r.summary.dump().c_str());
        return;
      }
      std::printf("DSM %d x %d cells at %.3g m; measured cells: epoch 1 %zu, epoch 2 %zu (the rest filled)\n",
                  dsm.grid.cols, dsm.grid.rows, dsm.grid.resolution, dsm.epoch1.measuredCells, dsm.epoch2.measuredCells);
      for (const std::string& f : r.written) std::printf("wrote %s\n", f.c_str());
    });
  });
}

}  // namespace dc3dcd::cli
