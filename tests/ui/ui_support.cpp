#include "ui_support.h"

#include <memory>

#include "io/cloud_io.h"
#include "sim/city_simulator.h"
#include "workflow/baseline_job.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::uitest {

SimPair makeSimPair(double size, int k) {
  static std::unique_ptr<QTemporaryDir> tmp;
  if (!tmp) tmp = std::make_unique<QTemporaryDir>();
  SimPair p;
  p.dir = tmp->path() + QString("/sim%1k%2").arg(int(size)).arg(k);
  QDir().mkpath(p.dir);
  p.epoch1 = p.dir + "/epoch1.las";
  p.epoch2 = p.dir + "/epoch2.las";
  p.clusters = p.dir + "/km.txt";
  p.k = k;
  CitySimOptions o;
  o.size = size;
  o.seed = 7;
  SimulatedPair sim = simulateCityPair(o);
  writeCloud(sim.epoch1, p.epoch1.toStdString());
  writeCloud(sim.epoch2, p.epoch2.toStdString());
  EpochPair pair = loadEpochPair(p.epoch1.toStdString(), p.epoch2.toStdString());
  BaselineOptions b;
  b.k = k;
  b.seed = 1;
  const BaselineResult r = runKMeansBaseline(pair, b);
  writePerPointValues(p.clusters.toStdString(), r.clusterOfPoint);
  p.points2 = r.clusterOfPoint.size();
  return p;
}

bool waitJob(ui::StudioWindow& w, int timeoutMs) {
  QSignalSpy spy(&w, &ui::StudioWindow::jobFinished);
  if (!spy.wait(timeoutMs)) return false;
  return spy.at(0).at(0).toBool();
}

}  // namespace dc3dcd::uitest
