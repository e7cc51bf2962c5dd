// The studio's one worker job at a time: a long operation (loading, clusters, k-means, training,
// refine, export) runs on a QtConcurrent thread at a lower priority with a core Progress that the
// GUI can cancel; its result (a function that installs it, or an error, or "cancelled") comes back
// to the GUI thread through finished(). The window shows the bar and installs the result; the
// runner knows nothing of windows.
#pragma once

#include <QElapsedTimer>
#include <QFutureWatcher>
#include <QObject>
#include <QString>
#include <functional>

#include "jobs/qt_progress.h"

namespace dc3dcd::ui {

class JobRunner : public QObject {
  Q_OBJECT
 public:
  using Apply = std::function<void()>;  // runs on the GUI thread: installs the job's result
  struct Result {
    Apply apply;
    QString error;  // one line (the reader's message, "out of memory", ...)
    bool cancelled = false;
  };

  explicit JobRunner(QObject* parent = nullptr);
  ~JobRunner() override;  // cancels a running job and waits for it

  // Starts `work` on a worker thread; false (nothing started) while another job runs.
  bool start(const QString& title, std::function<Apply(Progress&)> work);
  // From start() until finished() is emitted (a job whose worker is done but whose result has not
  // reached the GUI thread yet is still running: nothing else may start before it is installed).
  bool busy() const;
  void cancel();
  void cancelAndWait();
  const QString& title() const { return title_; }
  double elapsedSeconds() const { return clock_.elapsed() / 1000.0; }
  QtProgress* progress() const { return progress_; }
  // The running job's phase and, once it can be estimated, the time left ("… — 1 min 20 s left").
  QString phaseText() const;

 signals:
  void finished(const dc3dcd::ui::JobRunner::Result& result);

 private:
  QtProgress* progress_;
  QFutureWatcher<Result>* watcher_;
  QString title_;
  QElapsedTimer clock_;
  bool running_ = false;
};

}  // namespace dc3dcd::ui
