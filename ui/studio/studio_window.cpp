// StudioWindow: the composition of the studio's parts (studio_window.h names each), the install
// of a job's result, the session's changes fanned out to the parts, and the status bar.
#include "studio/studio_window.h"

#include <QCloseEvent>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QElapsedTimer>
#include <QFileInfo>
#include <QGuiApplication>
#include <QLabel>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QScreen>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>

#include <vtkRenderer.h>

#include <algorithm>

#include "studio/clusters_panel.h"
#include "studio/groups_panel.h"
#include "studio/shortcut_overlay.h"
#include "studio/studio_actions.h"
#include "studio/view_painter.h"
#include "views/cloud_view.h"
#include "views/training_curves.h"

namespace dc3dcd::ui {

StudioWindow::StudioWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle("dc3dcd studio");
  setAcceptDrops(true);
  jobs_ = new JobRunner(this);
  connect(jobs_, &JobRunner::finished, this, &StudioWindow::jobDone);
  buildUi();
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
  clustersPanel_->setSession(nullptr);
  groups_->setSession(nullptr);
  if (doc_.session && sessionToken_) doc_.session->removeListener(sessionToken_);
}

void StudioWindow::buildUi() {
  view1_ = new CloudView("Epoch 1");
  view2_ = new CloudView("Epoch 2");
  view2_->setCamera(view1_->renderer()->GetActiveCamera());  // one camera, two views
  connect(view1_, &CloudView::cameraInteracted, view2_, &CloudView::renderNow);
  connect(view2_, &CloudView::cameraInteracted, view1_, &CloudView::renderNow);
  auto* views = new QSplitter(Qt::Horizontal);
  views->addWidget(view1_);
  views->addWidget(view2_);
  views->setChildrenCollapsible(false);
  setCentralWidget(views);
  painter_ = new ViewPainter(doc_, *this, view1_, view2_, this);
  connect(painter_, &ViewPainter::redrawn, this, &StudioWindow::redrawn);
  // The keys card floats over the window, outside every layout (a child of the QSplitter, as it
  // was, became a third pane and squeezed the views beside it).
  overlay_ = new ShortcutOverlay(this);

  // Right: the cluster table and the Groups tab, the class buttons.
  groups_ = new GroupsPanel(doc_, *this);
  clustersPanel_ = new ClustersPanel(doc_, groups_);
  connect(groups_, &GroupsPanel::clusterChosen, this, &StudioWindow::followRow);
  connect(clustersPanel_, &ClustersPanel::clusterChosen, this, &StudioWindow::followRow);
  connect(groups_, &GroupsPanel::shown, clustersPanel_, &ClustersPanel::showGroupsTab);
  connect(groups_, &GroupsPanel::pointIdsChanged, this, [this] {
    painter_->recolor();
    painter_->highlight(false);
    updateActions();
  });
  auto* dock = new QDockWidget("Clusters", this);
  dock->setObjectName("clusters");
  dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable);
  dock->setWidget(clustersPanel_);
  dock->setMinimumWidth(520);
  addDockWidget(Qt::RightDockWidgetArea, dock);

  // Bottom: the training curves, shown when a training's first epoch ends.
  trainDock_ = new QDockWidget("Training", this);
  trainDock_->setObjectName("training");
  trainDock_->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                          QDockWidget::DockWidgetClosable);
  curves_ = new TrainingCurves;
  curves_->setMinimumHeight(260);
  trainDock_->setWidget(curves_);
  addDockWidget(Qt::BottomDockWidgetArea, trainDock_);
  trainDock_->hide();

  sessions_ = new SessionController(doc_, *this, *painter_, curves_, trainDock_, this);
  connect(sessions_, &SessionController::trainingEpoch, this, &StudioWindow::trainingEpoch);
  connect(sessions_, &SessionController::exportRefused, this, [this](const QString& m) { emit jobFinished(false, m); });
  actions_ = new StudioActions(this, {doc_, *this, *painter_, *groups_, *sessions_, *overlay_,
                                      [this](const ClassSchema& s) { return applySchema(s); }});
  buildStatusBar();
}

// The status bar: the review's progress line, the running job's bar and Cancel.
void StudioWindow::buildStatusBar() {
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
  connect(jobs_->progress(), &QtProgress::progressed, this, [this](double f, const QString&) {
    // QProgressBar::setValue repaints at once, and in a window of OpenGL views every paint
    // composes the whole window (~20 ms on llvmpipe): with its updates held, the bar's and the
    // label's changes reach the screen in one composition, on the next pass of the event loop.
    jobBar_->setUpdatesEnabled(false);
    jobBar_->setValue(int(1000 * std::clamp(f, 0.0, 1.0)));
    jobBar_->setFormat(QString("%1 %p%").arg(jobs_->title()));
    jobBar_->setUpdatesEnabled(true);  // schedules the bar's paint
    jobLabel_->setText(jobText());
  });
}

