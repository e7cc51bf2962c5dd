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
// Where things live (one room per concern): studio_window.cpp composition and data install;
// studio_actions.cpp every action and key (what "3" does: assignHotkey); studio_session.cpp
// open/resume/k-means/train/refine/export; studio_groups.cpp the Groups tab and splits;
// studio_colors.cpp colour modes, highlight and drawing; job_runner.h the worker; shortcut_overlay.h
// the '?' card; session policy in core (review/session_files.h).
#pragma once

#include <QElapsedTimer>
#include <QMainWindow>
#include <functional>
#include <memory>
#include <optional>

#include "eval/class_schema.h"
#include "jobs/qt_progress.h"
#include "jobs/refine_review_job.h"
#include "jobs/studio_jobs.h"
#include "jobs/train_job.h"
#include "studio/job_runner.h"
#include "render/point_colors.h"
#include "review/review_session.h"

class QAction;
class QComboBox;
class QDoubleSpinBox;
class QCheckBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTableView;
class QTreeView;
class QTabWidget;
class QSortFilterProxyModel;
class QVBoxLayout;
class QMenu;
class QDockWidget;

namespace dc3dcd::ui {

class CloudView;
class ClusterTableModel;
class GroupTreeModel;
class ShortcutOverlay;
class TrainingCurves;

struct ExportRequest {
  QString lasPath;
  bool writeMapping = true, writeReport = true, snapshots = true;
  bool rewriteClassification = false;
  bool allowUnassigned = false;   // false: unnamed clusters block the export
  bool scoreAgainstTruth = false; // epoch 2's label_ch, when present
};

class StudioWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit StudioWindow(QWidget* parent = nullptr);
  ~StudioWindow() override;

  // Dialogs for errors and confirmations (off in tests: errors go to lastError() only).
  void setDialogsEnabled(bool on) { dialogs_ = on; }
  // The schema of new sessions (a loaded session keeps its own).
  void setSchema(const ClassSchema& schema) { schema_ = schema; }
  // How epoch 2 is aligned on epoch 1 when a pair is opened for a new session: "" (as read),
  // "vertical", "icp" or "gicp" (--register); a resumed session keeps the one it was made with.
  void setRegistration(const std::string& method) { registration_ = method; }
  // The schema dialog's result for the current session (ReviewSession::setSchema: refused, with a
  // message, when it drops a code in use); rebuilds the class keys and buttons.
  bool applySchema(const ClassSchema& schema);

  // Each starts a worker job and returns at once; jobFinished() tells the end.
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
  const std::vector<std::int32_t>& refinedClasses() const { return refinedClass2_; }
  void cancelJob();

  bool busy() const;
  ReviewSession* session() const { return session_.get(); }
  const LoadedPair* pair() const { return pair_.get(); }
  const LoadedClusters* clusters() const { return clusters_ ? &*clusters_ : nullptr; }
  CloudView* view1() const { return view1_; }
  CloudView* view2() const { return view2_; }
  QTableView* table() const { return table_; }
  TrainingCurves* curves() const { return curves_; }
  // Coarse to fine (the Groups tab): the session's groups as a tree.
  QTreeView* groupTree() const { return tree_; }
  GroupTreeModel* groupModel() const { return groupModel_; }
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
  render::ColorMode colorMode() const { return mode_; }
  void setColorMode(render::ColorMode mode);
  double lastRedrawMs() const { return lastRedrawMs_; }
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
  using Apply = JobRunner::Apply;
  void startJob(const QString& title, std::function<Apply(Progress&)> work);
  void jobDone(const JobRunner::Result& result);
  // Clears and shows the Training panel; the returned callback (for a worker's onEpoch) redraws
  // its curves on the GUI thread after every epoch.
  std::function<void(const std::vector<EpochRecord>&)> curvesFollowEpochs();

  void buildUi();
  void buildActions();
  void buildClassButtons();
  void installData(std::optional<LoadedPair> pair, std::optional<LoadedClusters> clusters,
                   std::unique_ptr<ReviewSession> session);
  void onSessionChange(const ReviewChange& change);
  void buildGroupsTab(class QVBoxLayout* layout);
  void refreshGroupTree(bool reset = true);  // false: only the current row follows the cursor
  void nameCurrentGroup(int classCode);
  // The per-point cluster ids with the session's splits applied (from the clusters file's ids).
  void applySplitsToPoints();
  void mapClustersToEpoch1();
  void recolor();
  void highlight(bool frame);
  void updateViewInfo();
  void frameCurrent();
  void renderViews();
  void setPreview(bool on);
  void updateStatus();
  void updateActions();
  void showError(const QString& title, const QString& message);
  void rememberRecent();
  void rebuildRecentMenu();
  void saveViewToSession();
  void restoreViewFromSession();
  void assignHotkey(int classCode);
  void followRow(int clusterId);
  void act(const std::function<void()>& f);  // runs a session command, times the redraw, reports errors

