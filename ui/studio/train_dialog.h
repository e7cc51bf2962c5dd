// Train > DC3DCD… (Ctrl+T): the preset (cpu, paper or a preset file), backbone, K, epochs, seed,
// the hand-crafted input features, the run folder, and whether to resume from its checkpoint —
// the options of `dc3dcd run` (same defaults: "preset's" leaves the preset's value).
#pragma once

#include <QDialog>

#include "jobs/train_job.h"

class QCheckBox;
class QComboBox;
class QLineEdit;
class QSpinBox;

namespace dc3dcd::ui {

class TrainDialog : public QDialog {
  Q_OBJECT
 public:
  TrainDialog(const TrainRequest& initial, QWidget* parent = nullptr);
  TrainRequest request() const;

 private:
  void updateResume();
  QComboBox *preset_, *backbone_, *features_;
  QSpinBox *k_, *epochs_, *seed_;
  QLineEdit *presetFile_, *dir_;
  QCheckBox* resume_;
};

}  // namespace dc3dcd::ui
