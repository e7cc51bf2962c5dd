#include "workflow/simulate_job.h"

#include "io/cloud_io.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

namespace dc3dcd {

nlohmann::json toJson(const CitySimOptions& o) {
  nlohmann::json j = {{"seed", o.seed},
                      {"min_change_instances", o.minChangeInstances},
                      {"edge_changes", o.edgeChanges},
                      {"ground_elevation_m", o.groundElevation},
                      {"origin", {o.origin.x(), o.origin.y(), o.origin.z()}}};
  for (const CitySimParameter& p : citySimParameters()) j[p.jsonKey] = o.*p.field;  // NaN: null
  if (o.varied) j["vary_seed"] = o.varySeed;
  return j;
}

namespace {

// The Urb3DCD-V2 file layout: only x y z label_ch, element `params`.
PointCloud urb3dcdStyle(const PointCloud& cloud) {
  PointCloud out = cloud;
  std::vector<std::string> drop;
  for (const auto& a : out.attributes())
    if (a.name() != attr::ChangeLabel) drop.push_back(a.name());
  for (const auto& n : drop) out.removeAttribute(n);
  return out;
}

}  // namespace

SimulatedFiles writeSimulatedPair(const SimulatedPair& pair, const std::string& dir, Progress& progress) {
  const CitySimOptions& options = pair.options;
  const nlohmann::json record = makeRunRecord("simulate", options.seed, toJson(options));
  SimulatedFiles files{outputPath(dir, "epoch1.las"),      outputPath(dir, "epoch2.las"),
                       outputPath(dir, "pointCloud0.ply"), outputPath(dir, "pointCloud1.ply"),
                       outputPath(dir, "truth_epoch2.txt"), outputPath(dir, "simulation.json")};
  const PointCloud* epochs[2] = {&pair.epoch1, &pair.epoch2};
  const std::string* las[2] = {&files.epoch1Las, &files.epoch2Las};
  const std::string* ply[2] = {&files.epoch1Ply, &files.epoch2Ply};
  for (int e = 0; e < 2; ++e) {
    SubProgress step(progress, 0.45 * e, 0.45 * (e + 1));
    PointCloud withRecord = *epochs[e];
    attachRunRecord(withRecord, record);
    writeCloud(withRecord, *las[e], {}, step);
    WriteOptions plyOptions;
    plyOptions.plyElement = "params";
    writeCloud(urb3dcdStyle(*epochs[e]), *ply[e], plyOptions, step);
  }
  writePerPointValues(files.truthTxt, integerValues(pair.epoch2, attr::ChangeLabel));
  nlohmann::json summary = record;
  summary["description"] = pair.description;
  summary["points"] = {pair.epoch1.size(), pair.epoch2.size()};
  writeJsonFile(files.recordJson, summary);
  progress.report(1.0, "written");
  return files;
}

}  // namespace dc3dcd
