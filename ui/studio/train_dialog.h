// Train > DC3DCD… (Ctrl+T): the preset (cpu, paper or a preset file), backbone, K, epochs, seed,
// the hand-crafted input features, the run folder, and whether to resume from its checkpoint —
// the options of `dc3dcd run` (same defaults: "preset's" leaves the preset's value). When epoch 2
// has a label attribute (label_ch), "Learn from" offers supervised training on it (`train
// --supervised label_ch`): the network learns those classes and the studio opens its class map.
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
  // `labelAttributes`: epoch 2's attributes of class ids (empty: DC3DCD only, the choice hidden).
  TrainDialog(const TrainRequest& initial, const QStringList& labelAttributes = {}, QWidget* parent = nullptr);
  TrainRequest request() const;

 private:
  void updateResume();
  QComboBox *preset_, *backbone_, *features_, *learnFrom_;
  QSpinBox *k_, *epochs_, *seed_;
  QLineEdit *presetFile_, *dir_;
  QCheckBox* resume_;
};

}  // namespace dc3dcd::ui
