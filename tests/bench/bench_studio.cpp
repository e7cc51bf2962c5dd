// The studio at 10 M points (label bench; run under xvfb-run, llvmpipe): a simulated city pair of
// about 10 M epoch-2 points (DC3DCD_BENCH_STUDIO_SIZE metres, default 1300) with ~400 clusters
// (change label x 100 m cell: no k-means, the display is what is measured), opened in the studio
// window. Prints the load time (read both LAS, height change, cluster statistics, views: to the
// first frame, which draws the previews, and to the full clouds drawn after it), key ->
// next cluster drawn, frames per second while the shared camera orbits (both views per frame, the
// previews a mouse drag draws) and at full density, and resident memory per point of both epochs,
// then one JSON line:
// {"bench":"studio","points":...,"fps":...,"switch_ms":...,"load_s":...,"bytes_per_point":...}
// Targets: fps >= 20, switch <= 200 ms, load <= 10 s (uncontended).
#if __has_include("studio/studio_window.h")
#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QSignalSpy>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <QVTKOpenGLNativeWidget.h>
#include <algorithm>
#include <cstdio>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkDataSet.h>
#include <vtkMapper.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>

#include "cloud/attribute.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "sim/city_simulator.h"
#include "studio/studio_window.h"
#include "views/cloud_view.h"
#include "workflow/epoch_files.h"

using namespace dc3dcd;

