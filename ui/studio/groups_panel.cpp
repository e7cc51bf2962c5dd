#include "studio/groups_panel.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>
#include <QTreeView>
#include <QVBoxLayout>

#include <algorithm>

#include "review/cluster_tree.h"
#include "studio/group_tree_model.h"

namespace dc3dcd::ui {

GroupsPanel::GroupsPanel(StudioDocument& doc, StudioCommands& commands, QWidget* parent)
    : QWidget(parent), doc_(doc), commands_(commands) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 4, 0, 0);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel("Order"));
  orderCombo_ = new QComboBox;
  orderCombo_->addItem("biggest first", int(ReviewOrder::BiggestFirst));
  orderCombo_->addItem("least confident first", int(ReviewOrder::LeastConfidentFirst));
  orderCombo_->addItem("most unexplained first", int(ReviewOrder::MostUnexplainedFirst));
  orderCombo_->setToolTip("Review order of the clusters and groups (saved in the session)");
  connect(orderCombo_, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (!doc_.session || i < 0) return;
    commands_.act([&] { doc_.session->setReviewOrder(ReviewOrder(orderCombo_->itemData(i).toInt())); });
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
  model_ = new GroupTreeModel(this);
  tree_ = new QTreeView;
  tree_->setModel(model_);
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
    if (idx.isValid()) emit clusterChosen(model_->data(idx, GroupTreeModel::ClusterIdRole).toInt());
  });
  auto openState = [this](const QModelIndex& idx, bool open) {
    if (!doc_.session || !idx.isValid() || idx.parent().isValid()) return;
    const int g = model_->data(idx, GroupTreeModel::GroupIdRole).toInt();
    if (doc_.session->isGroupOpen(g) != open) commands_.act([&] { doc_.session->setGroupOpen(g, open); });
  };
  connect(tree_, &QTreeView::expanded, this, [openState](const QModelIndex& i) { openState(i, true); });
  connect(tree_, &QTreeView::collapsed, this, [openState](const QModelIndex& i) { openState(i, false); });
}

void GroupsPanel::setSession(ReviewSession* session) { model_->setSession(session); }

void GroupsPanel::refresh(bool reset) {
  const ReviewSession* s = doc_.session.get();
  QSignalBlocker block(tree_->selectionModel());
  if (reset) model_->refresh();
  if (!s) return;
  if (reset) {
    QSignalBlocker b(tree_);
    for (const ReviewGroup& g : s->groups())
      if (s->isGroupOpen(g.id)) tree_->expand(model_->indexOfGroup(g.id));
  }
  if (s->current()) {
    const QModelIndex idx = model_->indexOfCluster(*s->current());
    if (idx.isValid()) {
      tree_->selectionModel()->setCurrentIndex(idx, QItemSelectionModel::ClearAndSelect | QItemSelectionModel::Rows);
      tree_->scrollTo(idx);
    }
  }
  const int i = orderCombo_->findData(int(s->reviewOrderKind()));
  QSignalBlocker b(orderCombo_);
  if (i >= 0) orderCombo_->setCurrentIndex(i);
}

void GroupsPanel::groupClusters(int groups) {
  if (!doc_.session) return;
  auto cut = [this] {
    refresh();
    emit shown();
  };
  if (doc_.session->hasTree()) {  // a new cut of the tree there is: cheap
    commands_.act([&] { doc_.session->setGroupCount(groups); });
    cut();
    return;
  }
  // The first time, the tree itself (Ward over K clusters: ~0.45 s at K = 1000) is built in the
  // worker, on a copy of the table; the session takes it on the GUI thread.
  auto table = std::make_shared<const ClusterStatsTable>(doc_.session->baseClusters());
  const std::uint64_t expected = doc_.installs;
  commands_.startJob("Grouping the clusters", [this, table, groups, expected, cut](Progress& p) -> StudioCommands::Apply {
    p.report(0.0, "tree of the clusters");
    auto tree = std::make_shared<ClusterTree>(ClusterTree::build(*table));
    return [this, tree, groups, expected, cut] {
      if (doc_.installs != expected) return;  // another session opened meanwhile
      commands_.act([&] { doc_.session->setTree(std::move(*tree), groups); });
      cut();
    };
  });
}

void GroupsPanel::nameCurrentGroup(int classCode) {
  commands_.act([&] {
    const std::int32_t g = doc_.session->currentGroup();
    if (g >= 0) doc_.session->nameGroup(g, classCode);
  });
}

