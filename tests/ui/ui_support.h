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

// The cpu preset shrunk to seconds (2 levels, narrow layers, 3 epochs of 3 steps) as a preset file:
// DC3DCD training in the studio's tests (the same shape as tests/cli/cli_runner.h's tiny preset).
QString tinyPresetFile();

// Rendering tests in F3D's style: the share of pixels whose colour differs by more than 24 (of 255)
// in any channel (1 when the sizes differ or a file cannot be read), and the comparison of `png`
// with tests/ui/baselines/<name>.png under 2 %: "" when it passes, else why; a failing (or
// baseline-less) image is kept as <build>/Testing/Temporary/<name>.png to inspect and commit.
double differingPixels(const QString& a, const QString& b);
QString compareWithBaseline(const QString& png, const QString& name);

// How the window's next job ended: Done (jobFinished ok), Failed (jobFinished not ok: an error or
// a cancel; the message says which) or TimedOut (no jobFinished at all: a hang is never taken for a
// cancel).
enum class JobEnd { Done, Failed, TimedOut };
JobEnd waitJobEnd(ui::StudioWindow& w, int timeoutMs = 120000, QString* message = nullptr);
// waitJobEnd() == Done (a failure's message and a timeout are printed as warnings).
bool waitJob(ui::StudioWindow& w, int timeoutMs = 120000);
// waitJobEnd() == Failed: the job ended, and not well (a timeout is false).
bool waitJobFailed(ui::StudioWindow& w, int timeoutMs = 120000);

}  // namespace dc3dcd::uitest
