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
#include <QtConcurrent/QtConcurrentRun>

#include <vtkCamera.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>

#include <filesystem>
#include <map>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "common/error.h"
#include "review/class_map_clusters.h"
#include "review/session_files.h"
#include "review/work_folder.h"
#include "studio/cluster_table_model.h"
#include "studio/export_dialog.h"
#include "studio/group_tree_model.h"
#include "studio/schema_dialog.h"
#include "studio/train_dialog.h"
#include "views/cloud_view.h"
#include "views/training_curves.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::ui {

namespace fs = std::filesystem;

// ---- The '?' overlay: every shortcut on one translucent card over the views ---------------------
class ShortcutOverlay : public QWidget {
 public:
  explicit ShortcutOverlay(QWidget* parent) : QWidget(parent) {
    setAttribute(Qt::WA_StyledBackground, true);
    setStyleSheet("background-color: rgba(15, 17, 22, 225); color: #eee; border-radius: 10px;");
    auto* l = new QVBoxLayout(this);
    label_ = new QLabel(this);
    label_->setTextFormat(Qt::RichText);
    label_->setStyleSheet("background: transparent; font-size: 14px;");
    l->addWidget(label_);
    hide();
  }
  void setSchema(const ClassSchema& schema) {
    QString classes;
    for (int c = 0; c < schema.size(); ++c) {
      const char h = schema.hotkey(c);
      classes += QString("<tr><td><b>%1</b></td><td><span style='color:%2'>■</span> %3</td></tr>")
                     .arg(h ? QString(QChar(h)) : QString("—"), QString::fromStdString(schema.colour(c)),
                          QString::fromStdString(schema.names[std::size_t(c)]).toHtmlEscaped());
    }
    label_->setText(
        "<h3>Keyboard (works wherever the focus is)</h3><table cellspacing=6>"
        "<tr><td colspan=2><i>Name the current cluster, then go to the next one:</i></td></tr>" + classes +
        "<tr><td><b>N</b>, <b>Space</b></td><td>next cluster</td></tr>"
        "<tr><td><b>P</b>, <b>Backspace</b></td><td>previous cluster</td></tr>"
        "<tr><td><b>Shift+N</b></td><td>next unnamed cluster</td></tr>"
        "<tr><td><b>U</b></td><td>unassign the current cluster</td></tr>"
        "<tr><td><b>Ctrl</b>+class key</td><td>name every cluster of the current group (Groups tab)</td></tr>"
        "<tr><td><b>Alt</b>+class key</td><td>name every cluster still unnamed (\"the rest is unchanged\")</td></tr>"
        "<tr><td><b>Enter</b></td><td>accept the suggestion (group or cluster), then the next</td></tr>"
        "<tr><td><b>Shift+Enter</b></td><td>accept every suggestion (the clusters still unnamed; one undo)</td></tr>"
        "<tr><td><b>O</b> / <b>S</b> / <b>M</b></td><td>open the group / split the cluster in two / merge the selected groups</td></tr>"
        "<tr><td><b>Ctrl+Z</b> / <b>Ctrl+Shift+Z</b></td><td>undo / redo (every label action)</td></tr>"
        "<tr><td><b>F</b></td><td>frame the current cluster</td></tr>"
        "<tr><td><b>C</b></td><td>next colour mode</td></tr>"
        "<tr><td><b>+</b> / <b>-</b></td><td>bigger / smaller points</td></tr>"
        "<tr><td><b>L</b></td><td>eye-dome lighting on / off</td></tr>"
        "<tr><td><b>Ctrl+S</b></td><td>save the session (it also saves after every action)</td></tr>"
        "<tr><td><b>Ctrl+E</b></td><td>export the change map</td></tr>"
        "<tr><td><b>Ctrl+R</b></td><td>refine from my names: the network learns them, a second session shows its map</td></tr>"
        "<tr><td><b>Ctrl+O</b></td><td>open two epochs</td></tr>"
        "<tr><td><b>?</b>, <b>F1</b>, <b>Esc</b></td><td>show / hide this card</td></tr>"
        "<tr><td colspan=2><i>Mouse: left drag orbit (Z up), middle / Shift+left pan, wheel / right drag zoom.<br>"
        "Both views share one camera.</i></td></tr></table>");
    adjustSize();
  }

 private:
  QLabel* label_;
};

namespace {

// The worker and the OpenMP threads it starts run at a lower priority (nice 10; Linux threads
// inherit it), so a busy machine starves the job, not the event loop.
void lowerWorkerPriority() {
#ifdef __linux__
  setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
#endif
}

QString baseOf(const QString& path) {
  const QFileInfo fi(path);
  return fi.dir().filePath(fi.completeBaseName());
}

QString keyText(const QKeySequence& k) { return k.toString(QKeySequence::NativeText); }

// Sets the action's shortcuts (application-wide) and puts them in its tooltip.
void bindKeys(QAction* a, const QList<QKeySequence>& keys) {
  a->setShortcuts(keys);
  a->setShortcutContext(Qt::ApplicationShortcut);
  QStringList names;
  for (const auto& k : keys) names << keyText(k);
  a->setToolTip(QString("%1  (%2)").arg(a->text().remove('&'), names.join(", ")));
}

std::vector<render::ClassStyle> stylesOf(const ClassSchema& schema) {
  std::vector<render::ClassStyle> out;
  for (int c = 0; c < schema.size(); ++c) {
    const QColor col(QString::fromStdString(schema.colour(c)));
    out.push_back({schema.ids[std::size_t(c)], schema.names[std::size_t(c)],
                   {std::uint8_t(col.red()), std::uint8_t(col.green()), std::uint8_t(col.blue())}});
  }
  return out;
}

// A new session's inputs: the loaded pair (as registered) and its clusters file's cluster_id.
ReviewInputs inputsOf(const LoadedPair& pair, const std::string& clusters) {
  ReviewInputs in;
  in.epoch1 = pair.path1;
  in.epoch2 = pair.path2;
  in.clusters = clusters;
  in.registration = pair.registration;
  return in;
}

}  // namespace

// ---- Construction ------------------------------------------------------------------------------

StudioWindow::StudioWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("dc3dcd studio");
  setAcceptDrops(true);
  progress_ = new QtProgress(this);
  watcher_ = new QFutureWatcher<JobResult>(this);
  connect(watcher_, &QFutureWatcher<JobResult>::finished, this, &StudioWindow::jobDone);
  buildUi();
  buildActions();
  updateActions();
  updateStatus();
  // Most of the screen: two 3-D views and a table want room.
  if (const QScreen* screen = QGuiApplication::primaryScreen()) {
    const QRect a = screen->availableGeometry();
    resize(std::max(900, int(a.width() * 0.96)), std::max(600, int(a.height() * 0.94)));
  } else {
    resize(1500, 900);
  }
}

StudioWindow::~StudioWindow() {
  if (watcher_->isRunning()) {
    progress_->cancel();
    watcher_->waitForFinished();
  }
  // Both models forget the session before it goes: QWidget's destructor, which runs after the
  // members are gone, hides the views, and a tree view asks its model for size hints while hiding.
  model_->setSession(nullptr);
  groupModel_->setSession(nullptr);
  if (session_ && sessionToken_) session_->removeListener(sessionToken_);
}

