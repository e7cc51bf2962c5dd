#include "studio/train_dialog.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>
#include <QVBoxLayout>

namespace dc3dcd::ui {

namespace {
QWidget* withBrowse(QLineEdit* edit, QWidget* parent, std::function<QString()> pick) {
  auto* w = new QWidget(parent);
  auto* l = new QHBoxLayout(w);
  l->setContentsMargins(0, 0, 0, 0);
  auto* b = new QPushButton("Browse…", w);
  QObject::connect(b, &QPushButton::clicked, edit, [edit, pick] {
    const QString p = pick();
    if (!p.isEmpty()) edit->setText(p);
  });
  l->addWidget(edit, 1);
  l->addWidget(b);
  return w;
}
}  // namespace

TrainDialog::TrainDialog(const TrainRequest& r, const QStringList& labelAttributes, QWidget* parent) : QDialog(parent) {
  setWindowTitle("Train DC3DCD");
  auto* layout = new QVBoxLayout(this);
  auto* form = new QFormLayout;
  learnFrom_ = new QComboBox;
  learnFrom_->addItem("no labels: DC3DCD clusters, then you name them", "");
  for (const QString& a : labelAttributes)
    learnFrom_->addItem(QString("epoch 2's %1: supervised, the network learns those classes").arg(a), a);
  learnFrom_->setCurrentIndex(std::max(0, learnFrom_->findData(QString::fromStdString(r.supervised))));
  learnFrom_->setToolTip("Supervised training needs every class you want in the labels; its class map opens for review");
  if (!labelAttributes.isEmpty()) form->addRow("Learn from", learnFrom_);
  else learnFrom_->hide();
  preset_ = new QComboBox;
  preset_->addItem("cpu (small network, minutes on a laptop)", "cpu");
  preset_->addItem("paper (the paper's hyper-parameters)", "paper");
  preset_->addItem("preset file…", "file");
  presetFile_ = new QLineEdit;
  const bool isFile = r.preset != "cpu" && r.preset != "paper";
  preset_->setCurrentIndex(isFile ? 2 : preset_->findData(QString::fromStdString(r.preset)));
  if (isFile) presetFile_->setText(QString::fromStdString(r.preset));
  auto* fileRow = withBrowse(presetFile_, this, [this] {
    return QFileDialog::getOpenFileName(this, "Preset", {}, "Presets (*.json)");
  });
  connect(preset_, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
          [this, fileRow](int) { fileRow->setEnabled(preset_->currentData().toString() == "file"); });
  fileRow->setEnabled(isFile);
  form->addRow("Preset", preset_);
  form->addRow("Preset file", fileRow);

  backbone_ = new QComboBox;
  backbone_->addItem("preset's", "");
  backbone_->addItem("EFS KPConv (encoder fusion)", "efskpconv");
  backbone_->addItem("Siamese KPConv", "siamkpconv");
  backbone_->setCurrentIndex(std::max(0, backbone_->findData(QString::fromStdString(r.backbone))));
  form->addRow("Backbone", backbone_);
  k_ = new QSpinBox;
  k_->setRange(0, 65534);
  k_->setSpecialValueText("preset's");
  k_->setValue(r.clusters);
  k_->setToolTip("Pseudo-clusters K (the clusters you will name; supervised: the classes instead)");
  form->addRow("Clusters K", k_);
  // A supervised network has one output per class: K does not apply.
  auto kApplies = [this] { k_->setEnabled(learnFrom_->currentData().toString().isEmpty()); };
  connect(learnFrom_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, kApplies);
  kApplies();
  epochs_ = new QSpinBox;
  epochs_->setRange(0, 1000);
  epochs_->setSpecialValueText("preset's");
  epochs_->setValue(r.epochs);
  form->addRow("Epochs", epochs_);
  seed_ = new QSpinBox;
  seed_->setRange(0, 1 << 30);
  seed_->setValue(int(r.seed));
  seed_->setToolTip("Same seed, same model and clusters");
  form->addRow("Seed", seed_);
  features_ = new QComboBox;
  features_->addItem("preset's", -1);
  features_->addItem("off (constant 1 only)", 0);
  features_->addItem("on (the 10 hand-crafted features)", 1);
  features_->setCurrentIndex(features_->findData(r.inputFeatures));
  form->addRow("Input features", features_);
  dir_ = new QLineEdit(QString::fromStdString(r.outDir));
  dir_->setMinimumWidth(380);
  form->addRow("Run folder", withBrowse(dir_, this, [this] {
                 return QFileDialog::getExistingDirectory(this, "Run folder", dir_->text());
               }));
  resume_ = new QCheckBox("Resume from the run folder's last checkpoint");
  resume_->setToolTip("Continues after the last finished epoch (same seed and options as before)");
  form->addRow("", resume_);
  connect(dir_, &QLineEdit::textChanged, this, &TrainDialog::updateResume);
  updateResume();
  resume_->setChecked(r.resume && resume_->isEnabled());
  layout->addLayout(form);
  layout->addWidget(new QLabel("Writes model.dc3dcd (+ checkpoint and log) and clusters.las in the run folder,\n"
                               "as `dc3dcd run -o FOLDER` does; then opens the clusters for review.\n"
                               "Supervised: change_map.las instead, its classes open as named clusters."));
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons->button(QDialogButtonBox::Ok)->setText("Train");
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);
}

void TrainDialog::updateResume() {
  const bool can = hasTrainCheckpoint(dir_->text().toStdString());
  resume_->setEnabled(can);
  if (!can) resume_->setChecked(false);
}

TrainRequest TrainDialog::request() const {
  TrainRequest r;
  const QString p = preset_->currentData().toString();
  r.preset = (p == "file" ? presetFile_->text() : p).toStdString();
  r.backbone = backbone_->currentData().toString().toStdString();
  r.clusters = k_->isEnabled() ? k_->value() : 0;
  r.epochs = epochs_->value();
  r.seed = std::uint64_t(seed_->value());
  r.inputFeatures = features_->currentData().toInt();
  r.outDir = dir_->text().toStdString();
  r.resume = resume_->isChecked();
  r.supervised = learnFrom_->currentData().toString().toStdString();
  return r;
}

}  // namespace dc3dcd::ui
