#include "studio/session_controller.h"

#include <QDockWidget>
#include <QFileInfo>
#include <QMenu>
#include <QSettings>
#include <QTimer>

#include <filesystem>

#include "common/error.h"
#include "review/class_map_clusters.h"
#include "review/session_files.h"
#include "review/work_folder.h"
#include "studio/studio_parts.h"
#include "studio/view_painter.h"
#include "views/training_curves.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"

namespace dc3dcd::ui {

namespace fs = std::filesystem;
using Apply = StudioCommands::Apply;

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

// A worker's result for the GUI thread: clusters and a session, moved (never copied) when installed.
Apply installLater(StudioCommands& commands, std::shared_ptr<LoadedPair> pair, std::shared_ptr<LoadedClusters> clusters,
                   std::unique_ptr<ReviewSession> session) {
  auto shared = std::make_shared<std::unique_ptr<ReviewSession>>(std::move(session));
  return [&commands, pair, clusters, shared] {
    commands.install(pair ? std::optional<LoadedPair>(std::move(*pair)) : std::nullopt,
                     clusters ? std::optional<LoadedClusters>(std::move(*clusters)) : std::nullopt, std::move(*shared));
  };
}
}  // namespace

SessionController::SessionController(StudioDocument& doc, StudioCommands& commands, ViewPainter& painter,
                                     TrainingCurves* curves, QDockWidget* trainingPanel, QObject* parent)
    : QObject(parent), doc_(doc), commands_(commands), painter_(painter), curves_(curves), trainingPanel_(trainingPanel) {}

bool SessionController::needsPair() {
  if (doc_.pair) return false;
  commands_.showError("No epochs", "Open two epochs first (Ctrl+O).");
  return true;
}

void SessionController::open(const QString& epoch1, const QString& epoch2, const QString& clusters,
                             const QString& session) {
  const std::string e1 = epoch1.toStdString(), e2 = epoch2.toStdString(), cl = clusters.toStdString(),
                    sp = session.toStdString();
  const ClassSchema schema = doc_.schema;
  const std::string registration = doc_.registration;
  commands_.startJob("Loading", [this, e1, e2, cl, sp, schema, registration](Progress& p) -> Apply {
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
      if (s) {  // resume: the ids again (checked), the table from the session, its splits replayed here
        clusters = std::make_shared<LoadedClusters>(
            resumedClusters(*s, readPerPointValues(cl, s->inputs().clustersAttribute), pair->pair->epoch2().size(), cl));
        applySessionSplits(*s, *pair->pair, *clusters);
      } else {
        clusters = std::make_shared<LoadedClusters>(loadClustersJob(*pair, cl, clP));
        s = std::make_unique<ReviewSession>(ReviewSession::create(inputsOf(*pair, cl), schema, clusters->stats, sessionPath));
      }
    }
    return installLater(commands_, pair, clusters, std::move(s));
  });
}

void SessionController::openSession(const QString& sessionPath) {
  const std::string sp = sessionPath.toStdString();
  commands_.startJob("Resuming", [this, sp](Progress& p) -> Apply {
    auto s = std::make_unique<ReviewSession>(ReviewSession::load(sp));
    const ReviewInputs in = locatedInputs(*s);  // as apply-mapping and refine find them
    SubProgress pairP(p, 0.0, 0.9);
    auto pair = std::make_shared<LoadedPair>(loadPairJob(in.epoch1, in.epoch2, pairP, in.registration));
    auto c = std::make_shared<LoadedClusters>(
        resumedClusters(*s, readPerPointValues(in.clusters, in.clustersAttribute), pair->pair->epoch2().size(), in.clusters));
    applySessionSplits(*s, *pair->pair, *c);
    return installLater(commands_, pair, c, std::move(s));
  });
}

void SessionController::openClusters(const QString& clustersPath) {
  if (needsPair()) return;
  const std::string cl = clustersPath.toStdString();
  std::shared_ptr<const LoadedPair> pair = doc_.pair;
  const ClassSchema schema = doc_.schema;
  commands_.startJob("Clusters", [this, pair, cl, schema](Progress& p) -> Apply {
    SessionChoice choice = chooseSession("", pair->path2, cl);
    auto clusters = std::make_shared<LoadedClusters>(loadClustersJob(*pair, cl, p));
    std::unique_ptr<ReviewSession> s;
    if (choice.existing) {
      s = std::make_unique<ReviewSession>(std::move(*choice.existing));
      *clusters = resumedClusters(*s, std::move(clusters->clusterOfPoint), pair->pair->epoch2().size(), cl);
      applySessionSplits(*s, *pair->pair, *clusters);
    } else {
      s = std::make_unique<ReviewSession>(ReviewSession::create(inputsOf(*pair, cl), schema, clusters->stats, choice.path));
    }
    return installLater(commands_, nullptr, clusters, std::move(s));
  });
}