void StudioWindow::buildUi() {
  view1_ = new CloudView("Epoch 1");
  view2_ = new CloudView("Epoch 2");
  view2_->setCamera(view1_->renderer()->GetActiveCamera());  // one camera, two views
  connect(view1_, &CloudView::cameraInteracted, view2_, &CloudView::renderNow);
  connect(view2_, &CloudView::cameraInteracted, view1_, &CloudView::renderNow);
  // Big clouds: both views draw their previews while the mouse moves the shared camera.
  for (CloudView* v : {view1_, view2_}) {
    connect(v, &CloudView::interactionStarted, this, [this] { setPreview(true); });
    connect(v, &CloudView::interactionEnded, this, [this] {
      setPreview(false);
      renderViews();
    });
  }
  settleTimer_ = new QTimer(this);
  settleTimer_->setSingleShot(true);
  settleTimer_->setInterval(300);
  connect(settleTimer_, &QTimer::timeout, this, [this] {
    setPreview(false);
    renderViews();
  });
  auto* views = new QSplitter(Qt::Horizontal);
  views->addWidget(view1_);
  views->addWidget(view2_);
  views->setChildrenCollapsible(false);
  setCentralWidget(views);
  overlay_ = new ShortcutOverlay(views);

  // Right: cluster table + class buttons.
  auto* dock = new QDockWidget("Clusters", this);
  dock->setObjectName("clusters");
  dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  auto* side = new QWidget;
  auto* sl = new QVBoxLayout(side);
  sl->setContentsMargins(4, 4, 4, 4);
  clusterLabel_ = new QLabel("Open two epochs (Ctrl+O) or drop them here.");
  clusterLabel_->setWordWrap(true);
  clusterLabel_->setStyleSheet("font-size: 13px; padding: 4px;");
  sl->addWidget(clusterLabel_);
  model_ = new ClusterTableModel(this);
  proxy_ = new QSortFilterProxyModel(this);
  proxy_->setSourceModel(model_);
  proxy_->setSortRole(ClusterTableModel::SortRole);
  table_ = new QTableView;
  table_->setModel(proxy_);
  table_->setSortingEnabled(true);
  table_->sortByColumn(ClusterTableModel::Position, Qt::AscendingOrder);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->hide();
  table_->verticalHeader()->setDefaultSectionSize(22);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setSectionResizeMode(ClusterTableModel::Class, QHeaderView::Stretch);
  table_->horizontalHeader()->setHighlightSections(false);
  table_->setAlternatingRowColors(true);
  table_->setToolTip("Click a row to review that cluster; click a header to sort");
  tabs_ = new QTabWidget;
  tabs_->addTab(table_, "Clusters");
  auto* groupsPage = new QWidget;
  auto* gl = new QVBoxLayout(groupsPage);
  gl->setContentsMargins(0, 4, 0, 0);
  buildGroupsTab(gl);
  tabs_->addTab(groupsPage, "Groups");
  sl->addWidget(tabs_, 1);
  connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this, [this](const QModelIndex& idx) {
    if (idx.isValid()) followRow(proxy_->data(idx, ClusterTableModel::ClusterIdRole).toInt());
  });
  connect(model_, &ClusterTableModel::currentClusterChanged, this, [this](int id) {
    const QModelIndex src = model_->index(model_->rowOf(id), 0);
    const QModelIndex idx = proxy_->mapFromSource(src);
    if (!idx.isValid()) return;
    QSignalBlocker block(table_->selectionModel());
    table_->selectionModel()->setCurrentIndex(idx, QItemSelectionModel::ClearAndSelect | QItemSelectionModel::Rows);
    table_->scrollTo(idx);
  });
  classPanel_ = new QWidget;
  classLayout_ = new QVBoxLayout(classPanel_);
  classLayout_->setContentsMargins(0, 0, 0, 0);
  classLayout_->setSpacing(2);
  sl->addWidget(classPanel_);
  dock->setWidget(side);
  dock->setMinimumWidth(520);
  addDockWidget(Qt::RightDockWidgetArea, dock);

  // Status bar: progress line, job progress, cancel.
  progressLabel_ = new QLabel;
  progressLabel_->setStyleSheet("font-weight: bold; padding: 0 8px;");
  jobLabel_ = new QLabel;
  jobBar_ = new QProgressBar;
  jobBar_->setRange(0, 1000);
  jobBar_->setMaximumWidth(260);
  jobBar_->setTextVisible(true);
  cancelButton_ = new QPushButton("Cancel");
  cancelButton_->setToolTip("Stop the running job (nothing is half-written)");
  connect(cancelButton_, &QPushButton::clicked, this, &StudioWindow::cancelJob);
  statusBar()->addWidget(progressLabel_, 1);
  statusBar()->addPermanentWidget(jobLabel_);
  statusBar()->addPermanentWidget(jobBar_);
  statusBar()->addPermanentWidget(cancelButton_);
  jobBar_->hide();
  cancelButton_->hide();
  connect(progress_, &QtProgress::progressed, this, [this](double f, const QString& m) {
    // QProgressBar::setValue repaints at once, and in a window of OpenGL views every paint
    // composes the whole window (~20 ms on llvmpipe): with its updates held, the bar's and the
    // label's changes reach the screen in one composition, on the next pass of the event loop.
    jobBar_->setUpdatesEnabled(false);
    jobBar_->setValue(int(1000 * std::clamp(f, 0.0, 1.0)));
    jobBar_->setFormat(QString("%1 %p%").arg(jobTitle_));
    jobBar_->setUpdatesEnabled(true);  // schedules the bar's paint
    jobLabel_->setText(jobText());
  });

  // Bottom: the training curves, shown when a training starts.
  trainDock_ = new QDockWidget("Training", this);
  trainDock_->setObjectName("training");
  trainDock_->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                          QDockWidget::DockWidgetClosable);
  curves_ = new TrainingCurves;
  curves_->setMinimumHeight(260);
  trainDock_->setWidget(curves_);
  addDockWidget(Qt::BottomDockWidgetArea, trainDock_);
  trainDock_->hide();
}

void StudioWindow::buildGroupsTab(QVBoxLayout* layout) {
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel("Order"));
  orderCombo_ = new QComboBox;
  orderCombo_->addItem("biggest first", int(ReviewOrder::BiggestFirst));
  orderCombo_->addItem("least confident first", int(ReviewOrder::LeastConfidentFirst));
  orderCombo_->addItem("most unexplained first", int(ReviewOrder::MostUnexplainedFirst));
  orderCombo_->setToolTip("Review order of the clusters and groups (saved in the session)");
  connect(orderCombo_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (!session_ || i < 0) return;
    act([&] { session_->setReviewOrder(ReviewOrder(orderCombo_->itemData(i).toInt())); });
  });
  row->addWidget(orderCombo_, 1);
  row->addWidget(new QLabel("Groups"));
  groupSpin_ = new QSpinBox;
  // 0: the tree chooses (the coarsest cut whose groups are homogeneous): with it, the simulated
  // analyst reaches the K = 1000 oracle in 50 decisions (bench_simulated_analyst), 50 groups 66-87 %.
  groupSpin_->setRange(kGroupsFromData, 5000);
  groupSpin_->setSpecialValueText("from the data");
  groupSpin_->setValue(kGroupsFromData);
  groupSpin_->setToolTip("Cut the tree of clusters (Ward on their statistics) into this many groups; "
                         "\"from the data\": the coarsest cut whose groups are homogeneous");
  row->addWidget(groupSpin_);
  auto* cut = new QPushButton("Group");
  cut->setToolTip("Group similar clusters: name a whole group with one key (Ctrl+class key)");
  connect(cut, &QPushButton::clicked, this, [this] { groupClusters(groupSpin_->value()); });
  row->addWidget(cut);
  layout->addLayout(row);
  groupModel_ = new GroupTreeModel(this);
  tree_ = new QTreeView;
  tree_->setModel(groupModel_);
  tree_->setSelectionBehavior(QAbstractItemView::SelectRows);
  tree_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  tree_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  tree_->setUniformRowHeights(true);
  tree_->setAlternatingRowColors(true);
  tree_->header()->setStretchLastSection(true);
  tree_->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
  tree_->setToolTip("Ctrl+class key names the whole group, Enter accepts the suggestion, O opens a group, "
                    "S splits the current cluster, M merges the selected groups");
  layout->addWidget(tree_, 1);
  connect(tree_->selectionModel(), &QItemSelectionModel::currentRowChanged, this, [this](const QModelIndex& idx) {
    if (idx.isValid()) followRow(groupModel_->data(idx, GroupTreeModel::ClusterIdRole).toInt());
  });
  auto openState = [this](const QModelIndex& idx, bool open) {
    if (!session_ || !idx.isValid() || idx.parent().isValid()) return;
    const int g = groupModel_->data(idx, GroupTreeModel::GroupIdRole).toInt();
    if (session_->isGroupOpen(g) != open) act([&] { session_->setGroupOpen(g, open); });
  };
  connect(tree_, &QTreeView::expanded, this, [openState](const QModelIndex& i) { openState(i, true); });
  connect(tree_, &QTreeView::collapsed, this, [openState](const QModelIndex& i) { openState(i, false); });
}

