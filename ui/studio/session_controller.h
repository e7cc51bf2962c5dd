// The studio's session controller: everything that opens, makes or writes a review, each as a
// worker job whose result the window installs — open a pair (with its clusters and session:
// explicit, else the default beside epoch 2, resumed when it reviews the same clusters), resume
// a session file, open another clusters file, k-means, DC3DCD or supervised training (the CLI's
// `train`/`run`, the Training panel's curves after every epoch), refine from the analyst's names
// (a second session), the export, saving, and the recent sessions. Where a session file is and
// what it may resume is core's policy (review/session_files.h); this part only runs it.
#pragma once

#include <QObject>
#include <QString>
#include <optional>

#include "jobs/refine_review_job.h"
#include "jobs/train_job.h"
#include "studio/studio_document.h"

class QDockWidget;
class QMenu;

namespace dc3dcd::ui {

class TrainingCurves;
class ViewPainter;

struct ExportRequest {
  QString lasPath;
  bool writeMapping = true, writeReport = true, snapshots = true;
  bool rewriteClassification = false;
  bool allowUnassigned = false;   // false: unnamed clusters block the export
  bool scoreAgainstTruth = false; // epoch 2's label_ch, when present
};

class SessionController : public QObject {
  Q_OBJECT
 public:
  SessionController(StudioDocument& doc, StudioCommands& commands, ViewPainter& painter, TrainingCurves* curves,
                    QDockWidget* trainingPanel, QObject* parent);

  void open(const QString& epoch1, const QString& epoch2, const QString& clusters = {}, const QString& session = {});
  void openSession(const QString& sessionPath);
  void openClusters(const QString& clusters);
  void runKMeans(int k, quint64 seed);
  void train(const TrainRequest& request);
  // The last training's request, else the defaults for the loaded pair (its run folder beside
  // epoch 2), with `resume` set when that folder holds a checkpoint.
  TrainRequest nextTrainRequest() const;
  void refineFromNames(const RefineRequest& request = {});
  void startExport(const ExportRequest& request);
  void save();
  // A worker job ended (ok or not): a training or refine that failed before its first epoch
  // leaves no empty Training panel.
  void endOfJob(bool ok);

  // The File menu's recent sessions (filled now and after every session opened).
  void setRecentMenu(QMenu* menu);
  void rememberRecent();

 signals:
  // A training (or refine) epoch finished (the curves show `epochs` points).
  void trainingEpoch(int epochs);
  // The export was refused before it started (unnamed clusters): reported like a job's end.
  void exportRefused(const QString& message);

 private:
  bool needsPair();
  // The Training panel follows the worker's epochs (cleared and shown now): the callback for the
  // worker's onEpoch.
  std::function<void(const std::vector<EpochRecord>&)> curvesFollowEpochs();
  void rebuildRecentMenu();

  StudioDocument& doc_;
  StudioCommands& commands_;
  ViewPainter& painter_;
  TrainingCurves* curves_;
  QDockWidget* trainingPanel_;
  QMenu* recentMenu_ = nullptr;
  std::optional<TrainRequest> lastTrain_;
};

}  // namespace dc3dcd::ui