void GroupsPanel::mergeSelectedGroups() {
  if (!doc_.session) return;
  std::vector<std::int32_t> groups;
  for (const QModelIndex& idx : tree_->selectionModel()->selectedRows()) {
    const int g = model_->data(idx, GroupTreeModel::GroupIdRole).toInt();
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  if (groups.size() < 2) {
    commands_.showMessage("Select two groups or more in the Groups tab (Ctrl+click), then M", 5000);
    return;
  }
  // Each merge keeps the smaller id: merge into the running result.
  commands_.act([&] {
    std::int32_t into = groups[0];
    for (std::size_t i = 1; i < groups.size(); ++i) {
      doc_.session->mergeGroups(into, groups[i]);
      into = std::min(into, groups[i]);
    }
  });
}

void GroupsPanel::splitCurrent(int parts) {
  if (!doc_.session || !doc_.session->current() || !doc_.pair || !doc_.clusters) return;
  SplitRequest request;
  request.sources = {*doc_.session->current()};
  request.parts = parts;
  request.seed = 1;
  request.firstNewId = doc_.session->nextClusterId();
  auto pair = doc_.pair->pair;
  auto ids = std::make_shared<const std::vector<std::int32_t>>(doc_.clusters->clusterOfPoint);
  const std::uint64_t expected = doc_.installs;
  commands_.startJob(QString("Split cluster %1").arg(request.sources[0]),
                     [this, pair, ids, request, expected](Progress& p) -> StudioCommands::Apply {
                       auto plan = std::make_shared<ClusterSplit>(planSplit(*pair, *ids, request, {}, p));
                       return [this, plan, expected] {
                         if (doc_.installs != expected) return;  // another session opened meanwhile
                         commands_.act([&] { doc_.session->split(*plan); });
                       };
                     });
}

void GroupsPanel::followSplits() {
  if (!doc_.session || !doc_.clusters || !doc_.pair) return;
  const std::vector<const ClusterSplit*> splits = doc_.session->splits();
  if (!doc_.baseIds) {
    if (splits.empty()) return;
    doc_.baseIds = std::make_shared<const std::vector<std::int32_t>>(doc_.clusters->clusterOfPoint);
    doc_.appliedSplits.clear();
  }
  auto drawn = [&](std::size_t n) {  // the first n splits are those drawn
    return std::equal(doc_.appliedSplits.begin(), doc_.appliedSplits.end(), splits.begin(),
                      [](const ClusterSplit& a, const ClusterSplit* b) { return a.ids == b->ids; }) &&
           doc_.appliedSplits.size() == n;
  };
  if (splits.size() >= doc_.appliedSplits.size() && drawn(splits.size())) return;  // in step
  // A new split on top of those drawn (the S key): only its points move.
  const bool onTop = splits.size() == doc_.appliedSplits.size() + 1 && drawn(splits.size() - 1);
  if (!onTop) {
    replaySplits();
    return;
  }
  doc_.clusters->clusterOfPoint = applySplits(*doc_.pair->pair, std::move(doc_.clusters->clusterOfPoint),
                                              {*splits.back()}, doc_.session->baseClusters().options);
  doc_.appliedSplits.push_back(*splits.back());
  doc_.mapClustersToEpoch1();
  emit pointIdsChanged();
}

// Undo, redo: every split replayed over the clusters file's ids, in the worker (a pass over all
// points per split). Until its result is in, the views draw the ids before; the job keeps the
// window busy, so nothing (export, another split) reads them meanwhile.
void GroupsPanel::replaySplits() {
  auto splits = std::make_shared<std::vector<ClusterSplit>>();
  for (const ClusterSplit* s : doc_.session->splits()) splits->push_back(*s);
  auto pair = doc_.pair->pair;
  auto base = doc_.baseIds;
  const ClusterStatisticsOptions options = doc_.session->baseClusters().options;
  const std::uint64_t expected = doc_.installs;
  commands_.startJobWhenFree("Redrawing the splits", [this, pair, base, splits, options, expected](Progress& p) {
    p.report(0.0, "cluster ids with the splits");
    auto ids = std::make_shared<std::vector<std::int32_t>>(applySplits(*pair, *base, *splits, options));
    return StudioCommands::Apply([this, ids, splits, expected] {
      if (doc_.installs != expected || !doc_.clusters) return;  // another session opened meanwhile
      doc_.clusters->clusterOfPoint = std::move(*ids);
      doc_.appliedSplits = std::move(*splits);
      doc_.mapClustersToEpoch1();
      emit pointIdsChanged();
      followSplits();  // the session moved on meanwhile (another undo): replayed again
    });
  });
}

}  // namespace dc3dcd::ui