void StudioWindow::refreshGroupTree(bool reset) {
  if (!groupModel_) return;
  QSignalBlocker block(tree_->selectionModel());
  if (reset) groupModel_->refresh();
  if (!session_) return;
  if (reset) {
    QSignalBlocker b(tree_);
    for (const ReviewGroup& g : session_->groups())
      if (session_->isGroupOpen(g.id)) tree_->expand(groupModel_->indexOfGroup(g.id));
  }
  if (session_->current()) {
    const QModelIndex idx = groupModel_->indexOfCluster(*session_->current());
    if (idx.isValid()) {
      tree_->selectionModel()->setCurrentIndex(idx, QItemSelectionModel::ClearAndSelect | QItemSelectionModel::Rows);
      tree_->scrollTo(idx);
    }
  }
  const int i = orderCombo_->findData(int(session_->reviewOrderKind()));
  QSignalBlocker b(orderCombo_);
  if (i >= 0) orderCombo_->setCurrentIndex(i);
}

// A row chosen in the table or the tree: its cluster becomes the current one (once, not again
// when the table follows the cursor back).
void StudioWindow::followRow(int clusterId) {
  if (!session_ || (session_->current() && *session_->current() == clusterId)) return;
  act([&] { session_->setCurrent(clusterId); });
}

void StudioWindow::groupClusters(int groups) {
  if (!session_) return;
  act([&] {
    if (session_->hasTree()) session_->setGroupCount(groups);
    else session_->buildTree(nullptr, groups);
  });
  refreshGroupTree();
  tabs_->setCurrentIndex(1);
}

void StudioWindow::nameCurrentGroup(int classCode) {
  act([&] {
    const std::int32_t g = session_->currentGroup();
    if (g >= 0) session_->nameGroup(g, classCode);
  });
}

