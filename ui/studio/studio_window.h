// The studio's main window: two linked 3-D views (epoch 1 | epoch 2, one shared vtkCamera), the
// cluster table, the class buttons, the toolbar and the status line. It owns the loaded data and
// the core ReviewSession, OBSERVES the session (table, highlight, progress line) and sends it the
// analyst's commands (keys, buttons, table clicks). Every long operation — loading, clusters,
// k-means, export — runs in a worker thread with a progress bar and Cancel; an error is a dialog
// with the reader's one-line message (or, with dialogs off, lastError()), never a crash.
//
// Keys (application-wide: they win wherever the focus is, VTK's own key bindings are off):
// digit = class with that hotkey + next, N/Space next, P/Backspace previous, Shift+N next unnamed,
// U unassign, Ctrl+Z / Ctrl+Shift+Z undo / redo, F frame, C next colour mode, Ctrl+S save,
// Ctrl+E export, Ctrl+O open, Ctrl+R refine from my names, ? / F1 shortcut overlay.
//
// The window is a thin composition of named parts, each in its own file (a newcomer's map):
//   studio_actions.h     every action, menu entry and key (what "3" does: assignHotkey)
//   view_painter.h       colour modes, the highlight, framing, point size, the draw
//   clusters_panel.h     the cluster table, the summary line, the class buttons
//   groups_panel.h       the Groups tab (coarse to fine), splits, the split ids the views draw
//   session_controller.h open / resume / k-means / train / refine / export / save, recent files
//   job_runner.h         the one worker job at a time (progress, cancel, result to the GUI thread)
//   shortcut_overlay.h   the '?' keys card
//   studio_document.h    what the parts share: the document and the window's commands
// This file's .cpp installs a job's result (views, panels), follows the session's changes, and
// keeps the status bar. Session policy is core's (review/session_files.h).
#pragma once

#include <QElapsedTimer>
#include <QMainWindow>
#include <functional>
#include <memory>
#include <optional>

#include "render/point_colors.h"
#include "studio/job_runner.h"
#include "studio/session_controller.h"
#include "studio/studio_document.h"

class QDockWidget;
class QLabel;
class QProgressBar;
class QPushButton;
class QTableView;
class QTreeView;

namespace dc3dcd::ui {

class CloudView;
class ClustersPanel;
class GroupTreeModel;
class GroupsPanel;
class ShortcutOverlay;
class StudioActions;
class TrainingCurves;
class ViewPainter;

class StudioWindow : public QMainWindow, private StudioCommands {
  Q_OBJECT
 public:
  explicit StudioWindow(QWidget* parent = nullptr);
  ~StudioWindow() override;

  // Dialogs for errors and confirmations (off in tests: errors go to lastError() only).
  void setDialogsEnabled(bool on) { dialogs_ = on; }
  // The schema of new sessions (a loaded session keeps its own).
  void setSchema(const ClassSchema& schema) { doc_.schema = schema; }
  // How epoch 2 is aligned on epoch 1 when a pair is opened for a new session: "" (as read),
  // "vertical", "icp" or "gicp" (--register); a resumed session keeps the one it was made with.
  void setRegistration(const std::string& method) { doc_.registration = method; }
  // The schema dialog's result for the current session (ReviewSession::setSchema: refused, with a
  // message, when it drops a code in use); rebuilds the class keys and buttons.
  bool applySchema(const ClassSchema& schema);

  // Each starts a worker job and returns at once; jobFinished() tells the end (session_controller.h).
  // Opens a pair (and clusters, and the session: explicit, else the default beside epoch 2, which
  // is resumed when it exists and reviews the same clusters).
  void open(const QString& epoch1, const QString& epoch2, const QString& clusters = {}, const QString& session = {});
  // Resumes a session file: its inputs say which pair and clusters.
  void openSession(const QString& sessionPath);
  void openClusters(const QString& clusters);
  void runKMeans(int k, quint64 seed);
  // DC3DCD on the loaded pair (trainJob: the CLI's `run`, same files), the curves dock updated
  // after every epoch; when it ends, the predicted clusters open for review.
  void train(const TrainRequest& request);
  void startExport(const ExportRequest& request);
  // Review > Refine from my names (Ctrl+R): fine-tunes the model behind the clusters on the
  // session's names (jobs/refine_review_job.h), then opens the refined map as a second session
  // (its files numbered beside the first, which stays as it was) in the Refined class colours.
  void refineFromNames(const RefineRequest& request = {});
  // Refine's class per epoch-2 point since the last refine of this pair (empty: none).
  const std::vector<std::int32_t>& refinedClasses() const { return doc_.refinedClass2; }
  void cancelJob();