  // Data (GUI thread only).
  // Shared with the jobs that read it (k-means, a clusters file, training): its per-point vectors
  // are 10 M long at 10 M points, never copied.
  std::shared_ptr<const LoadedPair> pair_;
  std::optional<LoadedClusters> clusters_;
  std::unique_ptr<ReviewSession> session_;
  int sessionToken_ = 0;
  ClassSchema schema_ = ClassSchema::urb3dcd();
  std::string registration_;
  std::vector<std::int32_t> clusterOf1_, classOf2_, classOf1_;
  std::vector<std::uint8_t> base1_, base2_;  // recolor's colours, handed to the views
  render::ColorMode mode_ = render::ColorMode::Elevation;
  render::ColorScale scale2_;
  float pointSize_ = 2.0f;
  bool autoFrame_ = true;

  // Jobs.
  JobRunner* jobs_ = nullptr;

  // Widgets.
  CloudView *view1_ = nullptr, *view2_ = nullptr;
  QTableView* table_ = nullptr;
  ClusterTableModel* model_ = nullptr;
  QSortFilterProxyModel* proxy_ = nullptr;
  QWidget* classPanel_ = nullptr;
  QVBoxLayout* classLayout_ = nullptr;
  QLabel *progressLabel_ = nullptr, *clusterLabel_ = nullptr, *jobLabel_ = nullptr;
  QProgressBar* jobBar_ = nullptr;
  QPushButton* cancelButton_ = nullptr;
  QComboBox* colorCombo_ = nullptr;
  QDoubleSpinBox* pointSizeSpin_ = nullptr;
  QCheckBox* edlCheck_ = nullptr;
  QSpinBox *kSpin_ = nullptr, *seedSpin_ = nullptr;
  ShortcutOverlay* overlay_ = nullptr;
  QMenu* recentMenu_ = nullptr;
  QList<QAction*> classActions_;
  QAction* trainAct_ = nullptr;
  QAction* refineAct_ = nullptr;
  std::vector<std::int32_t> refinedClass2_;  // refine's class per epoch-2 point (empty: none)
  QTabWidget* tabs_ = nullptr;
  QTreeView* tree_ = nullptr;
  GroupTreeModel* groupModel_ = nullptr;
  QComboBox* orderCombo_ = nullptr;
  QSpinBox* groupSpin_ = nullptr;
  QList<QAction*> groupActions_;
  QAction *acceptAct_ = nullptr, *acceptAllAct_ = nullptr, *splitAct_ = nullptr, *mergeAct_ = nullptr,
          *openGroupAct_ = nullptr;
  // The clusters file's per-point ids, kept once the session has splits (clusters_ holds the
  // refined ids the views draw).
  std::shared_ptr<const std::vector<std::int32_t>> baseIds_;
  std::vector<ClusterSplit> appliedSplits_;  // the splits clusters_ has applied, in order
  QDockWidget* trainDock_ = nullptr;
  TrainingCurves* curves_ = nullptr;
  std::optional<TrainRequest> lastTrain_;
  QAction *openAct_ = nullptr, *openClustersAct_ = nullptr, *openSessionAct_ = nullptr, *kmeansAct_ = nullptr,
          *saveAct_ = nullptr, *exportAct_ = nullptr, *undoAct_ = nullptr, *redoAct_ = nullptr,
          *nextAct_ = nullptr, *prevAct_ = nullptr, *nextUnnamedAct_ = nullptr, *unassignAct_ = nullptr,
          *frameAct_ = nullptr, *helpAct_ = nullptr, *colorAct_ = nullptr, *schemaAct_ = nullptr;

  bool dialogs_ = true;
  QString lastError_;
  QElapsedTimer actionClock_;
  bool timing_ = false;
  double lastRedrawMs_ = 0;
  // After a key: draw the previews at once, the full clouds when the keys pause.
  bool quickRender_ = false;
  class QTimer* settleTimer_ = nullptr;
  double lastApplyMs_ = 0;
};

}  // namespace dc3dcd::ui
