// StudioWindow's session controller: opening a pair, resuming a session, opening clusters, k-means,
// training, refine from the names and export, each a worker job (job_runner.h) whose result is
// installed on the GUI thread. The policy (which session file, resume checks, input paths) is
// core's: review/session_files.h.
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

namespace {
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

std::function<void(const std::vector<EpochRecord>&)> StudioWindow::curvesFollowEpochs() {
  curves_->clear();
  trainDock_->show();
  // Each epoch's log, from the worker to the GUI thread (queued; dropped if the window is gone).
  return [this](const std::vector<EpochRecord>& log) {
    QMetaObject::invokeMethod(this, [this, log] {
      curves_->setLog(log);
      emit trainingEpoch(int(log.size()));
    }, Qt::QueuedConnection);
  };
}

void StudioWindow::train(const TrainRequest& request) {
  if (!pair_) {
    showError("No epochs", "Open two epochs first (Ctrl+O).");
    return;
  }
  if (busy()) {
    showError("Busy", "Wait for \"" + jobs_->title() + "\" to finish or cancel it.");
    return;
  }
  lastTrain_ = request;
  std::shared_ptr<const LoadedPair> pair = pair_;
  const ClassSchema schema = schema_;
  const auto onEpoch = curvesFollowEpochs();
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
    showError("Busy", "Wait for \"" + jobs_->title() + "\" to finish or cancel it.");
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
  const auto onEpoch = curvesFollowEpochs();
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

}  // namespace dc3dcd::ui
