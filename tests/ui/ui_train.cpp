// DC3DCD training from the studio (QtTest, under xvfb-run): a tiny preset on a small simulated
// pair, cancelled after its first epoch, resumed from the checkpoint, the curves showing one point
// per epoch (the values of the run's own log file), the predicted clusters opened for review, and
// the event loop's longest stall while the worker trains; progress from a worker reaches the GUI
// coalesced (at most 20 deliveries a second, the last report always delivered). Then Refine from
// my names (Ctrl+R) on the trained clusters: cancelled, then run twice, each time a second session
// (numbered files, the first session untouched) that draws refine's map exactly.
#include <QApplication>
#include <QFile>
#include <QSurfaceFormat>
#include <QTimer>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <fstream>
#include <atomic>
#include <thread>

#include <vtkChartXY.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPlot.h>
#include <vtkTable.h>

#include "jobs/qt_progress.h"
#include "jobs/train_job.h"
#include "studio/train_dialog.h"
#include <QComboBox>
#include <set>
#include "review/change_mapping.h"
#include "io/cloud_io.h"
#include "workflow/epoch_files.h"
#include "render/point_scene.h"
#include "ui_support.h"
#include "views/training_curves.h"

using namespace dc3dcd;
using dc3dcd::ui::StudioWindow;
using dc3dcd::ui::TrainingCurves;

class TrainTest : public QObject {
  Q_OBJECT
  uitest::SimPair sim_;
  QTemporaryDir runs_;

  ui::TrainRequest tinyRequest(const QString& dir) const {
    ui::TrainRequest r;
    r.preset = uitest::tinyPresetFile().toStdString();
    r.backbone = "efskpconv";
    r.clusters = 12;
    r.epochs = 3;
    r.inputFeatures = 0;
    r.seed = 5;
    r.outDir = dir.toStdString();
    return r;
  }

  // A window (dialogs off) with the simulated pair open, or null when it did not open.
  std::unique_ptr<StudioWindow> windowOnThePair() const {
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->resize(1200, 800);
    w->show();
    w->open(sim_.epoch1, sim_.epoch2);
    if (!uitest::waitJob(*w)) return nullptr;
    return w;
  }