void StudioWindow::mergeSelectedGroups() {
  if (!session_) return;
  std::vector<std::int32_t> groups;
  for (const QModelIndex& idx : tree_->selectionModel()->selectedRows()) {
    const int g = groupModel_->data(idx, GroupTreeModel::GroupIdRole).toInt();
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  if (groups.size() < 2) {
    statusBar()->showMessage("Select two groups or more in the Groups tab (Ctrl+click), then M", 5000);
    return;
  }
  // Each merge keeps the smaller id: merge into the running result.
  act([&] {
    std::int32_t into = groups[0];
    for (std::size_t i = 1; i < groups.size(); ++i) {
      session_->mergeGroups(into, groups[i]);
      into = std::min(into, groups[i]);
    }
  });
}

void StudioWindow::splitCurrent(int parts) {
  if (!session_ || !session_->current() || !pair_ || !clusters_) return;
  SplitRequest request;
  request.sources = {*session_->current()};
  request.parts = parts;
  request.seed = 1;
  request.firstNewId = session_->nextClusterId();
  auto pair = pair_->pair;
  auto ids = std::make_shared<const std::vector<std::int32_t>>(clusters_->clusterOfPoint);
  ReviewSession* expected = session_.get();
  startJob(QString("Split cluster %1").arg(request.sources[0]), [this, pair, ids, request, expected](Progress& p) -> Apply {
    auto plan = std::make_shared<ClusterSplit>(planSplit(*pair, *ids, request, {}, p));
    return [this, plan, expected] {
      if (session_.get() != expected) return;  // another session opened meanwhile
      act([&] { session_->split(*plan); });
    };
  });
}

void StudioWindow::applySplitsToPoints() {
  if (!session_ || !clusters_ || !pair_) return;
  if (!baseIds_) {
    if (session_->splits().empty()) return;
    baseIds_ = std::make_shared<const std::vector<std::int32_t>>(clusters_->clusterOfPoint);
  }
  clusters_->clusterOfPoint = session_->refinedClusterIds(*pair_->pair, *baseIds_);
  mapClustersToEpoch1();
}

void StudioWindow::mapClustersToEpoch1() {
  clusterOf1_.clear();
  if (!clusters_ || !pair_) return;
  const auto& under = pair_->epoch2Under1;
  clusterOf1_.resize(under.size());
  for (std::size_t i = 0; i < under.size(); ++i)
    clusterOf1_[i] = under[i] >= 0 ? clusters_->clusterOfPoint[std::size_t(under[i])] : -1;
}

QString StudioWindow::jobText() const {
  if (!busy()) return jobLabel_->text();
  const QString phase = QString::fromStdString(progress_->lastMessage());
  const double f = progress_->lastFraction();
  const double elapsed = jobClock_.elapsed() / 1000.0;
  // The time left from the pace so far, once there is a pace to speak of.
  if (f < 0.02 || elapsed < 3.0) return phase;
  const int left = int(std::lround(elapsed * (1.0 - f) / f));
  const QString eta = left >= 120 ? QString("%1 min left").arg((left + 30) / 60)
                      : left >= 60 ? QString("1 min %1 s left").arg(left - 60)
                                   : QString("%1 s left").arg(left);
  return phase + " — " + eta;
}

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
      overlay_->move((overlay_->parentWidget()->width() - overlay_->width()) / 2,
                     (overlay_->parentWidget()->height() - overlay_->height()) / 2);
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

// ---- Jobs --------------------------------------------------------------------------------------

bool StudioWindow::busy() const { return watcher_->isRunning(); }

void StudioWindow::startJob(const QString& title, std::function<Apply(Progress&)> work) {
  if (busy()) {
    showError("Busy", "Wait for \"" + jobTitle_ + "\" to finish or cancel it.");
    return;
  }
  jobTitle_ = title;
  progress_->reset();
  jobBar_->setValue(0);
  jobBar_->setFormat(title + " %p%");
  jobLabel_->setText(title + "…");
  jobBar_->show();
  cancelButton_->show();
  jobClock_.start();
  QtProgress* progress = progress_;
  watcher_->setFuture(QtConcurrent::run([work = std::move(work), progress]() -> JobResult {
    lowerWorkerPriority();
    JobResult r;
    try {
      r.apply = work(*progress);
    } catch (const Cancelled&) {
      r.cancelled = true;
    } catch (const std::bad_alloc&) {
      r.error = "out of memory";
    } catch (const std::exception& e) {
      r.error = QString::fromUtf8(e.what());
    } catch (...) {
      r.error = "unexpected error";
    }
    return r;
  }));
  updateActions();
}

void StudioWindow::jobDone() {
  emit jobResultArrived();
  JobResult r = watcher_->result();
  jobBar_->hide();
  cancelButton_->hide();
  const double s = jobClock_.elapsed() / 1000.0;
  bool ok = false;
  QString message;
  if (r.cancelled) {
    message = jobTitle_ + ": cancelled";
    jobLabel_->setText(message);
  } else if (!r.error.isEmpty()) {
    message = r.error;
    jobLabel_->setText(jobTitle_ + ": failed");
    showError(jobTitle_ + " failed", r.error);
  } else {
    try {
      QElapsedTimer applyClock;
      applyClock.start();
      if (r.apply) r.apply();
      lastApplyMs_ = applyClock.nsecsElapsed() / 1e6;
      ok = true;
      message = QString("%1: done in %2 s").arg(jobTitle_).arg(s, 0, 'f', 1);
      jobLabel_->setText(message);
    } catch (const std::exception& e) {
      message = e.what();
      showError(jobTitle_ + " failed", message);
    }
  }
  updateActions();
  updateStatus();
  emit jobFinished(ok, message);
}

void StudioWindow::cancelJob() { progress_->cancel(); }

void StudioWindow::open(const QString& epoch1, const QString& epoch2, const QString& clusters, const QString& session) {
  const std::string e1 = epoch1.toStdString(), e2 = epoch2.toStdString(), cl = clusters.toStdString(),
                    sp = session.toStdString();
  const ClassSchema schema = schema_;
  const std::string registration = registration_;
  startJob("Loading", [this, e1, e2, cl, sp, schema, registration](Progress& p) -> Apply {
    std::unique_ptr<ReviewSession> s;
    std::string sessionPath;
    if (!cl.empty()) {
      SessionChoice choice = chooseSession(sp, e2, cl);
      sessionPath = choice.path;
      if (choice.existing) s = std::make_unique<ReviewSession>(std::move(*choice.existing));
    }
    SubProgress pairP(p, 0.0, cl.empty() ? 1.0 : 0.7);
    // A resumed session registers as it was reviewed; a new one as the window is set (--register).
    auto pair = std::make_shared<LoadedPair>(loadPairJob(e1, e2, pairP, s ? s->inputs().registration : registration));
    std::shared_ptr<LoadedClusters> clusters;
    if (!cl.empty()) {
      SubProgress clP(p, 0.7, 1.0);
      if (s) {  // resume: the ids again (checked), the table from the session
        // The clusters asked for (they must be those the session was made on), else the session's.
        clusters = std::make_shared<LoadedClusters>(
            resumedClusters(*s, readPerPointValues(cl, s->inputs().clustersAttribute), pair->pair->epoch2().size(), cl));
      } else {
        clusters = std::make_shared<LoadedClusters>(loadClustersJob(*pair, cl, clP));
        const ReviewInputs in = inputsOf(*pair, cl);
        s = std::make_unique<ReviewSession>(ReviewSession::create(in, schema, clusters->stats, sessionPath));
      }
    }
    auto shared = std::make_shared<std::unique_ptr<ReviewSession>>(std::move(s));
    return [this, pair, clusters, shared] {
      // Moved, not copied: the per-point vectors are 10 M long (the apply runs once).
      installData(std::move(*pair), clusters ? std::optional<LoadedClusters>(std::move(*clusters)) : std::nullopt,
                  std::move(*shared));
    };
  });
}

void StudioWindow::openSession(const QString& sessionPath) {
  const std::string sp = sessionPath.toStdString();
  startJob("Resuming", [this, sp](Progress& p) -> Apply {
    auto s = std::make_shared<std::unique_ptr<ReviewSession>>(std::make_unique<ReviewSession>(ReviewSession::load(sp)));
    const ReviewInputs in = locatedInputs(**s);  // as apply-mapping and refine find them
    SubProgress pairP(p, 0.0, 0.9);
    auto pair = std::make_shared<LoadedPair>(loadPairJob(in.epoch1, in.epoch2, pairP, in.registration));
    auto c = std::make_shared<LoadedClusters>(
        resumedClusters(**s, readPerPointValues(in.clusters, in.clustersAttribute), pair->pair->epoch2().size(), in.clusters));
    return [this, pair, c, s] { installData(std::move(*pair), std::move(*c), std::move(*s)); };
  });
}

void StudioWindow::openClusters(const QString& clustersPath) {
  if (!pair_) {
    showError("No epochs", "Open two epochs first (Ctrl+O).");
    return;
  }
  const std::string cl = clustersPath.toStdString();
  std::shared_ptr<const LoadedPair> pair = pair_;
  const ClassSchema schema = schema_;
  startJob("Clusters", [this, pair, cl, schema](Progress& p) -> Apply {
    SessionChoice choice = chooseSession("", pair->path2, cl);
    auto clusters = std::make_shared<LoadedClusters>(loadClustersJob(*pair, cl, p));
    std::unique_ptr<ReviewSession> s;
    if (choice.existing) {
      s = std::make_unique<ReviewSession>(std::move(*choice.existing));
      *clusters = resumedClusters(*s, clusters->clusterOfPoint, pair->pair->epoch2().size(), cl);
    } else {
      s = std::make_unique<ReviewSession>(ReviewSession::create(
          inputsOf(*pair, cl), schema, clusters->stats, choice.path));
    }
    auto shared = std::make_shared<std::unique_ptr<ReviewSession>>(std::move(s));
    return [this, clusters, shared] { installData(std::nullopt, *clusters, std::move(*shared)); };
  });
}

void StudioWindow::runKMeans(int k, quint64 seed) {
  if (!pair_) {
    showError("No epochs", "Open two epochs first (Ctrl+O).");
    return;
  }
  std::shared_ptr<const LoadedPair> pair = pair_;
  const ClassSchema schema = schema_;
  startJob(QString("k-means K=%1").arg(k), [this, pair, k, seed, schema](Progress& p) -> Apply {
    auto clusters = std::make_shared<LoadedClusters>(kmeansJob(*pair, k, seed, p));
    // The ids go to a file in the pair's work folder, so the session can be resumed later.
    const fs::path e2(pair->path2), folder(workFolderFor(pair->path2));
    const std::string tag = e2.stem().string() + ".kmeans-k" + std::to_string(k) + "-s" + std::to_string(seed);
    const std::string idsPath = (folder / (tag + ".txt")).string();
    const std::string sessionPath = (folder / (tag + ".session.json")).string();
    writePerPointValues(idsPath, clusters->clusterOfPoint);
    clusters->source = idsPath;
    std::unique_ptr<ReviewSession> s;
    if (fs::exists(sessionPath)) {
      s = std::make_unique<ReviewSession>(ReviewSession::load(sessionPath));  // same seed, same clusters
      *clusters = resumedClusters(*s, clusters->clusterOfPoint, pair->pair->epoch2().size(), idsPath);
    } else {
      s = std::make_unique<ReviewSession>(
          ReviewSession::create(inputsOf(*pair, idsPath), schema, clusters->stats, sessionPath));
    }
    auto shared = std::make_shared<std::unique_ptr<ReviewSession>>(std::move(s));
    return [this, clusters, shared] { installData(std::nullopt, *clusters, std::move(*shared)); };
  });
}

void StudioWindow::train(const TrainRequest& request) {
  if (!pair_) {
    showError("No epochs", "Open two epochs first (Ctrl+O).");
    return;
  }
  if (busy()) {
    showError("Busy", "Wait for \"" + jobTitle_ + "\" to finish or cancel it.");
    return;
  }
  lastTrain_ = request;
  std::shared_ptr<const LoadedPair> pair = pair_;
  const ClassSchema schema = schema_;
  curves_->clear();
  trainDock_->show();
  // Each epoch's log, from the worker to the GUI thread (queued; dropped if the window is gone).
  auto onEpoch = [this](const std::vector<EpochRecord>& log) {
    QMetaObject::invokeMethod(this, [this, log] {
      curves_->setLog(log);
      emit trainingEpoch(int(log.size()));
    }, Qt::QueuedConnection);
  };
  startJob(request.resume ? "Training (resumed)" : "Training", [this, pair, request, schema, onEpoch](Progress& p) -> Apply {
    auto trained = std::make_shared<TrainedClusters>(trainJob(*pair, request, p, onEpoch));
    auto clusters = std::make_shared<LoadedClusters>(std::move(trained->clusters));
    const bool supervised = !request.supervised.empty();
    // The session beside the clusters; a session of an earlier run's clusters is kept aside,
    // numbered (never overwritten).
    const std::string sessionPath =
        (fs::path(request.outDir) / (supervised ? "change_map.session.json" : "clusters.session.json")).string();
    std::unique_ptr<ReviewSession> s;
    if (fs::exists(sessionPath)) {
      try {
        s = std::make_unique<ReviewSession>(ReviewSession::load(sessionPath));
        *clusters = resumedClusters(*s, clusters->clusterOfPoint, pair->pair->epoch2().size(), clusters->source);
      } catch (const Error&) {
        s.reset();
        fs::rename(sessionPath, firstFreeNumbered(sessionPath + ".earlier-run", {""}));
      }
    }
    if (!s) {
      s = std::make_unique<ReviewSession>(ReviewSession::create(
          inputsOf(*pair, clusters->source),
          trained->schema ? *trained->schema : schema, clusters->stats, sessionPath));
      nameClassMapClusters(*s, trained->classOf);  // supervised: each class cluster named
    }
    auto shared = std::make_shared<std::unique_ptr<ReviewSession>>(std::move(s));
    return [this, clusters, shared, trained] {
      curves_->setLog(trained->log);
      refinedClass2_ = std::move(trained->networkClass);
      installData(std::nullopt, *clusters, std::move(*shared));
      if (!refinedClass2_.empty()) setColorMode(render::ColorMode::RefinedClass);
    };
  });
}

void StudioWindow::refineFromNames(const RefineRequest& request) {
  if (!session_ || !pair_) {
    showError("No session", "Open a pair with its clusters and name some of them first.");
    return;
  }
  if (busy()) {
    showError("Busy", "Wait for \"" + jobTitle_ + "\" to finish or cancel it.");
    return;
  }
  RefineRequest r = request;
  r.sessionPath = session_->path();
  try {
    session_->save();  // refine reads the names from the file, as `dc3dcd refine SESSION` does
  } catch (const std::exception& e) {
    showError("Refine", e.what());
    return;
  }
  std::shared_ptr<const LoadedPair> pair = pair_;
  curves_->clear();
  trainDock_->show();
  auto onEpoch = [this](const std::vector<EpochRecord>& log) {
    QMetaObject::invokeMethod(this, [this, log] {
      curves_->setLog(log);
      emit trainingEpoch(int(log.size()));
    }, Qt::QueuedConnection);
  };
  startJob("Refining from the names", [this, pair, r, onEpoch](Progress& p) -> Apply {
    auto refined = std::make_shared<RefinedReview>(refineReviewJob(*pair, r, p, onEpoch));
    return [this, refined] {
      refinedClass2_ = std::move(refined->networkClass);
      curves_->setLog(refined->log);
      installData(std::nullopt, std::move(refined->clusters), std::move(refined->session));
      setColorMode(render::ColorMode::RefinedClass);
      statusBar()->showMessage(QString("Refined: %1 % of the named points kept their class, %2 clusters split; "
                                       "reviewing %3 (the first session is unchanged)")
                                   .arg(100.0 * refined->agreement, 0, 'f', 1).arg(refined->splitClusters)
                                   .arg(QString::fromStdString(refined->base + ".session.json")), 15000);
    };
  });
}

void StudioWindow::startExport(const ExportRequest& req) {
  if (!session_ || !pair_ || !clusters_) return;
  int unnamed = 0;
  for (auto id : session_->reviewOrder()) unnamed += session_->classOf(id) == kUnassigned;
  if (unnamed > 0 && !req.allowUnassigned) {
    showError("Export blocked", QString("%1 of %2 clusters are not named yet: name them (Shift+N goes to the next "
                                        "unnamed one), or export with \"Write their points as unassigned (255)\".")
                                    .arg(unnamed).arg(session_->reviewOrder().size()));
    // Reported like a job's end (after the caller returns), so callers handle one path.
    QTimer::singleShot(0, this, [this] { emit jobFinished(false, lastError_); });
    return;
  }
  const QString base = baseOf(req.lasPath);
  nlohmann::json snapshots = nlohmann::json::array();
  if (req.snapshots) {
    try {
      saveSnapshots(base + ".epoch1.png", base + ".epoch2.png");
      snapshots = {(base + ".epoch1.png").toStdString(), (base + ".epoch2.png").toStdString()};
    } catch (const std::exception& e) {
      showError("Snapshot failed", e.what());
    }
  }
  auto pair = pair_->pair;
  auto ids = std::make_shared<std::vector<std::int32_t>>(clusters_->clusterOfPoint);
  const ChangeMapping mapping = session_->changeMapping();
  ChangeMapExportOptions o;
  o.lasPath = req.lasPath.toStdString();
  if (req.writeMapping) o.mappingPath = (base + ".mapping.json").toStdString();
  if (req.writeReport) o.reportPath = (base + ".report.json").toStdString();
  o.rewriteClassification = req.rewriteClassification;
  o.allowUnassigned = req.allowUnassigned;
  o.command = "studio export";
  o.config = {{"session", session_->path()}, {"snapshots", snapshots}};  // in the report's run record
  const bool truth = req.scoreAgainstTruth && pair->epoch2().has(attr::ChangeLabel);
  startJob("Export", [this, pair, ids, mapping, o, truth](Progress& p) mutable -> Apply {
    if (truth) {
      o.truth = integerValues(pair->epoch2(), attr::ChangeLabel);
      o.truthName = "label_ch of epoch 2";
    }
    const ChangeMapExportResult r = exportChangeMap(pair->epoch2(), *ids, mapping, o, p);
    const QString summary = QString("Wrote %1 (%2 points unassigned)").arg(QString::fromStdString(o.lasPath)).arg(qlonglong(r.unassignedPoints));
    return [this, summary] { statusBar()->showMessage(summary, 8000); };
  });
}

// ---- Data and drawing ---------------------------------------------------------------------------

void StudioWindow::installData(std::optional<LoadedPair> pair, std::optional<LoadedClusters> clusters,
                               std::unique_ptr<ReviewSession> session) {
  const bool newPair = pair.has_value();
  if (newPair) {
    pair_ = std::make_shared<const LoadedPair>(std::move(*pair));
    const PointCloud& e1 = pair_->pair->epoch1();
    const PointCloud& e2 = pair_->pair->epoch2();
    // With clusters, the views are built once, below (a decimation that keeps every cluster).
    if (!clusters) {
      view1_->setCloud(e1, render::decimationIndex(e1.size(), render::kDefaultDisplayBudget));
      view2_->setCloud(e2, render::decimationIndex(e2.size(), render::kDefaultDisplayBudget));
    }
    view1_->setTitle(QString("Epoch 1 — %1 (%L2 points)").arg(QFileInfo(QString::fromStdString(pair_->path1)).fileName()).arg(qlonglong(e1.size())));
    view2_->setTitle(QString("Epoch 2 — %1 (%L2 points)").arg(QFileInfo(QString::fromStdString(pair_->path2)).fileName()).arg(qlonglong(e2.size())));
    const Box3d box = e2.bounds();
    double b[6];
    for (int k = 0; k < 3; ++k) {  // scene coordinates: offsets from the pair's origin
      b[2 * k] = box.empty() ? 0.0 : box.min[k] - e2.origin()[k];
      b[2 * k + 1] = box.empty() ? 0.0 : box.max[k] - e2.origin()[k];
    }
    render::setObliqueView(view1_->renderer()->GetActiveCamera(), b);
    // Sparse clouds (airborne at < 2 points / m^2) read better with bigger points.
    const double area = std::max(1.0, (b[1] - b[0]) * (b[3] - b[2]));
    const double density = double(e2.size()) / area;
    if (!session || !session->view().contains("point_size")) {
      QSignalBlocker block(pointSizeSpin_);
      pointSize_ = density < 2.0 ? 3.0f : 2.0f;
      pointSizeSpin_->setValue(pointSize_);
      view1_->setPointSize(pointSize_);
      view2_->setPointSize(pointSize_);
    }
    // Eye-dome lighting shades a pixel by the depth of its neighbours: on a sparse airborne cloud
    // (Toronto: 1.5 points / m^2) most neighbours of a point are background, every point gets a
    // dark rim and the whole view turns near black; it helps from ~4 points / m^2 (L toggles).
    if (!session || !session->view().contains("eye_dome_lighting")) {
      const bool on = density >= 4.0;
      QSignalBlocker block(edlCheck_);
      edlCheck_->setChecked(on);
      view1_->setEyeDomeLighting(on);
      view2_->setEyeDomeLighting(on);
    }
    // Reviewing changes: the height change tells most at a glance (the analyst switches with C).
    if (!session || !session->view().contains("color")) {
      mode_ = render::ColorMode::HeightChange;
      QSignalBlocker block(colorCombo_);
      colorCombo_->setCurrentIndex(colorCombo_->findData(int(mode_)));
    }
    setWindowTitle(QString("dc3dcd studio — %1").arg(QFileInfo(QString::fromStdString(pair_->path2)).fileName()));
    clusters_.reset();
    refinedClass2_.clear();
  }
  // The model goes first: the table stops observing the old session before it dies.
  model_->setSession(nullptr);
  groupModel_->setSession(nullptr);
  if (session_ && sessionToken_) session_->removeListener(sessionToken_);
  sessionToken_ = 0;
  if (clusters) clusters_ = std::move(clusters);
  session_ = std::move(session);
  if (clusters) baseIds_.reset();
  // A resumed session with splits: the views draw the sub-clusters.
  if (session_ && !baseIds_) applySplitsToPoints();
  mapClustersToEpoch1();
  if (clusters_ && pair_) {
    // Big clouds: the decimated display and the drag preview keep every cluster represented (a
    // geometry rebuild once per clustering; highlighting only rewrites colours).
    if (clusters) {
      const PointCloud& e1 = pair_->pair->epoch1();
      const PointCloud& e2 = pair_->pair->epoch2();
      if (newPair || (view2_->scene() && view2_->scene()->previewActor()))
        view2_->setCloud(e2, render::representativeIndex(clusters_->clusterOfPoint, render::kDefaultDisplayBudget),
                         clusters_->clusterOfPoint);
      if (newPair || (view1_->scene() && view1_->scene()->previewActor()))
        view1_->setCloud(e1, render::representativeIndex(clusterOf1_, render::kDefaultDisplayBudget), clusterOf1_);
    }
  }
  if (session_) {
    sessionToken_ = session_->addListener([this](const ReviewChange& c) { onSessionChange(c); });
    model_->setSession(session_.get());
    groupModel_->setSession(session_.get());
    refreshGroupTree();
    buildClassButtons();
    restoreViewFromSession();
    if (mode_ == render::ColorMode::Elevation && !session_->view().contains("color")) {
      // Default for review: keep elevation (shape reads best); the analyst switches with C.
    }
    if (session_->current()) emit model_->currentClusterChanged(*session_->current());
    rememberRecent();
  } else if (newPair) {
    buildClassButtons();
  }
  recolor();
  // The first frame draws the previews (50 k points a view, like a key press): the full clouds'
  // first frame uploads 2 M points a view (1.2 s at 10 M points on llvmpipe); it follows when the
  // settle timer fires, as after keys.
  quickRender_ = clusters.has_value() || newPair;
  highlight(true);
  updateActions();
  updateStatus();
  if (session_) emit sessionStarted();
}

void StudioWindow::onSessionChange(const ReviewChange& change) {
  if (change.has(ReviewChange::SaveFailed))
    statusBar()->showMessage("autosave failed: " + QString::fromStdString(session_->saveError()), 10000);
  bool redraw = false;
  if (change.has(ReviewChange::Clusters)) {  // a split or its undo: new per-point ids
    applySplitsToPoints();
    recolor();
    redraw = true;
  } else if (change.has(ReviewChange::Mapping) &&
      (mode_ == render::ColorMode::ChangeClass)) {
    recolor();
    redraw = true;
  }
  if (change.has(ReviewChange::Groups) || change.has(ReviewChange::Order) || change.has(ReviewChange::Clusters) ||
      change.has(ReviewChange::Mapping))
    refreshGroupTree();
  else if (change.has(ReviewChange::Cursor))
    refreshGroupTree(false);
  if (change.has(ReviewChange::Cursor) || redraw) {
    highlight(change.has(ReviewChange::Cursor) && autoFrame_);
  } else if (change.has(ReviewChange::Mapping) && session_->current() &&
             std::count(change.clusters.begin(), change.clusters.end(), *session_->current())) {
    updateViewInfo();  // the current cluster was named without the cursor moving (a group, the rest)
    renderViews();
  }
  updateActions();
  updateStatus();
}

void StudioWindow::setColorMode(render::ColorMode mode) {
  mode_ = mode;
  const int i = colorCombo_->findData(int(mode));
  if (i >= 0 && colorCombo_->currentIndex() != i) {
    QSignalBlocker b(colorCombo_);
    colorCombo_->setCurrentIndex(i);
  }
  recolor();
  highlight(false);
  saveViewToSession();
}

void StudioWindow::recolor() {
  if (!pair_ || !view1_->scene()) return;
  const EpochPair& pair = *pair_->pair;
  const std::vector<render::ClassStyle> styles = stylesOf(session_ ? session_->schema() : schema_);
  classOf2_.clear();
  classOf1_.clear();
  if (clusters_ && session_) {
    const auto& ids = clusters_->clusterOfPoint;
    classOf2_.resize(ids.size());
    // The mapping is small (K entries): a dense table by cluster id.
    std::int32_t maxId = 0;
    for (const auto& st : session_->clusters().clusters) maxId = std::max(maxId, st.id);
    std::vector<std::int32_t> cls(std::size_t(maxId) + 1, -1);
    for (const auto& [id, code] : session_->mapping())
      if (id >= 0 && id <= maxId) cls[std::size_t(id)] = code;
    auto classOfId = [&](std::int32_t id) { return id >= 0 && id <= maxId ? cls[std::size_t(id)] : -1; };
    for (std::size_t i = 0; i < ids.size(); ++i) classOf2_[i] = classOfId(ids[i]);
    classOf1_.resize(clusterOf1_.size());
    for (std::size_t i = 0; i < clusterOf1_.size(); ++i) classOf1_[i] = classOfId(clusterOf1_[i]);
  }
  render::ColorInputs in2;
  in2.cloud = &pair.epoch2();
  in2.clusterOfPoint = clusters_ ? &clusters_->clusterOfPoint : nullptr;
  in2.classOfPoint = classOf2_.empty() ? nullptr : &classOf2_;
  in2.refinedClassOfPoint = refinedClass2_.empty() ? nullptr : &refinedClass2_;
  in2.heightChange = &pair_->heightChange2;
  in2.classes = styles;
  in2.displayIndex = &view2_->scene()->displayIndex();
  render::ColorInputs in1 = in2;
  in1.cloud = &pair.epoch1();
  in1.refinedClassOfPoint = nullptr;  // refine classes epoch-2 points only
  in1.clusterOfPoint = clusterOf1_.empty() ? nullptr : &clusterOf1_;
  in1.classOfPoint = classOf1_.empty() ? nullptr : &classOf1_;
  in1.heightChange = &pair_->heightChange1;
  in1.displayIndex = &view1_->scene()->displayIndex();
  // Only the modes this pair has data for can be chosen (RGB, intensity... depend on the files).
  const auto avail = render::availableModes(in2);
  if (auto* items = qobject_cast<QStandardItemModel*>(colorCombo_->model()))
    for (int i = 0; i < colorCombo_->count(); ++i) {
      const auto m = render::ColorMode(colorCombo_->itemData(i).toInt());
      items->item(i)->setEnabled(std::find(avail.begin(), avail.end(), m) != avail.end());
    }
  if (std::find(avail.begin(), avail.end(), mode_) == avail.end()) {
    mode_ = render::ColorMode::Elevation;
    QSignalBlocker block(colorCombo_);
    colorCombo_->setCurrentIndex(colorCombo_->findData(int(mode_)));
  }
  render::ColorScale scale1;
  base2_ = render::computeColors(mode_, in2, &scale2_);
  base1_ = render::computeColors(mode_, in1, &scale1);
  // Elevation shares one range in both views (the same colour is the same height).
  if (mode_ == render::ColorMode::Elevation || mode_ == render::ColorMode::Intensity) {
    // recompute epoch 1 against epoch 2's range: simplest through the ramp itself
    const auto& e1 = pair.epoch1();
    const auto* idx = in1.displayIndex;
    const std::size_t n = idx->empty() ? e1.size() : idx->size();
    const AttributeChannel* inten = mode_ == render::ColorMode::Intensity ? e1.find(attr::Intensity) : nullptr;
    if (mode_ == render::ColorMode::Elevation || inten) {
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t i = idx->empty() ? j : (*idx)[j];
        const double v = inten ? inten->value(i) : e1.position(i).z();
        double t = (v - scale2_.min) / (scale2_.max - scale2_.min);
        t = std::clamp(t, 0.0, 1.0);
        const auto& c = scale2_.ramp[std::min(scale2_.ramp.size() - 1, std::size_t(t * double(scale2_.ramp.size() - 1) + 0.5))];
        base1_[3 * j] = c[0];
        base1_[3 * j + 1] = c[1];
        base1_[3 * j + 2] = c[2];
      }
    }
  }
  view2_->scene()->setGroups(clusters_ ? clusters_->clusterOfPoint : std::vector<std::int32_t>{});
  view1_->scene()->setGroups(clusterOf1_);
  view2_->setColors(std::move(base2_));
  view1_->setColors(std::move(base1_));
  view2_->setLegend(scale2_);
  // Categories may differ between the epochs (epoch 1 had vegetation codes epoch 2 lacks): each
  // view lists its own; ramps share epoch 2's range, drawn once.
  view1_->setLegend(scale1.categorical ? scale1 : render::ColorScale{});
}

