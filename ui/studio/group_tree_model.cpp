#include "studio/group_tree_model.h"

#include <QColor>
#include <QLocale>
#include <algorithm>
#include <cmath>

namespace dc3dcd::ui {

// Internal id: 0 for a group row, 1 + the group's row for a member row.
GroupTreeModel::GroupTreeModel(QObject* parent) : QAbstractItemModel(parent) {}

void GroupTreeModel::setSession(const ReviewSession* session) {
  beginResetModel();
  session_ = session;
  endResetModel();
}

void GroupTreeModel::refresh() {
  beginResetModel();
  endResetModel();
}

const ReviewGroup* GroupTreeModel::groupAt(int row) const {
  if (!session_ || row < 0 || row >= int(session_->groupOrder().size())) return nullptr;
  return session_->group(session_->groupOrder()[std::size_t(row)]);
}

QModelIndex GroupTreeModel::indexOfGroup(std::int32_t group) const {
  if (!session_) return {};
  const auto& order = session_->groupOrder();
  const auto it = std::find(order.begin(), order.end(), group);
  return it == order.end() ? QModelIndex() : index(int(it - order.begin()), 0);
}

QModelIndex GroupTreeModel::indexOfCluster(std::int32_t cluster) const {
  if (!session_ || !session_->cluster(cluster)) return {};
  const QModelIndex g = indexOfGroup(session_->groupOf(cluster));
  const ReviewGroup* group = groupAt(g.row());
  if (!g.isValid() || !group || group->members.size() < 2) return g;
  const auto it = std::find(group->members.begin(), group->members.end(), cluster);
  return index(int(it - group->members.begin()), 0, g);
}

QModelIndex GroupTreeModel::index(int row, int column, const QModelIndex& parent) const {
  if (!hasIndex(row, column, parent)) return {};
  return createIndex(row, column, parent.isValid() ? quintptr(parent.row() + 1) : quintptr(0));
}

QModelIndex GroupTreeModel::parent(const QModelIndex& child) const {
  if (!child.isValid() || child.internalId() == 0) return {};
  return createIndex(int(child.internalId() - 1), 0, quintptr(0));
}

int GroupTreeModel::rowCount(const QModelIndex& parent) const {
  if (!session_) return 0;
  if (!parent.isValid()) return int(session_->groupOrder().size());
  if (parent.internalId() != 0 || parent.column() != 0) return 0;
  const ReviewGroup* g = groupAt(parent.row());
  return g && g->members.size() > 1 ? int(g->members.size()) : 0;
}

QString GroupTreeModel::className(int code) const {
  const int i = session_->schema().indexOf(code);
  return i >= 0 ? QString::fromStdString(session_->schema().names[std::size_t(i)]) : QString();
}

QVariant GroupTreeModel::suggestionText(const dc3dcd::Suggestion& s) const {
  if (s.classCode == kUnassigned) return QString("—");
  return QString("%1 (%2 %)").arg(className(s.classCode)).arg(int(std::lround(100 * s.confidence)));
}

QVariant GroupTreeModel::data(const QModelIndex& index, int role) const {
  if (!session_ || !index.isValid()) return {};
  const bool isGroup = index.internalId() == 0;
  const ReviewGroup* g = groupAt(isGroup ? index.row() : int(index.internalId() - 1));
  // A view may ask for a row the session no longer has (between its change and the reset).
  if (!g || g->members.empty() || (!isGroup && (index.row() < 0 || std::size_t(index.row()) >= g->members.size())))
    return {};
  const std::int32_t cluster = isGroup ? g->members.front() : g->members[std::size_t(index.row())];
  const bool single = g->members.size() == 1;
  if (role == ClusterIdRole) {
    if (!isGroup || single) return cluster;
    // A group stands for its biggest member (what the views show first).
    std::int32_t best = g->members.front();
    for (std::int32_t m : g->members)
      if (session_->cluster(m) && session_->cluster(m)->points > session_->cluster(best)->points) best = m;
    return best;
  }
  if (role == GroupIdRole) return g->id;
  if (role == IsGroupRole) return isGroup;
  const ClusterStats* c = session_->cluster(cluster);
  if (role == Qt::DisplayRole) {
    switch (index.column()) {
      case Group:
        if (!isGroup || single) return QString("cluster %1").arg(cluster);
        return QString("group %1 (%2 clusters)").arg(g->id).arg(g->members.size());
      case Points: return QLocale().toString(qlonglong(isGroup ? g->points : (c ? c->points : 0)));
      case Class: {
        if (!isGroup || single) {
          const int code = session_->classOf(cluster);
          return code == kUnassigned ? QString("—") : className(code);
        }
        const int code = session_->groupClass(g->id);
        if (code != kUnassigned) return className(code);
        return session_->unnamedPoints(g->id) < g->points ? QString("mixed") : QString("—");
      }
      case Suggestion:
        return suggestionText(isGroup && !single ? session_->groupSuggestion(g->id) : session_->suggestion(cluster));
    }
  }
  if (role == Qt::TextAlignmentRole && index.column() == Points) return int(Qt::AlignRight | Qt::AlignVCenter);
  if (role == Qt::ForegroundRole && index.column() == Suggestion) return QColor(90, 90, 90);
  if (role == Qt::DecorationRole && index.column() == Class) {
    const int code = isGroup && !single ? session_->groupClass(g->id) : session_->classOf(cluster);
    const int i = session_->schema().indexOf(code);
    if (i >= 0) return QColor(QString::fromStdString(session_->schema().colour(i)));
  }
  return {};
}

QVariant GroupTreeModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  switch (section) {
    case Group: return QString("Group / cluster");
    case Points: return QString("Points");
    case Class: return QString("Class");
    case Suggestion: return QString("Suggestion (Enter)");
  }
  return {};
}

}  // namespace dc3dcd::ui