// The facade the CLI's studio main() and the tests drive: each call goes to its part.
void StudioWindow::open(const QString& e1, const QString& e2, const QString& cl, const QString& s) { sessions_->open(e1, e2, cl, s); }
void StudioWindow::openSession(const QString& path) { sessions_->openSession(path); }
void StudioWindow::openClusters(const QString& path) { sessions_->openClusters(path); }
void StudioWindow::runKMeans(int k, quint64 seed) { sessions_->runKMeans(k, seed); }
void StudioWindow::train(const TrainRequest& request) { sessions_->train(request); }
void StudioWindow::startExport(const ExportRequest& request) { sessions_->startExport(request); }
void StudioWindow::refineFromNames(const RefineRequest& request) { sessions_->refineFromNames(request); }
void StudioWindow::groupClusters(int groups) { groups_->groupClusters(groups); }
void StudioWindow::splitCurrent(int parts) { groups_->splitCurrent(parts); }
void StudioWindow::mergeSelectedGroups() { groups_->mergeSelectedGroups(); }
QTableView* StudioWindow::table() const { return clustersPanel_->table(); }
QTreeView* StudioWindow::groupTree() const { return groups_->tree(); }
GroupTreeModel* StudioWindow::groupModel() const { return groups_->model(); }
render::ColorMode StudioWindow::colorMode() const { return painter_->mode(); }
void StudioWindow::setColorMode(render::ColorMode mode) { painter_->setMode(mode); }
double StudioWindow::lastRedrawMs() const { return painter_->lastRedrawMs(); }
std::vector<std::uint8_t> StudioWindow::highlightMask2() const { return painter_->highlightMask2(); }
std::vector<std::uint8_t> StudioWindow::highlightMask1() const { return painter_->highlightMask1(); }
void StudioWindow::saveSnapshots(const QString& p1, const QString& p2) { painter_->saveSnapshots(p1, p2); }
bool StudioWindow::overlayVisible() const { return overlay_->isVisible(); }

bool StudioWindow::applySchema(const ClassSchema& schema) {
  if (!doc_.session) return false;
  try {
    doc_.session->setSchema(schema);
  } catch (const std::exception& e) {
    showError("Classes not changed", e.what());
    return false;
  }
  doc_.schema = doc_.session->schema();
  clustersPanel_->setClassButtons(actions_->rebuildClassActions());
  painter_->recolor();
  painter_->highlight(false);
  updateActions();
  updateStatus();
  return true;
}

void StudioWindow::install(std::optional<LoadedPair> pair, std::optional<LoadedClusters> clusters,
                           std::unique_ptr<ReviewSession> session) {
  const bool newPair = pair.has_value(), newClusters = clusters.has_value();
  queuedJob_.reset();  // a split replay asked for the data this replaces
  if (newPair) {
    doc_.pair = std::make_shared<const LoadedPair>(std::move(*pair));
    doc_.clusters.reset();
    doc_.refinedClass2.clear();
    showPair(!newClusters);
    const PointCloud& e2 = doc_.pair->pair->epoch2();
    const Box3d box = e2.bounds();
    const double area = box.empty() ? 1.0 : std::max(1.0, (box.max.x() - box.min.x()) * (box.max.y() - box.min.y()));
    painter_->adoptPairDefaults(double(e2.size()) / area, session ? session->view() : nlohmann::json::object());
  }
  // The models go first: the table stops observing the old session before it dies.
  clustersPanel_->setSession(nullptr);
  groups_->setSession(nullptr);
  if (doc_.session && sessionToken_) doc_.session->removeListener(sessionToken_);
  sessionToken_ = 0;
  if (newClusters) {
    doc_.baseIds = clusters->unsplitIds;  // a resumed session's splits were applied in the worker
    doc_.appliedSplits = std::move(clusters->appliedSplits);
    doc_.clusters = std::move(clusters);
  }
  doc_.session = std::move(session);
  ++doc_.installs;
  doc_.mapClustersToEpoch1();
  if (newClusters) showClusters(newPair);
  observeSession();
  painter_->recolor();
  // The first frame draws the previews (50 k points a view, like a key press): the full clouds'
  // first frame uploads 2 M points a view (1.2 s at 10 M points on llvmpipe); it follows when the
  // settle timer fires, as after keys.
  if (newClusters || newPair) painter_->drawPreviewFirst();
  painter_->highlight(true);
  updateActions();
  updateStatus();
  if (doc_.session) emit sessionStarted();
}

