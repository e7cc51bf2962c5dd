// StudioWindow's coarse-to-fine review: the Groups tab (tree of groups, naming, merging), splitting
// a cluster, and the per-point ids the views draw once splits are in force.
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
#include "review/cluster_split.h"
#include "review/cluster_tree.h"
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
  auto cut = [this, groups] {
    refreshGroupTree();
    tabs_->setCurrentIndex(1);
  };
  if (session_->hasTree()) {  // a new cut of the tree there is: cheap
    act([&] { session_->setGroupCount(groups); });
    cut();
    return;
  }
  // The first time, the tree itself (Ward over K clusters: ~0.45 s at K = 1000) is built in the
  // worker, on a copy of the table; the session takes it on the GUI thread.
  auto table = std::make_shared<const ClusterStatsTable>(session_->baseClusters());
  ReviewSession* expected = session_.get();
  startJob("Grouping the clusters", [this, table, groups, expected, cut](Progress& p) -> Apply {
    p.report(0.0, "tree of the clusters");
    auto tree = std::make_shared<ClusterTree>(ClusterTree::build(*table));
    return [this, tree, groups, expected, cut] {
      if (session_.get() != expected) return;  // another session opened meanwhile
      act([&] { session_->setTree(std::move(*tree), groups); });
      cut();
    };
  });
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
    appliedSplits_.clear();
  }
  const std::vector<const ClusterSplit*> splits = session_->splits();
  // A new split on top of those drawn (the S key): only its points move, the other splits are not
  // replayed over every point. Undo, redo and resume replay them all.
  const bool onTop = splits.size() == appliedSplits_.size() + 1 &&
                     std::equal(appliedSplits_.begin(), appliedSplits_.end(), splits.begin(),
                                [](const ClusterSplit& a, const ClusterSplit* b) { return a.ids == b->ids; });
  if (onTop)
    clusters_->clusterOfPoint = applySplits(*pair_->pair, std::move(clusters_->clusterOfPoint), {*splits.back()},
                                            session_->baseClusters().options);
  else
    clusters_->clusterOfPoint = session_->refinedClusterIds(*pair_->pair, *baseIds_);
  appliedSplits_.clear();
  for (const ClusterSplit* s : splits) appliedSplits_.push_back(*s);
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

}  // namespace dc3dcd::ui
