// StudioWindow's actions, menus, toolbar and keymap: what every key does (the digit keys name the
// current cluster: assignHotkey; the rest: buildActions), the class buttons, and which actions
// are enabled when.
#include "studio/studio_window.h"

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QIcon>
#include <QPixmap>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QStandardItemModel>
#include <QTimer>
#include <QSortFilterProxyModel>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>
#include <QTabWidget>
#include <QTreeView>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include <vtkCamera.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>

#include <filesystem>
#include <map>

#include "common/error.h"
#include "review/class_map_clusters.h"
#include "review/session_files.h"
#include "review/work_folder.h"
#include "studio/cluster_table_model.h"
#include "studio/export_dialog.h"
#include "studio/group_tree_model.h"
#include "studio/schema_dialog.h"
#include "studio/shortcut_overlay.h"
#include "studio/studio_parts.h"
#include "studio/train_dialog.h"
#include "views/cloud_view.h"
#include "views/training_curves.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"
namespace dc3dcd::ui {

namespace fs = std::filesystem;

void StudioWindow::buildActions() {
  auto make = [this](const QString& text, const QList<QKeySequence>& keys, auto slot) {
    auto* a = new QAction(text, this);
    bindKeys(a, keys);
    connect(a, &QAction::triggered, this, slot);
    addAction(a);  // active even when no menu or toolbar shows it
    return a;
  };
  openAct_ = make("&Open epochs…", {QKeySequence::Open}, [this] {
    const QString filter = "Point clouds (*.las *.ply *.xyz *.txt *.csv *.pts *.asc);;All files (*)";
    const QString e1 = QFileDialog::getOpenFileName(this, "Epoch 1", {}, filter);
    if (e1.isEmpty()) return;
    const QString e2 = QFileDialog::getOpenFileName(this, "Epoch 2", QFileInfo(e1).path(), filter);
    if (e2.isEmpty()) return;
    const QString cl = QFileDialog::getOpenFileName(this, "Clusters (cancel: run k-means later)", QFileInfo(e2).path(),
                                                    "Clusters (*.las *.ply *.txt *.xyz);;All files (*)");
    open(e1, e2, cl);
  });
  openClustersAct_ = make("Open &clusters…", {QKeySequence("Ctrl+Shift+O")}, [this] {
    const QString cl = QFileDialog::getOpenFileName(this, "Clusters: a cloud with cluster_id or one id per line",
                                                    pair_ ? QFileInfo(QString::fromStdString(pair_->path2)).path() : QString(),
                                                    "Clusters (*.las *.ply *.txt *.xyz);;All files (*)");
    if (!cl.isEmpty()) openClusters(cl);
  });
  openSessionAct_ = make("Open &session…", {}, [this] {
    const QString s = QFileDialog::getOpenFileName(this, "Review session", {}, "Sessions (*.json)");
    if (!s.isEmpty()) openSession(s);
  });
  kmeansAct_ = make("Run &k-means", {QKeySequence("Ctrl+K")}, [this] { runKMeans(kSpin_->value(), quint64(seedSpin_->value())); });
  trainAct_ = make("&Train DC3DCD…", {QKeySequence("Ctrl+T")}, [this] {
    if (!pair_) return;
    TrainRequest initial = lastTrain_ ? *lastTrain_ : TrainRequest{};
    if (!lastTrain_) initial.outDir = defaultTrainDir(pair_->path2);
    initial.resume = hasTrainCheckpoint(initial.outDir);
    QStringList labels;
    if (pair_->pair->epoch2().has(attr::ChangeLabel)) labels << QString::fromStdString(attr::ChangeLabel);
    TrainDialog dlg(initial, labels, this);
    if (dlg.exec() == QDialog::Accepted) train(dlg.request());
  });
  refineAct_ = make("&Refine from my names", {QKeySequence("Ctrl+R")}, [this] { refineFromNames(); });
  refineAct_->setStatusTip("Fine-tune the DC3DCD network on the named clusters and review its per-point map as a second session");
  saveAct_ = make("&Save session", {QKeySequence::Save}, [this] {
    if (!session_) return;
    try {
      session_->save();
      statusBar()->showMessage("saved " + QString::fromStdString(session_->path()), 3000);
    } catch (const std::exception& e) {
      showError("Save failed", e.what());
    }
  });
  exportAct_ = make("&Export change map…", {QKeySequence("Ctrl+E")}, [this] {
    if (!session_ || !pair_) return;
    int unnamed = 0;
    for (auto id : session_->reviewOrder()) unnamed += session_->classOf(id) == kUnassigned;
    const QString def = baseOf(QFileInfo(QString::fromStdString(pair_->path2)).absoluteFilePath()) + ".change_map.las";
    ExportDialog dlg(def, unnamed, pair_->pair->epoch2().has(attr::ChangeLabel), this);
    if (dlg.exec() == QDialog::Accepted) startExport(dlg.request());
  });
  undoAct_ = make("&Undo", {QKeySequence("Ctrl+Z")}, [this] { act([&] { session_->undo(); }); });
  redoAct_ = make("&Redo", {QKeySequence("Ctrl+Shift+Z"), QKeySequence("Ctrl+Y")}, [this] { act([&] { session_->redo(); }); });
  nextAct_ = make("&Next cluster", {QKeySequence(Qt::Key_N), QKeySequence(Qt::Key_Space)}, [this] { act([&] { session_->next(); }); });
  prevAct_ = make("&Previous cluster", {QKeySequence(Qt::Key_P), QKeySequence(Qt::Key_Backspace)},
                  [this] { act([&] { session_->previous(); }); });
  nextUnnamedAct_ = make("Next &unnamed cluster", {QKeySequence("Shift+N")}, [this] { act([&] { session_->nextUnnamed(); }); });
  unassignAct_ = make("Unassi&gn", {QKeySequence(Qt::Key_U)}, [this] {
    act([&] {
      if (session_->current()) session_->unassign(*session_->current());
    });
  });
  // Coarse to fine. Enter stays inside the main window (a dialog's Enter is its OK button).
  acceptAct_ = make("&Accept the suggestion", {QKeySequence(Qt::Key_Return), QKeySequence(Qt::Key_Enter)},
                    [this] { act([&] { session_->acceptCurrentSuggestionAndAdvance(); }); });
  acceptAct_->setShortcutContext(Qt::WindowShortcut);
  // The end of a review: every cluster still unnamed as suggested, one undoable step.
  acceptAllAct_ = make("Accept e&very suggestion (unnamed clusters)",
                       {QKeySequence(Qt::SHIFT | Qt::Key_Return), QKeySequence(Qt::SHIFT | Qt::Key_Enter)}, [this] {
                         act([&] {
                           const std::size_t n = session_->acceptAllSuggestions();
                           statusBar()->showMessage(QString("%1 clusters named as suggested (Ctrl+Z undoes it)").arg(n), 5000);
                         });
                       });
  acceptAllAct_->setShortcutContext(Qt::WindowShortcut);
  openGroupAct_ = make("&Open / close the group", {QKeySequence(Qt::Key_O)}, [this] {
    act([&] {
      const std::int32_t g = session_->currentGroup();
      if (g >= 0) session_->setGroupOpen(g, !session_->isGroupOpen(g));
    });
  });
  splitAct_ = make("&Split the cluster in two", {QKeySequence(Qt::Key_S)}, [this] { splitCurrent(2); });
  mergeAct_ = make("&Merge the selected groups", {QKeySequence(Qt::Key_M)}, [this] { mergeSelectedGroups(); });
  frameAct_ = make("&Frame cluster", {QKeySequence(Qt::Key_F)}, [this] {
    frameCurrent();
    renderViews();
  });
  colorAct_ = make("Next &colour mode", {QKeySequence(Qt::Key_C)}, [this] {
    const int n = colorCombo_->count();
    auto* items = qobject_cast<QStandardItemModel*>(colorCombo_->model());
    for (int step = 1; step <= n; ++step) {
      const int i = (colorCombo_->currentIndex() + step) % n;
      if (!items || items->item(i)->isEnabled()) {
        colorCombo_->setCurrentIndex(i);
        return;
      }
    }
  });
  helpAct_ = make("&Keyboard shortcuts", {QKeySequence(Qt::Key_Question), QKeySequence(Qt::Key_F1)}, [this] {
    overlay_->setVisible(!overlay_->isVisible());
    if (overlay_->isVisible()) {
      overlay_->adjustSize();
      overlay_->centreInParent();
      overlay_->raise();
    }
  });
  make("Bigger points", {QKeySequence(Qt::Key_Plus), QKeySequence(Qt::Key_Equal)},
       [this] { pointSizeSpin_->setValue(pointSizeSpin_->value() + 1); });
  make("Smaller points", {QKeySequence(Qt::Key_Minus)}, [this] { pointSizeSpin_->setValue(pointSizeSpin_->value() - 1); });
  make("Eye-dome lighting", {QKeySequence(Qt::Key_L)}, [this] { edlCheck_->toggle(); });
  auto* escAct = make("Close overlay", {QKeySequence(Qt::Key_Escape)}, [this] { overlay_->hide(); });
  Q_UNUSED(escAct);

  // Short toolbar labels (menus keep the long ones).
  openAct_->setIconText("Open…");
  openClustersAct_->setIconText("Clusters…");
  kmeansAct_->setIconText("k-means");
  trainAct_->setIconText("Train…");
  saveAct_->setIconText("Save");
  exportAct_->setIconText("Export…");
  frameAct_->setIconText("Frame");
  helpAct_->setIconText("Keys ?");
  // Menus.
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction(openAct_);
  file->addAction(openClustersAct_);
  file->addAction(openSessionAct_);
  file->addSeparator();
  file->addAction(kmeansAct_);
  file->addAction(trainAct_);
  recentMenu_ = file->addMenu("Open &recent");
  file->addSeparator();
  file->addAction(saveAct_);
  file->addAction(exportAct_);
  file->addSeparator();
  file->addAction("&Quit", this, &QWidget::close, QKeySequence::Quit);
  QMenu* review = menuBar()->addMenu("&Review");
  for (QAction* a : {undoAct_, redoAct_, nextAct_, prevAct_, nextUnnamedAct_, unassignAct_, frameAct_}) review->addAction(a);
  review->addSeparator();
  for (QAction* a : {acceptAct_, acceptAllAct_, openGroupAct_, splitAct_, mergeAct_}) review->addAction(a);
  review->addSeparator();
  review->addAction(refineAct_);
  review->addSeparator();
  schemaAct_ = review->addAction("Edit &classes…", this, [this] {
    if (!session_) return;
    SchemaDialog dlg(session_->schema(), this);
    if (dlg.exec() != QDialog::Accepted) return;
    try {
      applySchema(dlg.schema());
    } catch (const std::exception& e) {
      showError("Classes not changed", e.what());
    }
  });
  QMenu* view = menuBar()->addMenu("&View");
  view->addAction(colorAct_);
  view->addAction(helpAct_);
  menuBar()->addMenu("&Help")->addAction(helpAct_);
  rebuildRecentMenu();

  // Toolbar.
  QToolBar* tb = addToolBar("Main");
  tb->setObjectName("main");
  tb->setMovable(false);
  tb->addAction(openAct_);
  tb->addAction(openClustersAct_);
  tb->addSeparator();
  tb->addWidget(new QLabel(" K "));
  kSpin_ = new QSpinBox;
  kSpin_->setRange(2, 5000);
  kSpin_->setValue(50);
  kSpin_->setToolTip("Number of k-means clusters");
  tb->addWidget(kSpin_);
  tb->addWidget(new QLabel(" seed "));
  seedSpin_ = new QSpinBox;
  seedSpin_->setRange(0, 1 << 30);
  seedSpin_->setValue(1);
  seedSpin_->setToolTip("k-means seed (same seed, same clusters)");
  tb->addWidget(seedSpin_);
  tb->addAction(kmeansAct_);
  tb->addAction(trainAct_);
  tb->addSeparator();
  tb->addAction(undoAct_);
  tb->addAction(redoAct_);
  tb->addAction(saveAct_);
  tb->addAction(exportAct_);
  tb->addSeparator();
  tb->addWidget(new QLabel(" Colour "));
  colorCombo_ = new QComboBox;
  colorCombo_->setToolTip("Colour mode  (C: next)");
  for (render::ColorMode m : render::allColorModes())
    colorCombo_->addItem(render::colorModeLabel(m), int(m));
  connect(colorCombo_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (i < 0) return;
    const auto m = render::ColorMode(colorCombo_->itemData(i).toInt());
    if (m != mode_) setColorMode(m);
  });
  tb->addWidget(colorCombo_);
  tb->addWidget(new QLabel(" Size "));
  pointSizeSpin_ = new QDoubleSpinBox;
  pointSizeSpin_->setRange(1, 12);
  pointSizeSpin_->setSingleStep(0.5);
  pointSizeSpin_->setValue(pointSize_);
  pointSizeSpin_->setToolTip("Point size in pixels  (+ / -)");
  connect(pointSizeSpin_, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this, [this](double v) {
    pointSize_ = float(v);
    view1_->setPointSize(pointSize_);
    view2_->setPointSize(pointSize_);
    renderViews();
    saveViewToSession();
  });
  tb->addWidget(pointSizeSpin_);
  edlCheck_ = new QCheckBox("EDL");
  edlCheck_->setToolTip("Eye-dome lighting: shade points by depth, shapes read better  (L)");
  connect(edlCheck_, &QCheckBox::toggled, this, [this](bool on) {
    view1_->setEyeDomeLighting(on);
    view2_->setEyeDomeLighting(on);
    renderViews();
    saveViewToSession();
  });
  tb->addWidget(edlCheck_);
  edlCheck_->setChecked(true);  // on by default: roofs and walls read at a glance (L toggles)
  tb->addAction(frameAct_);
  tb->addAction(helpAct_);
}