  static std::vector<nlohmann::json> readLog(const std::string& path) {
    std::vector<nlohmann::json> out;
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);)
      if (!line.empty()) out.push_back(nlohmann::json::parse(line));
    return out;
  }

 private slots:
  void initTestCase() { sim_ = uitest::makeSimPair(60, 12); }

  void trainCancelResumeAndReview() {
    auto w = windowOnThePair();
    QVERIFY(w);
    QVERIFY(!w->session());
    const QString dir = runs_.path() + "/run";
    ui::TrainRequest request = tinyRequest(dir);

    // Heartbeat: the longest gap between two 10 ms ticks while the worker trains (until its result
    // reaches the GUI thread); installing the result is measured apart (lastApplyMs).
    QElapsedTimer clock;
    qint64 last = 0, worst = 0;
    int ticksWhileRunning = 0;
    bool running = false;
    QTimer heart;
    heart.setInterval(10);
    QObject::connect(&heart, &QTimer::timeout, [&] {
      const qint64 now = clock.elapsed();
      if (running) {
        worst = std::max(worst, now - last);
        ++ticksWhileRunning;
      }
      last = now;
    });
    QObject::connect(w.get(), &StudioWindow::jobResultArrived, [&] {
      if (running) worst = std::max(worst, clock.elapsed() - last);
      running = false;
    });
    std::vector<int> epochSignals;
    QString phaseSeen;
    QObject::connect(w.get(), &StudioWindow::trainingEpoch, [&](int epochs) {
      epochSignals.push_back(epochs);
      phaseSeen = w->jobText();
      if (epochs == 1) w->cancelJob();  // first run: stop after its first epoch
    });

    // 1. Train, cancelled after epoch 1: the checkpoint stays, no session yet.
    clock.start();
    heart.start();
    running = true;
    w->train(request);
    // Opening the Training panel (its OpenGL widget, once) is GUI work before the job: apart.
    const qint64 panelMs = clock.elapsed();
    last = panelMs;
    QVERIFY(w->busy());
    QVERIFY(uitest::waitJobFailed(*w, 300000));
    const qint64 firstMs = clock.elapsed();
    QVERIFY2(w->lastError().isEmpty(), qPrintable(w->lastError()));
    QVERIFY(!w->session());
    QVERIFY(ui::hasTrainCheckpoint(request.outDir));
    QVERIFY(!epochSignals.empty());
    QCOMPARE(epochSignals.front(), 1);
    QVERIFY(!phaseSeen.isEmpty());
    const int done = w->curves()->epochs();
    QVERIFY2(done >= 1 && done < 3, qPrintable(QString("%1 epochs before the cancel took").arg(done)));

    // 2. Resume: the first epoch reported continues the log (a fresh start would report 1).
    epochSignals.clear();
    request.resume = true;
    running = true;
    last = clock.elapsed();
    w->train(request);
    QVERIFY2(uitest::waitJob(*w, 300000), qPrintable(w->lastError()));
    heart.stop();
    QVERIFY(!epochSignals.empty());
    QCOMPARE(epochSignals.front(), done + 1);
    QCOMPARE(epochSignals.back(), 3);
    qInfo("tiny DC3DCD in the studio: first run (cancelled after epoch %d) %lld ms, resumed to epoch 3 %lld ms; "
          "longest event-loop stall while training %lld ms (10 ms heartbeat); opening the Training panel %lld ms; "
          "installing the clusters %.0f ms",
          done, (long long)firstMs, (long long)(clock.elapsed() - firstMs), (long long)worst, (long long)panelMs,
          w->lastApplyMs());
    // The event loop turned while the worker trained (training is off the GUI thread). The 50 ms
    // stall target is bench_studio_train's to measure, not this test's (a loaded CI machine decides it).
    QVERIFY2(ticksWhileRunning >= 2, qPrintable(QString("%1 heartbeats while training").arg(ticksWhileRunning)));

    // 3. The curves: one point per epoch, the values of the run's log (the CLI's files).
    const std::string model = ui::trainModelPath(request.outDir);
    const auto log = readLog(model + ".log.jsonl");
    QCOMPARE(int(log.size()), 3);
    TrainingCurves* c = w->curves();
    QCOMPARE(c->epochs(), 3);
    for (int i = 0; i < 3; ++i) {
      QCOMPARE(log[std::size_t(i)].at("epoch").get<int>(), i + 1);
      QVERIFY(std::fabs(c->value(TrainingCurves::Loss, i) - log[std::size_t(i)].at("loss").get<double>()) < 1e-6);
      QCOMPARE(int(c->value(TrainingCurves::EmptyClusters, i)), log[std::size_t(i)].at("empty_clusters").get<int>());
      const double ratio = c->value(TrainingCurves::SizeEntropy, i);
      QVERIFY(ratio > 0 && ratio <= 1.0 + 1e-9);
    }
    QVERIFY(std::isnan(c->value(TrainingCurves::Nmi, 0)));  // no previous epoch
    for (int i = 1; i < 3; ++i) {
      const double nmi = c->value(TrainingCurves::Nmi, i);
      QVERIFY(nmi >= 0 && nmi <= 1.0 + 1e-9);
    }
    for (int s = 0; s < TrainingCurves::SeriesCount; ++s)
      QCOMPARE(int(c->chart(TrainingCurves::Series(s))->GetPlot(0)->GetInput()->GetNumberOfRows()), 3);

    // 4. The predicted clusters are open for review, from the run folder's clusters.las.
    QVERIFY(w->session());
    QCOMPARE(QString::fromStdString(w->session()->inputs().clusters), QString::fromStdString(ui::trainClustersPath(request.outDir)));
    QVERIFY(QFile::exists(QString::fromStdString(model)));
    const int k = int(w->session()->reviewOrder().size());
    QVERIFY(k >= 2 && k <= 12);
    std::int64_t total = 0;
    for (const auto& cs : w->session()->clusters().clusters) total += cs.points;
    QCOMPARE(std::size_t(total), w->pair()->pair->epoch2().size());

    refineFromNames(*w);
  }

  // Names every cluster with the epoch-2 truth's most common class in it (the analyst's names).
  static void nameByTruth(StudioWindow& w) {
    const std::vector<std::int32_t> truth = integerValues(w.pair()->pair->epoch2(), "label_ch");
    const auto& ids = w.clusters()->clusterOfPoint;
    std::map<std::int32_t, std::map<int, int>> votes;
    for (std::size_t i = 0; i < ids.size(); ++i)
      if (ids[i] >= 0) ++votes[ids[i]][truth[i]];
    for (const auto& [id, v] : votes) {
      const auto best = std::max_element(v.begin(), v.end(), [](auto& a, auto& b) { return a.second < b.second; });
      w.session()->assign(id, best->first);
    }
  }

  static QByteArray fileBytes(const std::string& path) {
    QFile f(QString::fromStdString(path));
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
  }

  void refineFromNames(StudioWindow& w) {
    // The training part's epoch watcher would cancel refine's first epoch too.
    QObject::disconnect(&w, &StudioWindow::trainingEpoch, nullptr, nullptr);
    nameByTruth(w);
    const std::string first = w.session()->path();
    QVERIFY(w.refinedClasses().empty());
    ui::RefineRequest r;
    r.epochs = 1;
    r.seed = 3;
    // Cancelled at once: nothing opens, the first session stays current.
    w.refineFromNames(r);
    QVERIFY(w.busy());
    w.cancelJob();
    QVERIFY(uitest::waitJobFailed(w, 300000));
    QVERIFY2(w.lastError().isEmpty(), qPrintable(w.lastError()));
    QCOMPARE(w.session()->path(), first);
    QVERIFY(w.refinedClasses().empty());

    const QByteArray before = fileBytes(first);
    for (int run = 1; run <= 2; ++run) {
      if (run == 2) QVERIFY(w.session()->path() != first);  // the second refine starts from the first's
      const std::string from = w.session()->path();
      const QByteArray fromBytes = fileBytes(from);
      // The second refine holds the least confident fifth out: the first one's clusters file
      // carries the refined network's cluster_margin.
      if (run == 2) r.holdout = 0.2;
      w.refineFromNames(r);
      QVERIFY2(uitest::waitJob(w, 300000), qPrintable(w.lastError()));
      // The session it came from is as it was; the new one has its own numbered files.
      QCOMPARE(fileBytes(from), fromBytes);
      const std::string s = w.session()->path();
      const std::string tail = ".refined-" + std::to_string(run) + ".session.json";  // numbered on, not nested
      QVERIFY2(s != from && s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0 &&
                   s.find(".refined-1.refined") == std::string::npos, s.c_str());
      QVERIFY(QFile::exists(QString::fromStdString(s)));
      const std::string base = s.substr(0, s.size() - std::string(".session.json").size());
      for (const char* ext : {".las", ".report.json", ".dc3dcd", ".clusters.las"})
        QVERIFY2(QFile::exists(QString::fromStdString(base + ext)), (base + ext).c_str());
      // Its clusters file: the session's cluster ids and a finite margin on every covered point.
      const PointCloud clusterFile = readCloud(base + ".clusters.las");
      QCOMPARE(integerValues(clusterFile, "cluster_id"), w.clusters()->clusterOfPoint);
      const AttributeChannel* margin = clusterFile.find("cluster_margin");
      QVERIFY(margin != nullptr);
      std::size_t finite = 0;
      for (std::size_t i = 0; i < clusterFile.size(); ++i) finite += std::isfinite(margin->value(i)) && margin->value(i) >= 0;
      QVERIFY(finite > clusterFile.size() / 2);
      if (run == 2) {
        const nlohmann::json report = nlohmann::json::parse(fileBytes(base + ".report.json").toStdString());
        QVERIFY(report["refine"]["held_out_points"].get<std::int64_t>() > 0);
      }
      // The new session draws refine's map exactly: every point's class through its cluster's name.
      const auto& refined = w.refinedClasses();
      const auto& ids = w.clusters()->clusterOfPoint;
      QCOMPARE(refined.size(), ids.size());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const int through = ids[i] < 0 ? kUnassigned : w.session()->classOf(ids[i]);
        differ += through != (refined[i] < 0 || refined[i] == 255 ? kUnassigned : refined[i]);
      }
      QCOMPARE(differ, std::size_t(0));
      QCOMPARE(w.colorMode(), render::ColorMode::RefinedClass);
      // The refined LAS holds the same classes, as `dc3dcd refine -o` writes them.
      const std::vector<std::int32_t> written = integerValues(readCloud(base + ".las"), "change_class");
      QCOMPARE(written.size(), refined.size());
      auto none = [](std::int32_t c) { return c < 0 || c == 255 ? -1 : c; };
      std::size_t mismatches = 0;
      for (std::size_t i = 0; i < written.size(); ++i) mismatches += none(written[i]) != none(refined[i]);
      QCOMPARE(mismatches, std::size_t(0));
    }
    QCOMPARE(fileBytes(first), before);
    QVERIFY(QFile::exists(QString::fromStdString(first)));
    // DC3DCD_UI_SHOT=FILE.png: the window as the analyst sees it after the refine (to look at).
    if (const char* shot = std::getenv("DC3DCD_UI_SHOT")) {
      QTest::qWait(1500);
      w.grab().save(shot);
    }
  }

  // Supervised training from the studio (Train dialog, "Learn from" epoch 2's label_ch): the class
  // map opens as named clusters, one per class, in the Network class colours.
  void supervisedTrainingOpensItsClassMap() {
    {  // the dialog offers the choice only when epoch 2 has labels, and hands it on
      ui::TrainDialog without(tinyRequest(runs_.path() + "/x"));
      QVERIFY(without.request().supervised.empty());
      ui::TrainDialog with(tinyRequest(runs_.path() + "/x"), {"label_ch"});
      auto* learn = with.findChildren<QComboBox*>().front();
      QCOMPARE(learn->count(), 2);
      learn->setCurrentIndex(1);
      QCOMPARE(with.request().supervised, std::string("label_ch"));
      QCOMPARE(with.request().clusters, 0);  // K is DC3DCD's: not sent for a supervised network
    }
    auto w = windowOnThePair();
    QVERIFY(w);
    ui::TrainRequest r = tinyRequest(runs_.path() + "/supervised");
    r.supervised = "label_ch";
    r.clusters = 0;
    r.epochs = 2;
    w->train(r);
    QVERIFY2(uitest::waitJob(*w, 300000), qPrintable(w->lastError()));
    QVERIFY(w->session());
    QVERIFY(QFile::exists(QString::fromStdString(ui::trainChangeMapPath(r.outDir))));
    QCOMPARE(w->colorMode(), render::ColorMode::RefinedClass);
    const auto& net = w->refinedClasses();
    const auto& ids = w->clusters()->clusterOfPoint;
    QCOMPARE(net.size(), ids.size());
    std::set<int> classes(net.begin(), net.end());
    QCOMPARE(int(w->session()->reviewOrder().size()), int(classes.size()));  // one cluster per class
    std::size_t differ = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) differ += w->session()->classOf(ids[i]) != net[i];
    QCOMPARE(differ, std::size_t(0));
    const std::vector<std::int32_t> written = integerValues(readCloud(ui::trainChangeMapPath(r.outDir)), "change_class");
    QVERIFY(written == net);
  }

  // The four curves of a fixed 5-epoch log, drawn in the widget the Training panel shows.
  void curvesMatchBaseline() {
    TrainingCurves c;
    c.resize(720, 420);
    c.show();
    QVERIFY(QTest::qWaitForWindowExposed(&c));
    std::vector<EpochRecord> log(5);
    const double loss[] = {2.5, 1.9, 1.6, 1.45, 1.4}, nmi[] = {NAN, 0.55, 0.7, 0.8, 0.86},
                 ratio[] = {0.82, 0.86, 0.9, 0.91, 0.93};
    const int empty[] = {6, 3, 2, 1, 0};
    for (int i = 0; i < 5; ++i) {
      log[std::size_t(i)].epoch = i + 1;
      log[std::size_t(i)].loss = loss[i];
      log[std::size_t(i)].nmiPrevious = nmi[i];
      log[std::size_t(i)].sizeEntropyRatio = ratio[i];
      log[std::size_t(i)].emptyClusters = empty[i];
    }
    c.setLog(log);
    QCOMPARE(c.epochs(), 5);
    c.renderWindow()->Render();
    const QString out = runs_.path() + "/curves.png";
    render::savePng(c.window(), out.toStdString());
    const QString failure = uitest::compareWithBaseline(out, "training_curves");
    if (!failure.isEmpty()) QFAIL(qPrintable(failure));
  }

  // A worker reporting thousands of times a second (as training steps and OpenMP loops do) makes
  // at most one delivery per QtProgress::kIntervalMs on the GUI thread, and the last report arrives.
  void progressIsCoalesced() {
    ui::QtProgress progress;
    int deliveries = 0;
    double fraction = -2;
    QString message;
    bool onGuiThread = true;
    QObject::connect(&progress, &ui::QtProgress::progressed, [&](double f, const QString& m) {
      ++deliveries;
      fraction = f;
      message = m;
      onGuiThread = onGuiThread && QThread::currentThread() == qApp->thread();
    });
    QElapsedTimer clock;
    clock.start();
    std::atomic<bool> done{false};
    const int reports = 20000;
    std::thread worker([&] {
      for (int i = 1; i <= reports; ++i) {
        progress.report(double(i) / reports, "step " + std::to_string(i));
        if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      done = true;
    });
    while (!done) QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    worker.join();
    QTRY_COMPARE_WITH_TIMEOUT(message, QString("step %1").arg(reports), 5000);
    const qint64 ms = clock.elapsed();
    QCOMPARE(fraction, 1.0);
    QVERIFY(onGuiThread);
    QVERIFY2(deliveries >= 2, qPrintable(QString("%1 deliveries in %2 ms").arg(deliveries).arg(ms)));
    QVERIFY2(deliveries <= ms / ui::QtProgress::kIntervalMs + 2,
             qPrintable(QString("%1 deliveries of %2 reports in %3 ms").arg(deliveries).arg(reports).arg(ms)));
    QCOMPARE(progress.lastMessage(), std::string("step 20000"));
  }

  void badPresetIsAMessage() {
    auto w = std::make_unique<StudioWindow>();
    w->setDialogsEnabled(false);
    w->show();
    w->open(sim_.epoch1, sim_.epoch2);
    QVERIFY(uitest::waitJob(*w));
    ui::TrainRequest r = tinyRequest(runs_.path() + "/bad");
    r.preset = (runs_.path() + "/missing.json").toStdString();
    w->train(r);
    QVERIFY(uitest::waitJobFailed(*w));
    QVERIFY2(w->lastError().contains("missing.json"), qPrintable(w->lastError()));
    r = tinyRequest(runs_.path() + "/bad");
    r.resume = true;  // nothing to resume from
    w->train(r);
    QVERIFY(uitest::waitJobFailed(*w));
    QVERIFY2(w->lastError().contains("checkpoint"), qPrintable(w->lastError()));
    QVERIFY(!w->session());
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  TrainTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "ui_train.moc"