void SessionController::runKMeans(int k, quint64 seed) {
  if (needsPair()) return;
  std::shared_ptr<const LoadedPair> pair = doc_.pair;
  const ClassSchema schema = doc_.schema;
  commands_.startJob(QString("k-means K=%1").arg(k), [this, pair, k, seed, schema](Progress& p) -> Apply {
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
      *clusters = resumedClusters(*s, std::move(clusters->clusterOfPoint), pair->pair->epoch2().size(), idsPath);
      applySessionSplits(*s, *pair->pair, *clusters);
    } else {
      s = std::make_unique<ReviewSession>(ReviewSession::create(inputsOf(*pair, idsPath), schema, clusters->stats, sessionPath));
    }
    return installLater(commands_, nullptr, clusters, std::move(s));
  });
}

std::function<void(const std::vector<EpochRecord>&)> SessionController::curvesFollowEpochs() {
  curves_->clear();
  // Shown now, before the worker starts: showing a dock re-lays the window out (~250 ms with two
  // OpenGL views on llvmpipe), which at the first epoch would stall the event loop mid-training
  // (bench_studio_train). A job that ends before its first epoch hides it again (endOfJob).
  trainingPanel_->show();
  // Each epoch's log, from the worker to the GUI thread (queued; dropped if the window is gone).
  return [this](const std::vector<EpochRecord>& log) {
    QMetaObject::invokeMethod(this, [this, log] {
      curves_->setLog(log);
      emit trainingEpoch(int(log.size()));
    }, Qt::QueuedConnection);
  };
}

TrainRequest SessionController::nextTrainRequest() const {
  TrainRequest r = lastTrain_ ? *lastTrain_ : TrainRequest{};
  if (!lastTrain_ && doc_.pair) r.outDir = defaultTrainDir(doc_.pair->path2);
  r.resume = hasTrainCheckpoint(r.outDir);
  return r;
}

void SessionController::train(const TrainRequest& request) {
  if (needsPair()) return;
  if (commands_.refuseWhileBusy()) return;
  lastTrain_ = request;
  std::shared_ptr<const LoadedPair> pair = doc_.pair;
  const ClassSchema schema = doc_.schema;
  const auto onEpoch = curvesFollowEpochs();
  commands_.startJob(request.resume ? "Training (resumed)" : "Training", [this, pair, request, schema, onEpoch](Progress& p) -> Apply {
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
        *clusters = resumedClusters(*s, std::move(clusters->clusterOfPoint), pair->pair->epoch2().size(), clusters->source);
        applySessionSplits(*s, *pair->pair, *clusters);
      } catch (const Error&) {
        s.reset();
        fs::rename(sessionPath, firstFreeNumbered(sessionPath + ".earlier-run", {""}));
      }
    }
    if (!s) {
      s = std::make_unique<ReviewSession>(ReviewSession::create(
          inputsOf(*pair, clusters->source), trained->schema ? *trained->schema : schema, clusters->stats, sessionPath));
      nameClassMapClusters(*s, trained->classOf);  // supervised: each class cluster named
    }
    Apply install = installLater(commands_, nullptr, clusters, std::move(s));
    return [this, install, trained] {
      curves_->setLog(trained->log);
      doc_.refinedClass2 = std::move(trained->networkClass);
      install();
      if (!doc_.refinedClass2.empty()) painter_.setMode(render::ColorMode::RefinedClass);
    };
  });
}

void SessionController::refineFromNames(const RefineRequest& request) {
  if (!doc_.session || !doc_.pair) {
    commands_.showError("No session", "Open a pair with its clusters and name some of them first.");
    return;
  }
  if (commands_.refuseWhileBusy()) return;
  RefineRequest r = request;
  r.sessionPath = doc_.session->path();
  try {
    doc_.session->save();  // refine reads the names from the file, as `dc3dcd refine SESSION` does
  } catch (const std::exception& e) {
    commands_.showError("Refine", e.what());
    return;
  }
  std::shared_ptr<const LoadedPair> pair = doc_.pair;
  const auto onEpoch = curvesFollowEpochs();
  commands_.startJob("Refining from the names", [this, pair, r, onEpoch](Progress& p) -> Apply {
    auto refined = std::make_shared<RefinedReview>(refineReviewJob(*pair, r, p, onEpoch));
    return [this, refined] {
      doc_.refinedClass2 = std::move(refined->networkClass);
      curves_->setLog(refined->log);
      commands_.install(std::nullopt, std::move(refined->clusters), std::move(refined->session));
      painter_.setMode(render::ColorMode::RefinedClass);
      commands_.showMessage(QString("Refined: %1 % of the named points kept their class, %2 clusters split; "
                                    "reviewing %3 (the first session is unchanged)")
                                .arg(100.0 * refined->agreement, 0, 'f', 1).arg(refined->splitClusters)
                                .arg(QString::fromStdString(refined->base + ".session.json")), 15000);
    };
  });
}

