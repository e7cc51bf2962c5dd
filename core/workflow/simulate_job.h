// `dc3dcd simulate` / the demo's first step: simulate a labelled epoch pair and write it as LAS
// (all attributes, run record attached) and as Urb3DCD-V2-style PLY (element `params`, fields
// x y z label_ch: pointCloud0.ply, pointCloud1.ply), plus the epoch-2 truth as a text column.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "sim/city_simulator.h"

namespace dc3dcd {

struct SimulatedFiles {
  std::string epoch1Las, epoch2Las, epoch1Ply, epoch2Ply, truthTxt, recordJson;
};

// Every option (the headings as drawn, the size as chosen: pair.options), NaN as null.
nlohmann::json toJson(const CitySimOptions& options);

// The record (LAS VLR and simulation.json: the options, the description, the point counts) holds
// pair.options: simulating them again gives the same files.
SimulatedFiles writeSimulatedPair(const SimulatedPair& pair, const std::string& dir,
                                  Progress& progress = noProgress());

}  // namespace dc3dcd