void StudioWindow::showPair(bool buildViews) {
  const PointCloud& e1 = doc_.pair->pair->epoch1();
  const PointCloud& e2 = doc_.pair->pair->epoch2();
  // With clusters, the views are built once, in showClusters (a decimation that keeps every cluster).
  if (buildViews) {
    view1_->setCloud(e1, render::decimationIndex(e1.size(), render::kDefaultDisplayBudget));
    view2_->setCloud(e2, render::decimationIndex(e2.size(), render::kDefaultDisplayBudget));
  }
  auto name = [](const std::string& p) { return QFileInfo(QString::fromStdString(p)).fileName(); };
  view1_->setTitle(QString("Epoch 1 — %1 (%L2 points)").arg(name(doc_.pair->path1)).arg(qlonglong(e1.size())));
  view2_->setTitle(QString("Epoch 2 — %1 (%L2 points)").arg(name(doc_.pair->path2)).arg(qlonglong(e2.size())));
  const Box3d box = e2.bounds();
  double b[6];
  for (int k = 0; k < 3; ++k) {  // scene coordinates: offsets from the pair's origin
    b[2 * k] = box.empty() ? 0.0 : box.min[k] - e2.origin()[k];
    b[2 * k + 1] = box.empty() ? 0.0 : box.max[k] - e2.origin()[k];
  }
  render::setObliqueView(view1_->renderer()->GetActiveCamera(), b);
  setWindowTitle(QString("dc3dcd studio — %1").arg(name(doc_.pair->path2)));
}

void StudioWindow::showClusters(bool newPair) {
  if (!doc_.clusters || !doc_.pair) return;
  // Big clouds: the decimated display and the drag preview keep every cluster represented (a
  // geometry rebuild once per clustering; highlighting only rewrites colours).
  const PointCloud& e1 = doc_.pair->pair->epoch1();
  const PointCloud& e2 = doc_.pair->pair->epoch2();
  const auto& ids2 = doc_.clusters->clusterOfPoint;
  if (newPair || (view2_->scene() && view2_->scene()->previewActor()))
    view2_->setCloud(e2, render::representativeIndex(ids2, render::kDefaultDisplayBudget), ids2);
  if (newPair || (view1_->scene() && view1_->scene()->previewActor()))
    view1_->setCloud(e1, render::representativeIndex(doc_.clusterOf1, render::kDefaultDisplayBudget), doc_.clusterOf1);
}

// The parts observe the installed session: models first (ReviewSession::ListenerRole), then the
// window's fan-out below.
void StudioWindow::observeSession() {
  ReviewSession* s = doc_.session.get();
  if (!s) {
    if (doc_.pair) clustersPanel_->setClassButtons(actions_->rebuildClassActions());
    return;
  }
  sessionToken_ = s->addListener([this](const ReviewChange& c) { onSessionChange(c); });
  clustersPanel_->setSession(s);
  groups_->setSession(s);
  groups_->refresh();
  clustersPanel_->setClassButtons(actions_->rebuildClassActions());
  painter_->restoreFromSession();
  sessions_->rememberRecent();
}

void StudioWindow::onSessionChange(const ReviewChange& change) {
  if (change.has(ReviewChange::SaveFailed))
    showMessage("autosave failed: " + QString::fromStdString(doc_.session->saveError()), 10000);
  bool redraw = false;
  if (change.has(ReviewChange::Clusters)) {  // a split or its undo: new per-point ids (pointIdsChanged)
    groups_->followSplits();
  } else if (change.has(ReviewChange::Mapping) && painter_->mode() == render::ColorMode::ChangeClass) {
    painter_->recolor();
    redraw = true;
  }
  if (change.has(ReviewChange::Groups) || change.has(ReviewChange::Order) || change.has(ReviewChange::Clusters) ||
      change.has(ReviewChange::Mapping))
    groups_->refresh();
  else if (change.has(ReviewChange::Cursor))
    groups_->refresh(false);
  const ReviewSession* s = doc_.session.get();
  if (change.has(ReviewChange::Cursor) || redraw) {
    painter_->highlight(change.has(ReviewChange::Cursor) && painter_->autoFrame());
  } else if (change.has(ReviewChange::Mapping) && s->current() &&
             std::count(change.clusters.begin(), change.clusters.end(), *s->current())) {
    painter_->updateInfo();  // the current cluster was named without the cursor moving (a group, the rest)
    painter_->render();
  }
  updateActions();
  updateStatus();
}

// A row chosen in the table or the tree: its cluster becomes the current one (once, not again
// when the table follows the cursor back).
void StudioWindow::followRow(int clusterId) {
  if (!doc_.session || (doc_.session->current() && *doc_.session->current() == clusterId)) return;
  act([&] { doc_.session->setCurrent(clusterId); });
}