void StudioWindow::highlight(bool frame) {
  if (!pair_ || !view1_->scene()) return;
  const auto cur = session_ ? session_->current() : std::nullopt;
  // Rewrites the colours of the cluster lit before and of this one only (groups set by recolor).
  const std::optional<std::int32_t> lit = cur && clusters_ ? std::optional<std::int32_t>(*cur) : std::nullopt;
  view2_->scene()->highlightGroup(lit);
  view1_->scene()->highlightGroup(lit);
  if (frame) frameCurrent();
  updateViewInfo();
  renderViews();
}

// The views' info lines: the current cluster, its numbers and its class.
void StudioWindow::updateViewInfo() {
  const auto cur = session_ ? session_->current() : std::nullopt;
  if (cur && session_) {
    const ClusterStats* st = session_->cluster(*cur);
    const int code = session_->classOf(*cur);
    const QString cls = code == kUnassigned ? QString("unnamed") : QString::fromStdString(session_->schema().nameOf(code));
    if (st) {
      view2_->setInfo(QString("cluster %1  (%2 / %3)   %L4 points   %5 m²   Δz %6 m   → %7")
                          .arg(*cur).arg(session_->currentPosition() + 1).arg(session_->reviewOrder().size())
                          .arg(qlonglong(st->points)).arg(st->planArea, 0, 'f', 0).arg(st->meanHeightChange, 0, 'f', 2).arg(cls));
      view1_->setInfo(QString("epoch-1 points under cluster %1").arg(*cur));
    }
  } else {
    view1_->setInfo({});
    view2_->setInfo(clusters_ ? QString() : QString("no clusters yet: open a clusters file or run k-means (toolbar)"));
  }
}

