// core's Progress (report a fraction + message, check for cancel) as Qt signals, for work running
// in a worker thread: report() may be called from any thread (OpenMP loops too) and emits
// progressed() at most every 40 ms or 1 %, delivered queued to the GUI thread; cancel() (a slot,
// from the GUI's Cancel button) makes the worker's next checkCancel() throw Cancelled.
#pragma once

#include <QObject>
#include <QString>
#include <atomic>
#include <mutex>

#include "common/progress.h"

namespace dc3dcd::ui {

class QtProgress : public QObject, public Progress {
  Q_OBJECT
 public:
  explicit QtProgress(QObject* parent = nullptr);
  void report(double fraction, const std::string& message) override;
  bool cancelRequested() const override { return cancelled_.load(); }
  void reset();
  // The last reported fraction and message (any thread).
  double lastFraction() const;
  std::string lastMessage() const;

 public slots:
  void cancel() { cancelled_.store(true); }

 signals:
  void progressed(double fraction, const QString& message);

 private:
  std::atomic<bool> cancelled_{false};
  mutable std::mutex mutex_;
  double lastFraction_ = -1;
  qint64 lastMs_ = 0;
  std::string lastMessage_;
};

}  // namespace dc3dcd::ui