void SessionController::startExport(const ExportRequest& req) {
  if (!doc_.session || !doc_.pair || !doc_.clusters) return;
  int unnamed = 0;
  for (auto id : doc_.session->reviewOrder()) unnamed += doc_.session->classOf(id) == kUnassigned;
  if (unnamed > 0 && !req.allowUnassigned) {
    const QString message = QString("%1 of %2 clusters are not named yet: name them (Shift+N goes to the next "
                                    "unnamed one), or export with \"Write their points as unassigned (255)\".")
                                .arg(unnamed).arg(doc_.session->reviewOrder().size());
    commands_.showError("Export blocked", message);
    // Reported like a job's end (after the caller returns), so callers handle one path.
    QTimer::singleShot(0, this, [this, message] { emit exportRefused(message); });
    return;
  }
  const QString base = baseOf(req.lasPath);
  nlohmann::json snapshots = nlohmann::json::array();
  if (req.snapshots) {
    try {
      painter_.saveSnapshots(base + ".epoch1.png", base + ".epoch2.png");
      snapshots = {(base + ".epoch1.png").toStdString(), (base + ".epoch2.png").toStdString()};
    } catch (const std::exception& e) {
      commands_.showError("Snapshot failed", e.what());
    }
  }
  auto pair = doc_.pair->pair;
  auto ids = std::make_shared<std::vector<std::int32_t>>(doc_.clusters->clusterOfPoint);
  const ChangeMapping mapping = doc_.session->changeMapping();
  ChangeMapExportOptions o;
  o.lasPath = req.lasPath.toStdString();
  if (req.writeMapping) o.mappingPath = (base + ".mapping.json").toStdString();
  if (req.writeReport) o.reportPath = (base + ".report.json").toStdString();
  o.rewriteClassification = req.rewriteClassification;
  o.allowUnassigned = req.allowUnassigned;
  o.command = "studio export";
  o.config = {{"session", doc_.session->path()}, {"snapshots", snapshots}};  // in the report's run record
  const bool truth = req.scoreAgainstTruth && pair->epoch2().has(attr::ChangeLabel);
  commands_.startJob("Export", [this, pair, ids, mapping, o, truth](Progress& p) mutable -> Apply {
    if (truth) {
      o.truth = integerValues(pair->epoch2(), attr::ChangeLabel);
      o.truthName = "label_ch of epoch 2";
    }
    const ChangeMapExportResult r = exportChangeMap(pair->epoch2(), *ids, mapping, o, p);
    const QString summary = QString("Wrote %1 (%2 points unassigned)").arg(QString::fromStdString(o.lasPath)).arg(qlonglong(r.unassignedPoints));
    return [this, summary] { commands_.showMessage(summary, 8000); };
  });
}

void SessionController::endOfJob(bool ok) {
  if (!ok && curves_->epochs() == 0) trainingPanel_->hide();  // nothing to show: no empty panel left
}

void SessionController::save() {
  if (!doc_.session) return;
  try {
    doc_.session->save();
    commands_.showMessage("saved " + QString::fromStdString(doc_.session->path()), 3000);
  } catch (const std::exception& e) {
    commands_.showError("Save failed", e.what());
  }
}

void SessionController::setRecentMenu(QMenu* menu) {
  recentMenu_ = menu;
  rebuildRecentMenu();
}

void SessionController::rememberRecent() {
  if (!doc_.session || doc_.session->path().empty()) return;
  QSettings settings;  // organisation and application names from main() (tests use their own)
  QStringList recent = settings.value("recentSessions").toStringList();
  const QString p = QFileInfo(QString::fromStdString(doc_.session->path())).absoluteFilePath();
  recent.removeAll(p);
  recent.prepend(p);
  while (recent.size() > 10) recent.removeLast();
  settings.setValue("recentSessions", recent);
  rebuildRecentMenu();
}

void SessionController::rebuildRecentMenu() {
  if (!recentMenu_) return;
  recentMenu_->clear();
  const QStringList recent = QSettings().value("recentSessions").toStringList();
  for (const QString& p : recent) recentMenu_->addAction(p, this, [this, p] { openSession(p); });
  recentMenu_->setEnabled(!recent.isEmpty());
}

}  // namespace dc3dcd::ui
