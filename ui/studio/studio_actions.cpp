#include "studio/studio_actions.h"

#include <QAction>
#include <QFileDialog>
#include <QFileInfo>
#include <QIcon>
#include <QLabel>
#include <QMainWindow>
#include <QMenu>
#include <QMenuBar>
#include <QPixmap>
#include <QSpinBox>
#include <QToolBar>

#include "studio/export_dialog.h"
#include "studio/groups_panel.h"
#include "studio/schema_dialog.h"
#include "studio/session_controller.h"
#include "studio/shortcut_overlay.h"
#include "studio/studio_parts.h"
#include "studio/train_dialog.h"
#include "studio/view_painter.h"

namespace dc3dcd::ui {

StudioActions::StudioActions(QMainWindow* window, Parts parts) : QObject(window), window_(window), p_(parts) {
  auto act = [this](std::function<void(ReviewSession&)> f) {
    return [this, f] { p_.commands.act([&] { f(*p_.doc.session); }); };
  };
  openAct_ = make("&Open epochs…", {QKeySequence::Open}, [this] { openEpochs(); });
  openClustersAct_ = make("Open &clusters…", {QKeySequence("Ctrl+Shift+O")}, [this] { openClustersFile(); });
  openSessionAct_ = make("Open &session…", {}, [this] {
    const QString s = QFileDialog::getOpenFileName(window_, "Review session", {}, "Sessions (*.json)");
    if (!s.isEmpty()) p_.sessions.openSession(s);
  });
  kmeansAct_ = make("Run &k-means", {QKeySequence("Ctrl+K")},
                    [this] { p_.sessions.runKMeans(kSpin_->value(), quint64(seedSpin_->value())); });
  trainAct_ = make("&Train DC3DCD…", {QKeySequence("Ctrl+T")}, [this] { trainDialog(); });
  refineAct_ = make("&Refine from my names", {QKeySequence("Ctrl+R")}, [this] { p_.sessions.refineFromNames(); });
  refineAct_->setStatusTip("Fine-tune the DC3DCD network on the named clusters and review its per-point map as a second session");
  saveAct_ = make("&Save session", {QKeySequence::Save}, [this] { p_.sessions.save(); });
  exportAct_ = make("&Export change map…", {QKeySequence("Ctrl+E")}, [this] { exportDialog(); });
  undoAct_ = make("&Undo", {QKeySequence("Ctrl+Z")}, act([](ReviewSession& s) { s.undo(); }));
  redoAct_ = make("&Redo", {QKeySequence("Ctrl+Shift+Z"), QKeySequence("Ctrl+Y")}, act([](ReviewSession& s) { s.redo(); }));
  nextAct_ = make("&Next cluster", {QKeySequence(Qt::Key_N), QKeySequence(Qt::Key_Space)}, act([](ReviewSession& s) { s.next(); }));
  prevAct_ = make("&Previous cluster", {QKeySequence(Qt::Key_P), QKeySequence(Qt::Key_Backspace)},
                  act([](ReviewSession& s) { s.previous(); }));
  nextUnnamedAct_ = make("Next &unnamed cluster", {QKeySequence("Shift+N")}, act([](ReviewSession& s) { s.nextUnnamed(); }));
  unassignAct_ = make("Unassi&gn", {QKeySequence(Qt::Key_U)}, act([](ReviewSession& s) {
                        if (s.current()) s.unassign(*s.current());
                      }));
  // Coarse to fine. Enter stays inside the main window (a dialog's Enter is its OK button).
  acceptAct_ = make("&Accept the suggestion", {QKeySequence(Qt::Key_Return), QKeySequence(Qt::Key_Enter)},
                    act([](ReviewSession& s) { s.acceptCurrentSuggestionAndAdvance(); }));
  acceptAct_->setShortcutContext(Qt::WindowShortcut);
  // The end of a review: every cluster still unnamed as suggested, one undoable step.
  acceptAllAct_ = make("Accept e&very suggestion (unnamed clusters)",
                       {QKeySequence(Qt::SHIFT | Qt::Key_Return), QKeySequence(Qt::SHIFT | Qt::Key_Enter)},
                       act([this](ReviewSession& s) {
                         const std::size_t n = s.acceptAllSuggestions();
                         p_.commands.showMessage(QString("%1 clusters named as suggested (Ctrl+Z undoes it)").arg(n), 5000);
                       }));
  acceptAllAct_->setShortcutContext(Qt::WindowShortcut);
  openGroupAct_ = make("&Open / close the group", {QKeySequence(Qt::Key_O)}, act([](ReviewSession& s) {
                         const std::int32_t g = s.currentGroup();
                         if (g >= 0) s.setGroupOpen(g, !s.isGroupOpen(g));
                       }));
  splitAct_ = make("&Split the cluster in two", {QKeySequence(Qt::Key_S)}, [this] { p_.groups.splitCurrent(2); });
  mergeAct_ = make("&Merge the selected groups", {QKeySequence(Qt::Key_M)}, [this] { p_.groups.mergeSelectedGroups(); });
  frameAct_ = make("&Frame cluster", {QKeySequence(Qt::Key_F)}, [this] {
    p_.painter.frameCurrent();
    p_.painter.render();
  });
  colorAct_ = make("Next &colour mode", {QKeySequence(Qt::Key_C)}, [this] { p_.painter.nextMode(); });
  helpAct_ = make("&Keyboard shortcuts", {QKeySequence(Qt::Key_Question), QKeySequence(Qt::Key_F1)}, [this] { toggleOverlay(); });
  make("Bigger points", {QKeySequence(Qt::Key_Plus), QKeySequence(Qt::Key_Equal)}, [this] { p_.painter.changePointSize(+1); });
  make("Smaller points", {QKeySequence(Qt::Key_Minus)}, [this] { p_.painter.changePointSize(-1); });
  make("Eye-dome lighting", {QKeySequence(Qt::Key_L)}, [this] { p_.painter.toggleEyeDomeLighting(); });
  make("Close overlay", {QKeySequence(Qt::Key_Escape)}, [this] { p_.overlay.hide(); });
  buildMenus();
  buildToolbar();
}

QAction* StudioActions::make(const QString& text, const QList<QKeySequence>& keys, std::function<void()> slot) {
  auto* a = new QAction(text, window_);
  bindKeys(a, keys);
  connect(a, &QAction::triggered, this, std::move(slot));
  window_->addAction(a);  // active even when no menu or toolbar shows it
  return a;
}

void StudioActions::openEpochs() {
  const QString filter = "Point clouds (*.las *.laz *.ply *.xyz *.txt *.csv *.pts *.asc);;All files (*)";
  const QString e1 = QFileDialog::getOpenFileName(window_, "Epoch 1", {}, filter);
  if (e1.isEmpty()) return;
  const QString e2 = QFileDialog::getOpenFileName(window_, "Epoch 2", QFileInfo(e1).path(), filter);
  if (e2.isEmpty()) return;
  const QString cl = QFileDialog::getOpenFileName(window_, "Clusters (cancel: run k-means later)", QFileInfo(e2).path(),
                                                  "Clusters (*.las *.laz *.ply *.txt *.xyz);;All files (*)");
  p_.sessions.open(e1, e2, cl);
}

void StudioActions::openClustersFile() {
  const QString from = p_.doc.pair ? QFileInfo(QString::fromStdString(p_.doc.pair->path2)).path() : QString();
  const QString cl = QFileDialog::getOpenFileName(window_, "Clusters: a cloud with cluster_id or one id per line", from,
                                                  "Clusters (*.las *.laz *.ply *.txt *.xyz);;All files (*)");
  if (!cl.isEmpty()) p_.sessions.openClusters(cl);
}

void StudioActions::trainDialog() {
  if (!p_.doc.pair) return;
  QStringList labels;
  if (p_.doc.pair->pair->epoch2().has(attr::ChangeLabel)) labels << QString::fromStdString(attr::ChangeLabel);
  TrainDialog dlg(p_.sessions.nextTrainRequest(), labels, window_);
  if (dlg.exec() == QDialog::Accepted) p_.sessions.train(dlg.request());
}

void StudioActions::exportDialog() {
  const ReviewSession* s = p_.doc.session.get();
  if (!s || !p_.doc.pair) return;
  int unnamed = 0;
  for (auto id : s->reviewOrder()) unnamed += s->classOf(id) == kUnassigned;
  const QString def = baseOf(QFileInfo(QString::fromStdString(p_.doc.pair->path2)).absoluteFilePath()) + ".change_map.las";
  ExportDialog dlg(def, unnamed, p_.doc.pair->pair->epoch2().has(attr::ChangeLabel), window_);
  if (dlg.exec() == QDialog::Accepted) p_.sessions.startExport(dlg.request());
}

void StudioActions::editClasses() {
  if (!p_.doc.session) return;
  SchemaDialog dlg(p_.doc.session->schema(), window_);
  if (dlg.exec() == QDialog::Accepted) p_.applySchema(dlg.schema());
}

void StudioActions::toggleOverlay() {
  ShortcutOverlay& o = p_.overlay;
  o.setVisible(!o.isVisible());
  if (!o.isVisible()) return;
  o.adjustSize();
  o.centreInParent();
  o.raise();
}

void StudioActions::buildMenus() {
  // Short toolbar labels (menus keep the long ones).
  openAct_->setIconText("Open…");
  openClustersAct_->setIconText("Clusters…");
  kmeansAct_->setIconText("k-means");
  trainAct_->setIconText("Train…");
  saveAct_->setIconText("Save");
  exportAct_->setIconText("Export…");
  frameAct_->setIconText("Frame");
  helpAct_->setIconText("Keys ?");
  QMenuBar* bar = window_->menuBar();
  QMenu* file = bar->addMenu("&File");
  for (QAction* a : {openAct_, openClustersAct_, openSessionAct_}) file->addAction(a);
  file->addSeparator();
  file->addAction(kmeansAct_);
  file->addAction(trainAct_);
  p_.sessions.setRecentMenu(file->addMenu("Open &recent"));
  file->addSeparator();
  file->addAction(saveAct_);
  file->addAction(exportAct_);
  file->addSeparator();
  file->addAction("&Quit", window_, &QWidget::close, QKeySequence::Quit);
  QMenu* review = bar->addMenu("&Review");
  for (QAction* a : {undoAct_, redoAct_, nextAct_, prevAct_, nextUnnamedAct_, unassignAct_, frameAct_}) review->addAction(a);
  review->addSeparator();
  for (QAction* a : {acceptAct_, acceptAllAct_, openGroupAct_, splitAct_, mergeAct_}) review->addAction(a);
  review->addSeparator();
  review->addAction(refineAct_);
  review->addSeparator();
  schemaAct_ = review->addAction("Edit &classes…", this, [this] { editClasses(); });
  QMenu* view = bar->addMenu("&View");
  view->addAction(colorAct_);
  view->addAction(helpAct_);
  bar->addMenu("&Help")->addAction(helpAct_);
}

void StudioActions::buildToolbar() {
  QToolBar* tb = window_->addToolBar("Main");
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
  for (QAction* a : {undoAct_, redoAct_, saveAct_, exportAct_}) tb->addAction(a);
  tb->addSeparator();
  p_.painter.addControls(tb);
  tb->addAction(frameAct_);
  tb->addAction(helpAct_);
}

QList<QAction*> StudioActions::rebuildClassActions() {
  for (QAction* a : classActions_ + groupActions_) {
    window_->removeAction(a);
    delete a;
  }
  classActions_.clear();
  groupActions_.clear();
  if (!p_.doc.session) return {};
  const ClassSchema& s = p_.doc.session->schema();
  for (int c = 0; c < s.size(); ++c) {
    const int code = s.ids[std::size_t(c)];
    const char h = s.hotkey(c);
    const QString name = QString::fromStdString(s.names[std::size_t(c)]);
    auto key = [h](const QString& modifier) { return QList<QKeySequence>{QKeySequence(modifier + QChar(h))}; };
    QAction* a = make(name, h ? key("") : QList<QKeySequence>{}, [this, code] { assignHotkey(code); });
    QPixmap swatch(14, 14);
    swatch.fill(QColor(QString::fromStdString(s.colour(c))));
    a->setIcon(QIcon(swatch));
    classActions_ << a;
    // Ctrl + the class key: every member of the current group (one undoable command).
    groupActions_ << make(QString("Name the group: %1").arg(name), h ? key("Ctrl+") : QList<QKeySequence>{},
                          [this, code] { p_.groups.nameCurrentGroup(code); });
    // Alt + the class key: every cluster still unnamed (once the changes are named, "the rest is
    // unchanged" is one decision, one undoable command).
    groupActions_ << make(QString("Name every unnamed cluster: %1").arg(name), h ? key("Alt+") : QList<QKeySequence>{},
                          [this, code] { p_.commands.act([&] { p_.doc.session->nameUnnamed(code); }); });
  }
  p_.overlay.setSchema(s);
  return classActions_;
}

void StudioActions::assignHotkey(int classCode) {
  p_.commands.act([&] { p_.doc.session->assignCurrentAndAdvance(classCode); });
}

void StudioActions::update(bool b) {
  const ReviewSession* session = p_.doc.session.get();
  const bool s = session != nullptr, pair = p_.doc.pair != nullptr;
  for (QAction* a : {nextAct_, prevAct_, nextUnnamedAct_, unassignAct_, frameAct_, saveAct_, schemaAct_}) a->setEnabled(s);
  for (QAction* a : classActions_ + groupActions_) a->setEnabled(s);
  for (QAction* a : {acceptAct_, acceptAllAct_, openGroupAct_, mergeAct_}) a->setEnabled(s);
  splitAct_->setEnabled(s && !b);
  refineAct_->setEnabled(s && !b);
  exportAct_->setEnabled(s && !b);
  undoAct_->setEnabled(s && session->canUndo());
  redoAct_->setEnabled(s && session->canRedo());
  if (s) {
    undoAct_->setStatusTip(QString::fromStdString(session->undoText()));
    redoAct_->setStatusTip(QString::fromStdString(session->redoText()));
    undoAct_->setToolTip(QString("Undo %1  (Ctrl+Z)").arg(QString::fromStdString(session->undoText())));
    redoAct_->setToolTip(QString("Redo %1  (Ctrl+Shift+Z)").arg(QString::fromStdString(session->redoText())));
  }
  openAct_->setEnabled(!b);
  openSessionAct_->setEnabled(!b);
  for (QAction* a : {openClustersAct_, kmeansAct_, trainAct_}) a->setEnabled(!b && pair);
}

}  // namespace dc3dcd::ui