void StudioWindow::buildClassButtons() {
  for (QAction* a : classActions_ + groupActions_) {
    removeAction(a);
    delete a;
  }
  classActions_.clear();
  groupActions_.clear();
  while (QLayoutItem* it = classLayout_->takeAt(0)) {
    delete it->widget();
    delete it;
  }
  if (!session_) return;
  const ClassSchema& s = session_->schema();
  auto* title = new QLabel("<b>Name the current cluster</b> (key, then the next cluster comes):");
  classLayout_->addWidget(title);
  auto* grid = new QWidget;
  auto* gl = new QGridLayout(grid);
  gl->setContentsMargins(0, 0, 0, 0);
  gl->setSpacing(3);
  for (int c = 0; c < s.size(); ++c) {
    const int code = s.ids[std::size_t(c)];
    const char h = s.hotkey(c);
    auto* a = new QAction(QString::fromStdString(s.names[std::size_t(c)]), this);
    if (h) bindKeys(a, {QKeySequence(QString(QChar(h)))});
    connect(a, &QAction::triggered, this, [this, code] { assignHotkey(code); });
    addAction(a);
    classActions_ << a;
    // Ctrl + the class key: every member of the current group (one undoable command).
    auto* g = new QAction(QString("Name the group: %1").arg(a->text()), this);
    if (h) bindKeys(g, {QKeySequence(QString("Ctrl+%1").arg(QChar(h)))});
    connect(g, &QAction::triggered, this, [this, code] { nameCurrentGroup(code); });
    addAction(g);
    groupActions_ << g;
    // Alt + the class key: every cluster still unnamed (once the changes are named, "the rest is
    // unchanged" is one decision, one undoable command).
    auto* rest = new QAction(QString("Name every unnamed cluster: %1").arg(a->text()), this);
    if (h) bindKeys(rest, {QKeySequence(QString("Alt+%1").arg(QChar(h)))});
    connect(rest, &QAction::triggered, this, [this, code] { act([&] { session_->nameUnnamed(code); }); });
    addAction(rest);
    groupActions_ << rest;
    auto* b = new QToolButton;
    b->setDefaultAction(a);
    b->setText(QString("%1   %2").arg(h ? QString(QChar(h)) : QString(" "), a->text()));
    const QColor col(QString::fromStdString(s.colour(c)));
    QPixmap swatch(14, 14);
    swatch.fill(col);
    a->setIcon(QIcon(swatch));
    b->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
    b->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
    gl->addWidget(b, c / 2, c % 2);
  }
  classLayout_->addWidget(grid);
  overlay_->setSchema(s);
}

