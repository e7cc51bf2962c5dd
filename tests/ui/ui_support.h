// Shared by the studio's QtTest executables (label ui, run under xvfb-run): a small simulated
// pair with k-means clusters written once per test process, and waiting for a window's job.
#pragma once

#include <QDir>
#include <QElapsedTimer>
#include <QSignalSpy>
#include <QString>
#include <QTemporaryDir>
#include <QTest>
#include <string>

#include "studio/studio_window.h"

namespace dc3dcd::uitest {

struct SimPair {
  QString dir, epoch1, epoch2, clusters;  // clusters: km.txt, K clusters of epoch 2
  int k = 0;
  std::size_t points2 = 0;
};

// Simulates a `size` m tile (seed fixed), writes epoch1.las / epoch2.las and K k-means clusters
// (one id per line) into a fresh temporary folder owned by the process.
SimPair makeSimPair(double size = 60, int k = 12);

// Waits for the window's next jobFinished(); returns its ok flag (false on timeout too).
bool waitJob(ui::StudioWindow& w, int timeoutMs = 120000);

}  // namespace dc3dcd::uitest