std::vector<std::uint8_t> StudioWindow::highlightMask2() const {
  return view2_->scene() ? view2_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}
std::vector<std::uint8_t> StudioWindow::highlightMask1() const {
  return view1_->scene() ? view1_->scene()->highlightMask() : std::vector<std::uint8_t>{};
}

void StudioWindow::frameCurrent() {
  if (!pair_ || !session_ || !session_->current() || !view2_->scene()) return;
  // The 2nd..98th percentile box of the cluster's drawn points: a few stray points far away (a
  // k-means cluster is not spatially compact) must not zoom the camera out to the whole tile.
  render::PointScene* scene = view2_->scene();
  const float* p = static_cast<const float*>(scene->polyData()->GetPoints()->GetVoidPointer(0));
  std::vector<float> c[3];
  for (std::uint32_t j : scene->highlightedPoints())
    for (int k = 0; k < 3; ++k) c[k].push_back(p[3 * std::size_t(j) + k]);
  if (c[0].empty()) return;
  double b[6];
  for (int k = 0; k < 3; ++k) {
    auto& v = c[k];
    const std::size_t lo = v.size() * 5 / 100, hi = std::min(v.size() - 1, v.size() * 95 / 100);
    std::nth_element(v.begin(), v.begin() + long(lo), v.end());
    b[2 * k] = v[lo];
    std::nth_element(v.begin(), v.begin() + long(hi), v.end());
    b[2 * k + 1] = v[hi];
  }
  render::frameBounds(view1_->renderer()->GetActiveCamera(), b);
}