bool StudioWindow::applySchema(const ClassSchema& schema) {
  if (!session_) return false;
  try {
    session_->setSchema(schema);
  } catch (const std::exception& e) {
    showError("Classes not changed", e.what());
    return false;
  }
  schema_ = session_->schema();
  buildClassButtons();
  recolor();
  highlight(false);
  updateActions();
  updateStatus();
  return true;
}

void StudioWindow::act(const std::function<void()>& f) {
  if (!session_) return;
  actionClock_.start();
  timing_ = true;
  quickRender_ = true;
  try {
    f();
  } catch (const std::exception& e) {
    statusBar()->showMessage(e.what(), 6000);
    lastError_ = e.what();
  } catch (...) {
    showError("Review", "unexpected error");
  }
  // An observer's failure (the table, the views) is a message, never a half-updated window.
  if (session_) {
    const std::string failed = session_->takeListenerError();
    if (!failed.empty()) showError("Display", QString::fromStdString(failed));
  }
  timing_ = false;
  quickRender_ = false;
}

void StudioWindow::assignHotkey(int classCode) {
  act([&] { session_->assignCurrentAndAdvance(classCode); });
}

void StudioWindow::updateActions() {
  const bool s = session_ != nullptr, b = busy();
  for (QAction* a : {nextAct_, prevAct_, nextUnnamedAct_, unassignAct_, frameAct_, saveAct_, schemaAct_}) a->setEnabled(s);
  for (QAction* a : classActions_ + groupActions_) a->setEnabled(s);
  for (QAction* a : {acceptAct_, acceptAllAct_, openGroupAct_, mergeAct_}) a->setEnabled(s);
  splitAct_->setEnabled(s && !b);
  refineAct_->setEnabled(s && !b);
  exportAct_->setEnabled(s && !b);
  undoAct_->setEnabled(s && session_->canUndo());
  redoAct_->setEnabled(s && session_->canRedo());
  if (s) {
    undoAct_->setStatusTip(QString::fromStdString(session_->undoText()));
    redoAct_->setStatusTip(QString::fromStdString(session_->redoText()));
    undoAct_->setToolTip(QString("Undo %1  (Ctrl+Z)").arg(QString::fromStdString(session_->undoText())));
    redoAct_->setToolTip(QString("Redo %1  (Ctrl+Shift+Z)").arg(QString::fromStdString(session_->redoText())));
  }
  openAct_->setEnabled(!b);
  openSessionAct_->setEnabled(!b);
  openClustersAct_->setEnabled(!b && pair_ != nullptr);
  kmeansAct_->setEnabled(!b && pair_ != nullptr);
  trainAct_->setEnabled(!b && pair_ != nullptr);
}

}  // namespace dc3dcd::ui