void StudioWindow::act(const std::function<void()>& command) {
  if (!doc_.session) return;
  painter_->beginCommand(true);
  try {
    command();
  } catch (const std::exception& e) {
    showMessage(e.what(), 6000);
    lastError_ = e.what();
  } catch (...) {
    showError("Review", "unexpected error");
  }
  // An observer's failure (the table, the views) is a message, never a half-updated window.
  if (doc_.session) {
    const std::string failed = doc_.session->takeListenerError();
    if (!failed.empty()) showError("Display", QString::fromStdString(failed));
  }
  painter_->endCommand();
}

QString StudioWindow::progressLine() const {
  return doc_.session ? QString::fromStdString(doc_.session->progressText()) : QString();
}

void StudioWindow::updateActions() { actions_->update(busy()); }

void StudioWindow::updateStatus() {
  QString hint;
  if (doc_.session) {
    QString line = progressLine();
    if (!doc_.session->saveError().empty()) line += "   ⚠ autosave failed";
    progressLabel_->setText(line);
  } else if (doc_.pair) {
    hint = "no clusters: open a clusters file (Ctrl+Shift+O) or run k-means (Ctrl+K)";
    progressLabel_->setText(hint);
  } else {
    progressLabel_->setText("Open two epochs (Ctrl+O) or drop them on the window.  ? shows the keys.");
  }
  clustersPanel_->updateSummary(hint);
}

void StudioWindow::showError(const QString& title, const QString& message) {
  lastError_ = message;
  statusBar()->showMessage(title + ": " + message, 10000);
  if (!dialogs_) return;
  auto* box = new QMessageBox(QMessageBox::Warning, title, message, QMessageBox::Ok, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();  // window-modal, does not block the event loop
}

void StudioWindow::showMessage(const QString& text, int milliseconds) { statusBar()->showMessage(text, milliseconds); }

void StudioWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void StudioWindow::dropEvent(QDropEvent* event) {
  QStringList files;
  for (const QUrl& u : event->mimeData()->urls())
    if (u.isLocalFile()) files << u.toLocalFile();
  if (files.size() == 1 && files[0].endsWith(".json", Qt::CaseInsensitive)) openSession(files[0]);
  else if (files.size() == 1 && doc_.pair) openClusters(files[0]);
  else if (files.size() == 2) open(files[0], files[1]);
  else if (files.size() == 3) open(files[0], files[1], files[2]);
  else showError("Drop", "Drop two epochs (and optionally a clusters file), a clusters file, or a session (.json).");
  event->acceptProposedAction();
}

void StudioWindow::closeEvent(QCloseEvent* event) {
  jobs_->cancelAndWait();
  if (doc_.session && !doc_.session->path().empty()) {
    try {
      doc_.session->save();
    } catch (const std::exception& e) {
      if (dialogs_ && QMessageBox::question(this, "Save failed", QString("%1\nQuit anyway?").arg(e.what())) !=
                          QMessageBox::Yes) {
        event->ignore();
        return;
      }
    }
  }
  event->accept();
}

void StudioWindow::resizeEvent(QResizeEvent* event) {
  QMainWindow::resizeEvent(event);
  if (overlay_ && overlay_->isVisible()) overlay_->centreInParent();
}

bool StudioWindow::busy() const { return jobs_->busy() || queuedJob_.has_value(); }

QString StudioWindow::jobText() const { return jobs_->busy() ? jobs_->phaseText() : jobLabel_->text(); }

void StudioWindow::cancelJob() {
  queuedJob_.reset();
  jobs_->cancel();
}

bool StudioWindow::refuseWhileBusy() {
  if (!busy()) return false;
  showError("Busy", "Wait for \"" + jobs_->title() + "\" to finish or cancel it.");
  return true;
}

void StudioWindow::startJob(const QString& title, std::function<Apply(Progress&)> work) {
  if (refuseWhileBusy()) return;
  jobBar_->setValue(0);
  jobBar_->setFormat(title + " %p%");
  jobLabel_->setText(title + "…");
  jobBar_->show();
  cancelButton_->show();
  jobs_->start(title, std::move(work));
  updateActions();
}

void StudioWindow::startJobWhenFree(const QString& title, std::function<Apply(Progress&)> work) {
  if (jobs_->busy()) {
    queuedJob_.emplace(title, std::move(work));  // the latest ask replaces an earlier one
    updateActions();
    return;
  }
  queuedJob_.reset();
  startJob(title, std::move(work));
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
  sessions_->endOfJob(ok);
  updateActions();
  updateStatus();
  emit jobFinished(ok, message);
  if (queuedJob_ && !jobs_->busy()) {
    auto [queuedTitle, work] = std::move(*queuedJob_);
    queuedJob_.reset();
    startJob(queuedTitle, std::move(work));
  }
}

}  // namespace dc3dcd::ui
