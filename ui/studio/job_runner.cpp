#include "studio/job_runner.h"

#include <QtConcurrent/QtConcurrentRun>
#include <cmath>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "common/error.h"

namespace dc3dcd::ui {

namespace {
// The worker and the OpenMP threads it starts run at a lower priority (nice 10; Linux threads
// inherit it), so a busy machine starves the job, not the event loop.
void lowerWorkerPriority() {
#ifdef __linux__
  setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
#endif
}
}  // namespace

JobRunner::JobRunner(QObject* parent)
    : QObject(parent), progress_(new QtProgress(this)), watcher_(new QFutureWatcher<Result>(this)) {
  connect(watcher_, &QFutureWatcher<Result>::finished, this, [this] {
    running_ = false;
    emit finished(watcher_->result());
  });
}

JobRunner::~JobRunner() { cancelAndWait(); }

bool JobRunner::busy() const { return running_; }

void JobRunner::cancel() { progress_->cancel(); }

void JobRunner::cancelAndWait() {
  if (!watcher_->isRunning()) return;
  progress_->cancel();
  watcher_->waitForFinished();
}

bool JobRunner::start(const QString& title, std::function<Apply(Progress&)> work) {
  if (busy()) return false;
  running_ = true;
  title_ = title;
  progress_->reset();
  clock_.start();
  QtProgress* progress = progress_;
  watcher_->setFuture(QtConcurrent::run([work = std::move(work), progress]() -> Result {
    lowerWorkerPriority();
    Result r;
    try {
      r.apply = work(*progress);
    } catch (const Cancelled&) {
      r.cancelled = true;
    } catch (const std::bad_alloc&) {
      r.error = "out of memory";
    } catch (const std::exception& e) {
      r.error = QString::fromUtf8(e.what());
    } catch (...) {
      r.error = "unexpected error";
    }
    return r;
  }));
  return true;
}

QString JobRunner::phaseText() const {
  const QString phase = QString::fromStdString(progress_->lastMessage());
  const double f = progress_->lastFraction();
  const double elapsed = elapsedSeconds();
  // The time left from the pace so far, once there is a pace to speak of.
  if (f < 0.02 || elapsed < 3.0) return phase;
  const int left = int(std::lround(elapsed * (1.0 - f) / f));
  const QString eta = left >= 120 ? QString("%1 min left").arg((left + 30) / 60)
                      : left >= 60 ? QString("1 min %1 s left").arg(left - 60)
                                   : QString("%1 s left").arg(left);
  return phase + " — " + eta;
}

}  // namespace dc3dcd::ui
