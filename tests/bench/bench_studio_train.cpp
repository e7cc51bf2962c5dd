// The studio's event loop while DC3DCD trains (label bench; run under xvfb-run, llvmpipe): the
// tiny preset (tests/ui/ui_support.cpp, as ui_train) on a simulated 60 m pair, trained from the
// studio window (StudioWindow::train, as Ctrl+T does). A 10 ms QTimer heartbeat runs from the
// moment training is asked for until the worker's result reaches the GUI thread; the gaps between
// beats are the event loop's stalls. Every GUI-thread event slower than 10 ms is timed too
// (QApplication::notify), so a stall names its cause on stderr (receiver class, event type).
// One JSON line:
// {"bench":"studio_train","worst_stall_ms":...,"p99_stall_ms":...,"heartbeats":...,"epochs":...}
// plus "open_panel_ms": train() itself, which opens the Training panel (the views shrink and
// redraw, the charts' first paint) before the worker starts: a one-off reply to the user's
// click, reported apart from the stalls while training.
// Target: worst_stall_ms <= 50 (issue 11: "the event loop never stalls more than 50 ms while
// training"). Other processes on the machine delay the GUI thread as much as the worker does: the
// line carries the 1-minute load average ("load1") to say how contended the figure is.
// DC3DCD_BENCH_TRAIN_EPOCHS (default 4) sets the number of epochs.
#if __has_include("studio/studio_window.h")
#include <QApplication>
#include <QElapsedTimer>
#include <QFile>
#include <QMetaEnum>
#include <QSurfaceFormat>
#include <QTimer>
#include <QVTKOpenGLNativeWidget.h>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <map>
#include <string>
#include <vector>
#include <vtkGenericOpenGLRenderWindow.h>

#include "compute/compute_threads.h"
#include "jobs/train_job.h"
#include "studio/studio_window.h"
#include "ui_support.h"
#include "views/training_curves.h"

using namespace dc3dcd;

namespace {

// The calling thread's CPU time: what the GUI thread itself spent, whatever else the machine runs.
double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) / 1e6;
}

// Times every outermost event the GUI thread handles while `recording`: the slowest per
// (receiver class, event type).
class TimedApplication : public QApplication {
 public:
  using QApplication::QApplication;
  bool recording = false;
  QElapsedTimer clock;  // started with the measurement
  struct Slow {
    double worstMs = 0, worstAtMs = 0, worstCpuMs = 0;  // wall, its start, the GUI thread's CPU time
    int count = 0;  // events over 10 ms
  };
  std::map<std::string, Slow> slow;  // by "Class/EventType"

  bool notify(QObject* receiver, QEvent* event) override {
    if (!recording) return QApplication::notify(receiver, event);
    QElapsedTimer t;
    t.start();
    const double cpu0 = threadCpuMs();
    ++depth_;
    const int type = int(event->type());
    std::string who = receiver->metaObject()->className();
    if (receiver->parent()) who += std::string(" in ") + receiver->parent()->metaObject()->className();
    const bool handled = QApplication::notify(receiver, event);
    --depth_;
    const double ms = t.nsecsElapsed() / 1e6, cpuMs = threadCpuMs() - cpu0;
    if (ms > 10.0 && recording) {
      const char* name = QMetaEnum::fromType<QEvent::Type>().valueToKey(type);
      // Events sent while another is handled (a paint inside an update request) are listed apart.
      Slow& entry = slow[(depth_ > 0 ? "  (nested) " : "") + who + "/" + (name ? name : std::to_string(type))];
      if (ms > entry.worstMs) {
        entry.worstMs = ms;
        entry.worstAtMs = clock.nsecsElapsed() / 1e6 - ms;
        entry.worstCpuMs = cpuMs;
      }
      ++entry.count;
    }
    return handled;
  }

 private:
  int depth_ = 0;
};

double loadAverage() {
  QFile f("/proc/loadavg");
  if (!f.open(QIODevice::ReadOnly)) return -1;
  return f.readAll().split(' ').value(0).toDouble();
}

}  // namespace

