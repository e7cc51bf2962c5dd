#include "ui_support.h"

#include <QFile>
#include <algorithm>
#include <cstdlib>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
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

QString tinyPresetFile() {
  static std::unique_ptr<QTemporaryDir> tmp;
  if (!tmp) tmp = std::make_unique<QTemporaryDir>();
  const QString path = tmp->path() + "/tiny.json";
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly)) return {};
  f.write(R"({"name": "tiny",
    "network": {"levels": 2, "encoderWidths": [8, 16], "simpleWidth": 8, "decoderWidths": [8], "headWidth": 16,
                "clusters": 12, "kernelPoints": 15, "maxNeighbours": [16, 16]},
    "data": {"cylinderRadius": 10, "batchSize": 2, "samplesPerEpoch": 6, "gridCentres": "column2d", "gridSpacing": 12},
    "training": {"epochs": 3, "kmeansInitBatches": 4, "kmeansChunkBatches": 4, "kmeansIterations": 5}})");
  return path;
}

double differingPixels(const QString& a, const QString& b) {
  vtkNew<vtkPNGReader> ra, rb;
  ra->SetFileName(a.toUtf8().constData());
  rb->SetFileName(b.toUtf8().constData());
  ra->Update();
  rb->Update();
  vtkImageData *ia = ra->GetOutput(), *ib = rb->GetOutput();
  int da[3], db[3];
  ia->GetDimensions(da);
  ib->GetDimensions(db);
  if (da[0] != db[0] || da[1] != db[1] || da[0] == 0 || ia->GetNumberOfScalarComponents() < 3 ||
      ib->GetNumberOfScalarComponents() < 3)
    return 1.0;
  const int ca = ia->GetNumberOfScalarComponents(), cb = ib->GetNumberOfScalarComponents();
  const auto* pa = static_cast<const unsigned char*>(ia->GetScalarPointer());
  const auto* pb = static_cast<const unsigned char*>(ib->GetScalarPointer());
  const long n = long(da[0]) * da[1];
  long bad = 0;
  for (long i = 0; i < n; ++i) {
    int d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(pa[i * ca + k]) - int(pb[i * cb + k])));
    bad += d > 24;
  }
  return double(bad) / double(n);
}

QString compareWithBaseline(const QString& png, const QString& name) {
  const QString baselines = QStringLiteral(DC3DCD_SOURCE_DIR "/tests/ui/baselines");
  const QString temporary = QStringLiteral(DC3DCD_BINARY_DIR "/Testing/Temporary");
  const QString baseline = baselines + "/" + name + ".png";
  QDir().mkpath(temporary);
  const QString kept = temporary + "/" + name + ".png";
  if (!QFile::exists(baseline)) {
    QFile::remove(kept);
    QFile::copy(png, kept);
    return "no baseline " + baseline + ": inspect " + kept + " and commit it";
  }
  const double diff = differingPixels(png, baseline);
  qInfo("%s: %.3f %% of pixels differ from the baseline", qPrintable(name), 100 * diff);
  if (diff <= 0.02) return {};
  QFile::remove(kept);
  QFile::copy(png, kept);
  return QString("%1 differs from its baseline on %2 % of pixels (> 2 %): see %3").arg(name).arg(100 * diff, 0, 'f', 2).arg(kept);
}

JobEnd waitJobEnd(ui::StudioWindow& w, int timeoutMs, QString* message) {
  QSignalSpy spy(&w, &ui::StudioWindow::jobFinished);
  if (!spy.wait(timeoutMs)) {
    qWarning("no job ended within %d ms", timeoutMs);
    return JobEnd::TimedOut;
  }
  if (message) *message = spy.at(0).at(1).toString();
  return spy.at(0).at(0).toBool() ? JobEnd::Done : JobEnd::Failed;
}

bool waitJob(ui::StudioWindow& w, int timeoutMs) {
  QString message;
  const JobEnd end = waitJobEnd(w, timeoutMs, &message);
  if (end == JobEnd::Failed) qWarning("job ended without success: %s", qPrintable(message));
  return end == JobEnd::Done;
}

bool waitJobFailed(ui::StudioWindow& w, int timeoutMs) { return waitJobEnd(w, timeoutMs) == JobEnd::Failed; }

}  // namespace dc3dcd::uitest
