// StudioWindow: the composition (widgets, docks, the job bar), installing loaded data and sessions,
// the status line, the view state kept in the session, recent files, drag and drop, closing.
// The other rooms: studio_actions.cpp (actions, menus, keys), studio_session.cpp (open, resume,
// k-means, train, refine, export), studio_groups.cpp (groups tab, splits), studio_colors.cpp
// (colour modes, highlight, framing, drawing), job_runner.h, shortcut_overlay.h.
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

StudioWindow::StudioWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("dc3dcd studio");
  setAcceptDrops(true);
  jobs_ = new JobRunner(this);
  connect(jobs_, &JobRunner::finished, this, &StudioWindow::jobDone);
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
  jobs_->cancelAndWait();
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
  // The keys card floats over the window, outside every layout (a child of the QSplitter, as it
  // was, became a third pane and squeezed the views beside it).
  overlay_ = new ShortcutOverlay(this);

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
  connect(jobs_->progress(), &QtProgress::progressed, this, [this](double f, const QString& m) {
    // QProgressBar::setValue repaints at once, and in a window of OpenGL views every paint
    // composes the whole window (~20 ms on llvmpipe): with its updates held, the bar's and the
    // label's changes reach the screen in one composition, on the next pass of the event loop.
    jobBar_->setUpdatesEnabled(false);
    jobBar_->setValue(int(1000 * std::clamp(f, 0.0, 1.0)));
    jobBar_->setFormat(QString("%1 %p%").arg(jobs_->title()));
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
  jobs_->cancelAndWait();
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
    overlay_->centreInParent();
}

bool StudioWindow::busy() const { return jobs_->busy(); }

QString StudioWindow::jobText() const { return busy() ? jobs_->phaseText() : jobLabel_->text(); }

void StudioWindow::cancelJob() { jobs_->cancel(); }

void StudioWindow::startJob(const QString& title, std::function<Apply(Progress&)> work) {
  if (busy()) {
    showError("Busy", "Wait for \"" + jobs_->title() + "\" to finish or cancel it.");
    return;
  }
  jobBar_->setValue(0);
  jobBar_->setFormat(title + " %p%");
  jobLabel_->setText(title + "…");
  jobBar_->show();
  cancelButton_->show();
  jobs_->start(title, std::move(work));
  updateActions();
}

void StudioWindow::jobDone(const JobRunner::Result& r) {
  emit jobResultArrived();
  jobBar_->hide();
  cancelButton_->hide();
  const QString title = jobs_->title();
  const double s = jobs_->elapsedSeconds();
  bool ok = false;
  QString message;
  if (r.cancelled) {
    message = title + ": cancelled";
    jobLabel_->setText(message);
  } else if (!r.error.isEmpty()) {
    message = r.error;
    jobLabel_->setText(title + ": failed");
    showError(title + " failed", r.error);
  } else {
    try {
      QElapsedTimer applyClock;
      applyClock.start();
      if (r.apply) r.apply();
      lastApplyMs_ = applyClock.nsecsElapsed() / 1e6;
      ok = true;
      message = QString("%1: done in %2 s").arg(title).arg(s, 0, 'f', 1);
      jobLabel_->setText(message);
    } catch (const std::exception& e) {
      message = e.what();
      showError(title + " failed", message);
    }
  }
  updateActions();
  updateStatus();
  emit jobFinished(ok, message);
}

}  // namespace dc3dcd::ui
