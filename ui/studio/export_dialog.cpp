#include "studio/export_dialog.h"

#include <QCheckBox>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QRadioButton>
#include <QVBoxLayout>

namespace dc3dcd::ui {

ExportDialog::ExportDialog(const QString& defaultPath, int unnamed, bool hasTruth, QWidget* parent) : QDialog(parent) {
  setWindowTitle("Export the change map");
  auto* layout = new QVBoxLayout(this);
  auto* row = new QHBoxLayout;
  path_ = new QLineEdit(defaultPath);
  path_->setMinimumWidth(420);
  auto* browse = new QPushButton("Browse…");
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString p = QFileDialog::getSaveFileName(this, "Change map", path_->text(), "LAS (*.las)");
    if (!p.isEmpty()) path_->setText(p);
  });
  row->addWidget(new QLabel("Change map (LAS):"));
  row->addWidget(path_, 1);
  row->addWidget(browse);
  layout->addLayout(row);

  auto* unnamedBox = new QGroupBox(unnamed > 0 ? QString("%1 cluster(s) are not named yet").arg(unnamed)
                                               : QString("Every cluster is named"));
  auto* ul = new QVBoxLayout(unnamedBox);
  block_ = new QRadioButton("Block the export while clusters are unnamed");
  write255_ = new QRadioButton("Write their points as unassigned (change_class 255)");
  block_->setChecked(true);
  ul->addWidget(block_);
  ul->addWidget(write255_);
  unnamedBox->setEnabled(unnamed > 0);
  layout->addWidget(unnamedBox);

  mapping_ = new QCheckBox("Mapping JSON beside it (for dc3dcd apply-mapping)");
  report_ = new QCheckBox("Report JSON (points and plan area per class)");
  snapshots_ = new QCheckBox("Snapshots of both views (PNG)");
  rewrite_ = new QCheckBox("Rewrite classification to the schema's LAS codes (LAS 1.4 when > 31)");
  truth_ = new QCheckBox("Score against epoch 2's ground truth (label_ch): confusion matrix in the report");
  mapping_->setChecked(true);
  report_->setChecked(true);
  snapshots_->setChecked(true);
  truth_->setEnabled(hasTruth);
  truth_->setChecked(hasTruth);
  for (auto* c : {mapping_, report_, snapshots_, rewrite_, truth_}) layout->addWidget(c);

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons->button(QDialogButtonBox::Ok)->setText("Export");
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);
}

ExportRequest ExportDialog::request() const {
  ExportRequest r;
  r.lasPath = path_->text();
  r.writeMapping = mapping_->isChecked();
  r.writeReport = report_->isChecked();
  r.snapshots = snapshots_->isChecked();
  r.rewriteClassification = rewrite_->isChecked();
  r.allowUnassigned = write255_->isChecked();
  r.scoreAgainstTruth = truth_->isEnabled() && truth_->isChecked();
  return r;
}

}  // namespace dc3dcd::ui