namespace {

double rssMb() {
  QFile f("/proc/self/status");
  if (!f.open(QIODevice::ReadOnly)) return 0.0;
  for (const QByteArray& line : f.readAll().split('\n'))
    if (line.startsWith("VmRSS:")) return line.mid(6).trimmed().split(' ').at(0).toDouble() / 1024.0;
  return 0.0;
}

bool waitJob(ui::StudioWindow& w, int ms) {
  QSignalSpy spy(&w, &ui::StudioWindow::jobFinished);
  return spy.wait(ms) && spy.at(0).at(0).toBool();
}

// Frames per second of `frames` orbit steps, both views drawn per frame.
double orbitFps(ui::StudioWindow& w, int frames) {
  vtkCamera* cam = w.view1()->renderer()->GetActiveCamera();
  QElapsedTimer t;
  t.start();
  for (int i = 0; i < frames; ++i) {
    cam->Azimuth(3);
    w.view1()->renderNow();
    w.view2()->renderNow();
  }
  return frames / std::max(1e-3, t.elapsed() / 1000.0);
}

// Where a frame goes, on one view (epoch 2): its points hidden (background, overlay, eye-dome
// lighting passes, the widget's framebuffer), the preview, the full set.
void frameBreakdown(ui::StudioWindow& w) {
  ui::CloudView* v = w.view2();
  render::PointScene* s = v->scene();
  auto msPerFrame = [&](int n) {
    QElapsedTimer c;
    c.start();
    for (int i = 0; i < n; ++i) {
      w.view1()->renderer()->GetActiveCamera()->Azimuth(3);
      v->renderNow();
    }
    return double(c.nsecsElapsed()) / 1e6 / n;
  };
  const bool wasPreview = s->preview();
  s->setPreview(false);
  s->actor()->VisibilityOff();
  const double empty = msPerFrame(10);
  s->setPreview(true);
  const double preview = msPerFrame(10);
  s->setPreview(false);
  const double full = msPerFrame(3);
  s->setPreview(wasPreview);
  const std::size_t previewPoints =
      s->previewActor() ? std::size_t(s->previewActor()->GetMapper()->GetInput()->GetNumberOfPoints()) : 0;
  std::fprintf(stderr,
               "one view %dx%d, %d multisamples, eye-dome lighting %s: %.1f ms without points, %.1f ms preview (%zu "
               "points), %.1f ms full (%zu points)\n",
               v->window()->GetSize()[0], v->window()->GetSize()[1], v->window()->GetMultiSamples(),
               v->eyeDomeLighting() ? "on" : "off", empty, preview, previewPoints, full, s->displayedCount());
}

}  // namespace

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  setLogLevel(LogLevel::Debug);  // the load's steps, timed
  const QByteArray sizeEnv = qgetenv("DC3DCD_BENCH_STUDIO_SIZE");
  QTemporaryDir tmp;
  const QString e1 = tmp.path() + "/epoch1.las", e2 = tmp.path() + "/epoch2.las", cl = tmp.path() + "/clusters.txt";
  QElapsedTimer t;
  t.start();
  {
    CitySimOptions o;
    o.size = sizeEnv.isEmpty() ? 1300.0 : sizeEnv.toDouble();
    o.seed = 11;
    SimulatedPair sim = simulateCityPair(o);
    const std::vector<std::int32_t> label = integerValues(sim.epoch2, attr::ChangeLabel);
    std::vector<std::int32_t> cluster(label.size());
    const float* p = sim.epoch2.positions();
    for (std::size_t i = 0; i < label.size(); ++i) {
      const int cell = int(p[3 * i] / 100.0f) * 17 + int(p[3 * i + 1] / 100.0f);
      cluster[i] = label[i] * 64 + cell % 64;
    }
    writeCloud(sim.epoch1, e1.toStdString());
    writeCloud(sim.epoch2, e2.toStdString());
    writePerPointValues(cl.toStdString(), cluster);
  }
  std::fprintf(stderr, "simulated and written in %.1f s\n", t.elapsed() / 1000.0);

  ui::StudioWindow w;
  w.setDialogsEnabled(false);
  w.resize(1500, 900);
  w.show();
  w.activateWindow();
  QApplication::setActiveWindow(&w);
  if (!QTest::qWaitForWindowActive(&w)) std::fprintf(stderr, "the window did not become active (keys may not reach it)\n");
  QTest::qWait(200);
  const double rss0 = rssMb();
  t.restart();
  w.open(e1, e2, cl, tmp.path() + "/bench.session.json");
  if (!waitJob(w, 900000)) {
    std::fprintf(stderr, "open failed: %s\n", qPrintable(w.lastError()));
    return 1;
  }
  const double loadS = t.elapsed() / 1000.0;
  // The first frame is the previews; the full clouds' first frame (the VBO upload) follows.
  for (int i = 0; i < 6000 && w.view2()->scene() && w.view2()->scene()->preview(); ++i) QTest::qWait(5);
  const double stillS = t.elapsed() / 1000.0;
  const std::size_t points2 = w.pair()->pair->epoch2().size();
  const std::size_t both = w.pair()->pair->epoch1().size() + points2;
  const double bytesPerPoint = (rssMb() - rss0) * 1024 * 1024 / double(both);
  std::fprintf(stderr,
               "open: %.2f s to the first frame (GUI-thread part %.0f ms), %.2f s to the full clouds drawn; %zu + %zu "
               "points, %.0f bytes per point resident\n",
               loadS, w.lastApplyMs(), stillS, both - points2, points2, bytesPerPoint);

  // Key -> next cluster drawn (both views, the previews first; the full clouds follow when keys pause).
  std::vector<double> switches;
  for (int i = 0; i < 20; ++i) {
    QTest::keyClick(&w, Qt::Key_N);
    switches.push_back(w.lastRedrawMs());
  }
  std::sort(switches.begin(), switches.end());
  const double switchMs = switches[switches.size() / 2];
  std::fprintf(stderr, "key N -> next cluster drawn: median %.0f ms, worst %.0f ms (20 keys)\n", switchMs, switches.back());
  QTest::qWait(500);

  frameBreakdown(w);
  const double fullFps = orbitFps(w, 5);
  // What a mouse drag draws: the views switch to their previews while the camera moves.
  emit w.view1()->interactionStarted();
  const double fps = orbitFps(w, 30);
  emit w.view1()->interactionEnded();
  std::fprintf(stderr, "orbit: %.1f frames/s with the drag previews, %.2f frames/s at full density (both views per frame)\n",
               fps, fullFps);
  // The same without eye-dome lighting (L): its full-screen passes cost most on a software rasteriser.
  QTest::keyClick(&w, Qt::Key_L);
  frameBreakdown(w);
  emit w.view1()->interactionStarted();
  const double fpsNoEdl = orbitFps(w, 30);
  emit w.view1()->interactionEnded();
  std::vector<double> switchesNoEdl;
  for (int i = 0; i < 10; ++i) {
    QTest::keyClick(&w, Qt::Key_N);
    switchesNoEdl.push_back(w.lastRedrawMs());
  }
  std::sort(switchesNoEdl.begin(), switchesNoEdl.end());
  std::fprintf(stderr, "without eye-dome lighting: %.1f frames/s with the previews, key N median %.0f ms\n", fpsNoEdl,
               switchesNoEdl[switchesNoEdl.size() / 2]);
  std::printf("{\"bench\":\"studio\",\"points\":%zu,\"fps\":%.1f,\"switch_ms\":%.0f,\"load_s\":%.2f,\"bytes_per_point\":%.0f,"
              "\"still_frame_s\":%.2f,\"full_density_fps\":%.2f,\"fps_no_edl\":%.1f,\"switch_ms_no_edl\":%.0f,\"epoch1_points\":%zu}\n",
              points2, fps, switchMs, loadS, bytesPerPoint, stillS, fullFps, fpsNoEdl, switchesNoEdl[switchesNoEdl.size() / 2],
              both - points2);
  return 0;
}
#else
#include <cstdio>
int main() {
  std::puts("{\"bench\":\"studio\",\"skipped\":\"built without the studio (DC3DCD_BUILD_UI=OFF)\"}");
  return 0;
}
#endif
