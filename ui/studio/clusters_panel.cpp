#include "studio/clusters_panel.h"

#include <QAction>
#include <QGridLayout>
#include <QHeaderView>
#include <QLabel>
#include <QSortFilterProxyModel>
#include <QTableView>
#include <QTabWidget>
#include <QToolButton>
#include <QVBoxLayout>

#include "studio/cluster_table_model.h"
#include "studio/groups_panel.h"

namespace dc3dcd::ui {

ClustersPanel::ClustersPanel(StudioDocument& doc, GroupsPanel* groups, QWidget* parent)
    : QWidget(parent), doc_(doc) {
  auto* sl = new QVBoxLayout(this);
  sl->setContentsMargins(4, 4, 4, 4);
  summary_ = new QLabel("Open two epochs (Ctrl+O) or drop them here.");
  summary_->setWordWrap(true);
  summary_->setStyleSheet("font-size: 13px; padding: 4px;");
  sl->addWidget(summary_);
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
  tabs_->addTab(groups, "Groups");
  sl->addWidget(tabs_, 1);
  connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this, [this](const QModelIndex& idx) {
    if (idx.isValid()) emit clusterChosen(proxy_->data(idx, ClusterTableModel::ClusterIdRole).toInt());
  });
  connect(model_, &ClusterTableModel::currentClusterChanged, this, [this](int id) {
    const QModelIndex idx = proxy_->mapFromSource(model_->index(model_->rowOf(id), 0));
    if (!idx.isValid()) return;
    QSignalBlocker block(table_->selectionModel());
    table_->selectionModel()->setCurrentIndex(idx, QItemSelectionModel::ClearAndSelect | QItemSelectionModel::Rows);
    table_->scrollTo(idx);
  });
  auto* classPanel = new QWidget;
  classLayout_ = new QVBoxLayout(classPanel);
  classLayout_->setContentsMargins(0, 0, 0, 0);
  classLayout_->setSpacing(2);
  sl->addWidget(classPanel);
}

void ClustersPanel::setSession(ReviewSession* session) {
  model_->setSession(session);
  if (session && session->current()) emit model_->currentClusterChanged(*session->current());
}

void ClustersPanel::showGroupsTab() { tabs_->setCurrentIndex(1); }

void ClustersPanel::setClassButtons(const QList<QAction*>& classActions) {
  while (QLayoutItem* it = classLayout_->takeAt(0)) {
    delete it->widget();
    delete it;
  }
  if (!doc_.session) return;
  classLayout_->addWidget(new QLabel("<b>Name the current cluster</b> (key, then the next cluster comes):"));
  auto* grid = new QWidget;
  auto* gl = new QGridLayout(grid);
  gl->setContentsMargins(0, 0, 0, 0);
  gl->setSpacing(3);
  const ClassSchema& s = doc_.session->schema();
  for (int c = 0; c < classActions.size() && c < s.size(); ++c) {
    QAction* a = classActions[c];
    const char h = s.hotkey(c);
    auto* b = new QToolButton;
    b->setDefaultAction(a);
    b->setText(QString("%1   %2").arg(h ? QString(QChar(h)) : QString(" "), a->text()));
    b->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
    b->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
    gl->addWidget(b, c / 2, c % 2);
  }
  classLayout_->addWidget(grid);
}

void ClustersPanel::updateSummary(const QString& hint) {
  const ReviewSession* s = doc_.session.get();
  if (!s) {
    if (!hint.isEmpty()) summary_->setText(hint);
    return;
  }
  QString text = QString("<b>%1</b><br>clusters: %2<br>session: %3")
                     .arg(QString::fromStdString(s->progressText()).toHtmlEscaped(),
                          QString::fromStdString(doc_.clusters ? doc_.clusters->source : std::string()).toHtmlEscaped(),
                          QString::fromStdString(s->path()).toHtmlEscaped());
  if (const auto cur = s->current()) {
    const int code = s->classOf(*cur);
    text += QString("<br>current: cluster <b>%1</b> → <b>%2</b>")
                .arg(*cur)
                .arg(code == kUnassigned ? QString("unnamed") : QString::fromStdString(s->schema().nameOf(code)).toHtmlEscaped());
  }
  if (doc_.pair && !doc_.pair->registrationSummary.empty())
    text += "<br>" + QString::fromStdString(doc_.pair->registrationSummary).toHtmlEscaped();
  summary_->setText(text);
}

}  // namespace dc3dcd::ui