int main(int argc, char** argv) {
  setComputeThreads(0);  // as the studio's main()
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  TimedApplication app(argc, argv);
  const QByteArray epochsEnv = qgetenv("DC3DCD_BENCH_TRAIN_EPOCHS");
  const int epochs = epochsEnv.isEmpty() ? 4 : std::max(1, epochsEnv.toInt());
  const uitest::SimPair sim = uitest::makeSimPair(60, 12);
  QTemporaryDir runs;

  ui::StudioWindow w;
  w.setDialogsEnabled(false);
  w.resize(1200, 800);
  w.show();
  if (!QTest::qWaitForWindowExposed(&w)) std::fprintf(stderr, "the window was not exposed\n");
  w.open(sim.epoch1, sim.epoch2);
  if (!uitest::waitJob(w)) {
    std::fprintf(stderr, "opening the simulated pair failed: %s\n", qPrintable(w.lastError()));
    return 1;
  }
  QTest::qWait(300);  // the first frames of both views, before the measurement

  ui::TrainRequest r;
  r.preset = uitest::tinyPresetFile().toStdString();
  r.backbone = "efskpconv";
  r.clusters = 12;
  r.epochs = epochs;
  r.inputFeatures = 0;
  r.seed = 5;
  r.outDir = (runs.path() + "/run").toStdString();

  QElapsedTimer clock;
  std::vector<std::pair<double, double>> gaps;  // (ms, its start in ms after train())
  qint64 last = 0;
  bool running = false;
  int epochSignals = 0;
  QTimer heart;
  heart.setTimerType(Qt::PreciseTimer);
  heart.setInterval(10);
  QObject::connect(&heart, &QTimer::timeout, [&] {
    const qint64 now = clock.nsecsElapsed();
    if (running) gaps.push_back({(now - last) / 1e6, last / 1e6});
    last = now;
  });
  QObject::connect(&w, &ui::StudioWindow::jobResultArrived, [&] {
    if (running) gaps.push_back({(clock.nsecsElapsed() - last) / 1e6, last / 1e6});
    running = false;
    app.recording = false;
  });
  QObject::connect(&w, &ui::StudioWindow::trainingEpoch, [&](int) { ++epochSignals; });

  const double load1 = loadAverage();
  clock.start();
  app.clock.start();
  heart.start();
  app.recording = true;
  running = true;
  w.train(r);  // returns at once: the panel opens and the worker starts
  const double askMs = clock.nsecsElapsed() / 1e6;
  last = clock.nsecsElapsed();
  const bool ok = uitest::waitJob(w, 600000);
  heart.stop();
  if (!ok) {
    std::fprintf(stderr, "training failed: %s\n", qPrintable(w.lastError()));
    return 1;
  }

  std::sort(gaps.begin(), gaps.end());
  const double worst = gaps.empty() ? 0 : gaps.back().first;
  const double p99 = gaps.empty() ? 0 : gaps[std::min(gaps.size() - 1, std::size_t(0.99 * double(gaps.size())))].first;
  std::fprintf(stderr, "train() returned in %.1f ms; %zu heartbeats over %.1f s of training\n", askMs, gaps.size(),
               clock.elapsed() / 1000.0);
  std::fprintf(stderr, "longest stalls (ms, at ms after train()):");
  for (std::size_t i = gaps.size(); i-- > 0 && i + 5 >= gaps.size();)
    std::fprintf(stderr, " %.0f@%.0f", gaps[i].first, gaps[i].second);
  std::fprintf(stderr, "\n");
  std::fprintf(stderr, "GUI-thread events slower than 10 ms while training (worst ms, its GUI-thread CPU ms @ its start, count):\n");
  for (const auto& [what, e] : app.slow)
    std::fprintf(stderr, "  %-56s %7.1f %7.1f @%6.0f %5d\n", what.c_str(), e.worstMs, e.worstCpuMs, e.worstAtMs, e.count);
  std::printf("{\"bench\":\"studio_train\",\"worst_stall_ms\":%.1f,\"p99_stall_ms\":%.1f,\"heartbeats\":%zu,"
              "\"epochs\":%d,\"open_panel_ms\":%.1f,\"load1\":%.2f,\"target_ms\":50}\n",
              worst, p99, gaps.size(), w.curves()->epochs(), askMs, load1);
  return epochSignals == epochs ? 0 : 1;
}
#else
#include <cstdio>
int main() {
  std::puts("{\"bench\":\"studio_train\",\"skipped\":\"built without the studio (DC3DCD_BUILD_UI=OFF)\"}");
  return 0;
}
#endif