void StudioWindow::setPreview(bool on) {
  view1_->setPreview(on);
  view2_->setPreview(on);
}

void StudioWindow::renderViews() {
  if (!view1_->scene()) return;
  const bool quick = quickRender_ && (view1_->scene()->previewActor() || view2_->scene()->previewActor());
  quickRender_ = false;
  if (quick) {
    setPreview(true);
    settleTimer_->start();  // restarted by every key: full clouds once the keys pause
  }
  // One clipping range for both views (they share the camera): the union of what they draw.
  double b1[6], b2[6];
  view1_->scene()->polyData()->GetBounds(b1);
  view2_->scene()->polyData()->GetBounds(b2);
  const double u[6] = {std::min(b1[0], b2[0]), std::max(b1[1], b2[1]), std::min(b1[2], b2[2]),
                       std::max(b1[3], b2[3]), std::min(b1[4], b2[4]), std::max(b1[5], b2[5])};
  view1_->renderer()->ResetCameraClippingRange(const_cast<double*>(u));
  view1_->renderNow();
  view2_->renderNow();
  if (timing_) {
    timing_ = false;
    lastRedrawMs_ = actionClock_.nsecsElapsed() / 1e6;
    emit redrawn(lastRedrawMs_);
  }
}

template <class F>
void StudioWindow::act(F&& f) {
  if (!session_) return;
  actionClock_.start();
  timing_ = true;
  quickRender_ = true;
  try {
    f();
  } catch (const std::exception& e) {
    statusBar()->showMessage(e.what(), 6000);
    lastError_ = e.what();
  }
  timing_ = false;
  quickRender_ = false;
}

