#include "jobs/qt_progress.h"

#include <QDateTime>
#include <cmath>

namespace dc3dcd::ui {

QtProgress::QtProgress(QObject* parent) : QObject(parent) {}

void QtProgress::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  cancelled_.store(false);
  lastFraction_ = -1;
  lastMs_ = 0;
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
  const qint64 now = QDateTime::currentMSecsSinceEpoch();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool changedText = message != lastMessage_;
    if (!changedText && now - lastMs_ < 40 && std::fabs(fraction - lastFraction_) < 0.01 && fraction < 1.0) return;
    lastMs_ = now;
    lastFraction_ = fraction;
    lastMessage_ = message;
  }
  emit progressed(fraction, QString::fromStdString(message));
}

}  // namespace dc3dcd::ui
