// core's Progress (report a fraction + message, check for cancel) as Qt signals, for work running
// in a worker thread: report() may be called from any thread (OpenMP loops too, thousands of times
// a second) and only records the latest state; progressed() carries that state to the GUI thread
// at most every kIntervalMs (20 Hz), the last report always within kIntervalMs. Each delivery
// relays out and repaints the status bar, which in a window of OpenGL views composes the whole
// window: one per report made the event loop stall while the studio trained (issue 11). cancel()
// (a slot, from the GUI's Cancel button) makes the worker's next checkCancel() throw Cancelled.
#pragma once

#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <atomic>
#include <mutex>

#include "common/progress.h"

class QTimer;

namespace dc3dcd::ui {

class QtProgress : public QObject, public Progress {
  Q_OBJECT
 public:
  static constexpr int kIntervalMs = 50;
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
  // On the GUI thread (the thread this object lives in), with the latest report.
  void progressed(double fraction, const QString& message);

 private:
  void scheduleDelivery();  // GUI thread: the timer fires kIntervalMs after the last delivery
  void deliver();

  std::atomic<bool> cancelled_{false};
  mutable std::mutex mutex_;
  double lastFraction_ = -1;
  std::string lastMessage_;
  bool deliveryPending_ = false;  // a delivery is scheduled and will carry the latest report
  QTimer* timer_ = nullptr;
  QElapsedTimer sinceDelivery_;
};

}  // namespace dc3dcd::ui
