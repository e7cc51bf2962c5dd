// The '?' card: every shortcut on one translucent card floating over the window (a child outside
// any layout, so showing it moves nothing). setSchema() lists the
// class keys of the session's schema.
#pragma once

#include <QWidget>

#include "eval/class_schema.h"

class QLabel;

namespace dc3dcd::ui {

class ShortcutOverlay : public QWidget {
  Q_OBJECT
 public:
  explicit ShortcutOverlay(QWidget* parent);
  void setSchema(const ClassSchema& schema);
  // In the middle of the parent (kept inside it when the parent is smaller than the card).
  void centreInParent();

 private:
  QLabel* label_;
};

}  // namespace dc3dcd::ui
