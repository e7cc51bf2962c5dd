#include "jobs/qt_progress.h"

#include <QTimer>
#include <algorithm>

namespace dc3dcd::ui {

QtProgress::QtProgress(QObject* parent) : QObject(parent), timer_(new QTimer(this)) {
  timer_->setSingleShot(true);
  connect(timer_, &QTimer::timeout, this, &QtProgress::deliver);
}

void QtProgress::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  cancelled_.store(false);
  lastFraction_ = -1;
  lastMessage_.clear();
}

double QtProgress::lastFraction() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lastFraction_;
}

std::string QtProgress::lastMessage() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lastMessage_;
}

void QtProgress::report(double fraction, const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    lastFraction_ = fraction;
    lastMessage_ = message;
    if (deliveryPending_) return;  // the scheduled delivery will carry this report
    deliveryPending_ = true;
  }
  // The timer lives in this object's (the GUI) thread: started there, queued from a worker.
  QMetaObject::invokeMethod(this, &QtProgress::scheduleDelivery, Qt::QueuedConnection);
}

void QtProgress::scheduleDelivery() {
  const qint64 since = sinceDelivery_.isValid() ? sinceDelivery_.elapsed() : qint64(kIntervalMs);
  timer_->start(int(std::max<qint64>(0, kIntervalMs - since)));
}

void QtProgress::deliver() {
  double fraction;
  QString message;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    deliveryPending_ = false;
    fraction = lastFraction_;
    message = QString::fromStdString(lastMessage_);
  }
  sinceDelivery_.start();
  emit progressed(fraction, message);
}

}  // namespace dc3dcd::ui
