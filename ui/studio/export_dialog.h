// Ctrl+E: where the change map goes and how unnamed clusters are treated (block the export, or
// write them as unassigned, change_class 255), plus the mapping JSON, the report and PNG snapshots
// of both views beside the LAS.
#pragma once

#include <QDialog>

#include "studio/session_controller.h"

class QLineEdit;
class QCheckBox;
class QRadioButton;

namespace dc3dcd::ui {

class ExportDialog : public QDialog {
  Q_OBJECT
 public:
  // `unnamed`: clusters with no class yet; `hasTruth`: epoch 2 carries label_ch.
  ExportDialog(const QString& defaultPath, int unnamed, bool hasTruth, QWidget* parent = nullptr);
  ExportRequest request() const;

 private:
  QLineEdit* path_;
  QCheckBox *mapping_, *report_, *snapshots_, *rewrite_, *truth_;
  QRadioButton *block_, *write255_;
};

}  // namespace dc3dcd::ui