  // A worker job runs (or waits to run: a split replay after undo).
  bool busy() const override;
  ReviewSession* session() const { return doc_.session.get(); }
  const LoadedPair* pair() const { return doc_.pair.get(); }
  const LoadedClusters* clusters() const { return doc_.clusters ? &*doc_.clusters : nullptr; }
  CloudView* view1() const { return view1_; }
  CloudView* view2() const { return view2_; }
  QTableView* table() const;
  TrainingCurves* curves() const { return curves_; }
  // Coarse to fine (the Groups tab): the session's groups as a tree.
  QTreeView* groupTree() const;
  GroupTreeModel* groupModel() const;
  // Cuts the clusters into `groups` groups (builds the session's tree the first time).
  void groupClusters(int groups);
  // Splits the current cluster into `parts` sub-clusters (planned in a worker thread, applied
  // through the session: undoable).
  void splitCurrent(int parts = 2);
  // Merges the groups selected in the tree (two or more), one undoable command per merge.
  void mergeSelectedGroups();
  // The running job's phase and, once it can be estimated, the time left ("… — 1 min 20 s left").
  QString jobText() const;
  QString lastError() const { return lastError_; }
  QString progressLine() const;
  render::ColorMode colorMode() const;
  void setColorMode(render::ColorMode mode);
  double lastRedrawMs() const;
  // GUI-thread time spent installing the last job's result (views, table), ms.
  double lastApplyMs() const { return lastApplyMs_; }
  // The highlight masks currently drawn (1 per displayed point): what tests check.
  std::vector<std::uint8_t> highlightMask2() const;
  std::vector<std::uint8_t> highlightMask1() const;
  bool overlayVisible() const;
  // Writes both views as PNG (the report's pictures).
  void saveSnapshots(const QString& path1, const QString& path2);

 signals:
  // A worker's result reached the GUI thread (it is installed next, then jobFinished()).
  void jobResultArrived();
  void jobFinished(bool ok, const QString& message);
  void sessionStarted();
  void redrawn(double milliseconds);
  // A training epoch finished (the curves show `epochs` points).
  void trainingEpoch(int epochs);

 protected:
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;
  void closeEvent(QCloseEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  // StudioCommands: what the parts ask of the window.
  void act(const std::function<void()>& command) override;
  void startJob(const QString& title, std::function<Apply(Progress&)> work) override;
  void startJobWhenFree(const QString& title, std::function<Apply(Progress&)> work) override;
  bool refuseWhileBusy() override;
  void showError(const QString& title, const QString& message) override;
  void showMessage(const QString& text, int milliseconds) override;
  void install(std::optional<LoadedPair> pair, std::optional<LoadedClusters> clusters,
               std::unique_ptr<ReviewSession> session) override;

  void buildUi();
  void buildStatusBar();
  void showPair(bool buildViews);      // a new pair: titles, camera (and the views, without clusters)
  void showClusters(bool newPair);     // new clusters: the views' geometry keeps every cluster
  void observeSession();               // the parts follow the installed session
  void jobDone(const JobRunner::Result& result);
  void onSessionChange(const ReviewChange& change);
  void followRow(int clusterId);
  void updateStatus();
  void updateActions();

  StudioDocument doc_;
  int sessionToken_ = 0;

  JobRunner* jobs_ = nullptr;
  // A job asked for while another ran (startJobWhenFree): started when that one ends.
  std::optional<std::pair<QString, std::function<Apply(Progress&)>>> queuedJob_;

  CloudView *view1_ = nullptr, *view2_ = nullptr;
  ViewPainter* painter_ = nullptr;
  GroupsPanel* groups_ = nullptr;
  ClustersPanel* clustersPanel_ = nullptr;
  SessionController* sessions_ = nullptr;
  StudioActions* actions_ = nullptr;
  ShortcutOverlay* overlay_ = nullptr;
  QDockWidget* trainDock_ = nullptr;
  TrainingCurves* curves_ = nullptr;
  QLabel *progressLabel_ = nullptr, *jobLabel_ = nullptr;
  QProgressBar* jobBar_ = nullptr;
  QPushButton* cancelButton_ = nullptr;

  bool dialogs_ = true;
  QString lastError_;
  double lastApplyMs_ = 0;
};

}  // namespace dc3dcd::ui