void StudioWindow::assignHotkey(int classCode) {
  act([&] { session_->assignCurrentAndAdvance(classCode); });
}

void StudioWindow::saveSnapshots(const QString& path1, const QString& path2) {
  render::savePng(view1_->window(), path1.toStdString());
  render::savePng(view2_->window(), path2.toStdString());
}

bool StudioWindow::overlayVisible() const { return overlay_->isVisible(); }

QString StudioWindow::progressLine() const {
  return session_ ? QString::fromStdString(session_->progressText()) : QString();
}

void StudioWindow::updateStatus() {
  if (session_) {
    QString line = progressLine();
    if (!session_->saveError().empty()) line += "   ⚠ autosave failed";
    progressLabel_->setText(line);
    const auto cur = session_->current();
    QString text = QString("<b>%1</b><br>clusters: %2<br>session: %3")
                       .arg(QString::fromStdString(session_->progressText()).toHtmlEscaped(),
                            QString::fromStdString(clusters_ ? clusters_->source : std::string()).toHtmlEscaped(),
                            QString::fromStdString(session_->path()).toHtmlEscaped());
    if (cur) {
      const int code = session_->classOf(*cur);
      text += QString("<br>current: cluster <b>%1</b> → <b>%2</b>")
                  .arg(*cur)
                  .arg(code == kUnassigned ? QString("unnamed") : QString::fromStdString(session_->schema().nameOf(code)).toHtmlEscaped());
    }
    if (pair_ && !pair_->registrationSummary.empty())
      text += "<br>" + QString::fromStdString(pair_->registrationSummary).toHtmlEscaped();
    clusterLabel_->setText(text);
  } else if (pair_) {
    progressLabel_->setText("no clusters: open a clusters file (Ctrl+Shift+O) or run k-means (Ctrl+K)");
    clusterLabel_->setText(progressLabel_->text());
  } else {
    progressLabel_->setText("Open two epochs (Ctrl+O) or drop them on the window.  ? shows the keys.");
  }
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

void StudioWindow::showError(const QString& title, const QString& message) {
  lastError_ = message;
  statusBar()->showMessage(title + ": " + message, 10000);
  if (!dialogs_) return;
  auto* box = new QMessageBox(QMessageBox::Warning, title, message, QMessageBox::Ok, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();  // window-modal, does not block the event loop
}

void StudioWindow::saveViewToSession() {
  if (!session_) return;
  nlohmann::json v = session_->view();
  v["color"] = render::colorModeName(mode_);
  v["point_size"] = pointSize_;
  v["eye_dome_lighting"] = edlCheck_->isChecked();
  if (v != session_->view()) {
    try {
      session_->setView(v);
    } catch (const std::exception& e) {
      statusBar()->showMessage(e.what(), 6000);
    }
  }
}

void StudioWindow::restoreViewFromSession() {
  const nlohmann::json& v = session_->view();
  if (v.contains("color") && v["color"].is_string())
    if (auto m = render::colorModeFromName(v["color"].get<std::string>())) {
      mode_ = *m;
      QSignalBlocker b(colorCombo_);
      colorCombo_->setCurrentIndex(colorCombo_->findData(int(*m)));
    }
  if (v.contains("point_size") && v["point_size"].is_number()) {
    QSignalBlocker b(pointSizeSpin_);
    pointSize_ = v["point_size"].get<float>();
    pointSizeSpin_->setValue(pointSize_);
    view1_->setPointSize(pointSize_);
    view2_->setPointSize(pointSize_);
  }
  if (v.contains("eye_dome_lighting") && v["eye_dome_lighting"].is_boolean()) {
    QSignalBlocker b(edlCheck_);
    const bool on = v["eye_dome_lighting"].get<bool>();
    edlCheck_->setChecked(on);
    view1_->setEyeDomeLighting(on);
    view2_->setEyeDomeLighting(on);
  }
}

// ---- Recent files, drag and drop, closing ------------------------------------------------------

void StudioWindow::rememberRecent() {
  if (!session_ || session_->path().empty()) return;
  QSettings settings;  // organisation and application names from main() (tests use their own)
  QStringList recent = settings.value("recentSessions").toStringList();
  const QString p = QFileInfo(QString::fromStdString(session_->path())).absoluteFilePath();
  recent.removeAll(p);
  recent.prepend(p);
  while (recent.size() > 10) recent.removeLast();
  settings.setValue("recentSessions", recent);
  rebuildRecentMenu();
}

void StudioWindow::rebuildRecentMenu() {
  recentMenu_->clear();
  const QStringList recent = QSettings().value("recentSessions").toStringList();
  for (const QString& p : recent) recentMenu_->addAction(p, this, [this, p] { openSession(p); });
  recentMenu_->setEnabled(!recent.isEmpty());
}

void StudioWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void StudioWindow::dropEvent(QDropEvent* event) {
  QStringList files;
  for (const QUrl& u : event->mimeData()->urls())
    if (u.isLocalFile()) files << u.toLocalFile();
  if (files.size() == 1 && files[0].endsWith(".json", Qt::CaseInsensitive)) openSession(files[0]);
  else if (files.size() == 1 && pair_) openClusters(files[0]);
  else if (files.size() == 2) open(files[0], files[1]);
  else if (files.size() == 3) open(files[0], files[1], files[2]);
  else showError("Drop", "Drop two epochs (and optionally a clusters file), a clusters file, or a session (.json).");
  event->acceptProposedAction();
}

void StudioWindow::closeEvent(QCloseEvent* event) {
  if (busy()) {
    progress_->cancel();
    watcher_->waitForFinished();
  }
  if (session_ && !session_->path().empty()) {
    try {
      session_->save();
    } catch (const std::exception& e) {
      if (dialogs_ && QMessageBox::question(this, "Save failed",
                                            QString("%1\nQuit anyway?").arg(e.what())) != QMessageBox::Yes) {
        event->ignore();
        return;
      }
    }
  }
  event->accept();
}

void StudioWindow::resizeEvent(QResizeEvent* event) {
  QMainWindow::resizeEvent(event);
  if (overlay_ && overlay_->isVisible())
    overlay_->move((overlay_->parentWidget()->width() - overlay_->width()) / 2,
                   (overlay_->parentWidget()->height() - overlay_->height()) / 2);
}

}  // namespace dc3dcd::ui
