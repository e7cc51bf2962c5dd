#include "studio/cluster_table_model.h"

#include <QBrush>
#include <QColor>
#include <QFont>
#include <QLocale>

namespace dc3dcd::ui {

ClusterTableModel::ClusterTableModel(QObject* parent) : QAbstractTableModel(parent) {}

ClusterTableModel::~ClusterTableModel() { setSession(nullptr); }

void ClusterTableModel::setSession(ReviewSession* session) {
  beginResetModel();
  if (session_ && token_) session_->removeListener(token_);
  session_ = session;
  token_ = 0;
  rowOfCluster_.clear();
  if (session_) {
    indexRows();
    token_ = session_->addListener([this](const ReviewChange& c) { onChange(c); }, ReviewSession::ListenerRole::Model);
  }
  endResetModel();
}

void ClusterTableModel::indexRows() {
  rowOfCluster_.clear();
  const auto& order = session_->reviewOrder();
  for (std::size_t r = 0; r < order.size(); ++r) rowOfCluster_[order[r]] = int(r);
}

int ClusterTableModel::rowOf(std::int32_t cluster) const {
  auto it = rowOfCluster_.find(cluster);
  return it == rowOfCluster_.end() ? -1 : it->second;
}

std::int32_t ClusterTableModel::clusterAt(int row) const {
  if (!session_ || row < 0 || row >= int(session_->reviewOrder().size())) return -1;
  return session_->reviewOrder()[std::size_t(row)];
}

int ClusterTableModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() || !session_ ? 0 : int(session_->reviewOrder().size());
}

int ClusterTableModel::columnCount(const QModelIndex& parent) const { return parent.isValid() ? 0 : ColumnCount; }

QVariant ClusterTableModel::data(const QModelIndex& index, int role) const {
  if (!session_ || !index.isValid()) return {};
  const std::int32_t id = clusterAt(index.row());
  const ClusterStats* s = session_->cluster(id);
  if (!s) return {};
  const int code = session_->classOf(id);
  const ClassSchema& schema = session_->schema();
  const int ci = code == kUnassigned ? -1 : schema.indexOf(code);
  if (role == ClusterIdRole) return id;
  if (role == SortRole) {
    switch (index.column()) {
      case Position: return index.row();
      case Id: return id;
      case Points: return qlonglong(s->points);
      case Area: return s->planArea;
      case HeightChange: return s->meanHeightChange;
      case NewShare: return s->shareWithoutEpoch1;
      case Class: return code == kUnassigned ? 1e9 : double(ci);
    }
  }
  if (role == Qt::DisplayRole) {
    switch (index.column()) {
      case Position: return index.row() + 1;
      case Id: return id;
      case Points: return QLocale().toString(qlonglong(s->points));
      case Area: return QString::number(s->planArea, 'f', 0);
      case HeightChange: return QString::asprintf("%+.2f", s->meanHeightChange);
      case NewShare: return QString::asprintf("%.0f %%", 100.0 * s->shareWithoutEpoch1);
      case Class: return ci < 0 ? QStringLiteral("—") : QString::fromStdString(schema.names[std::size_t(ci)]);
    }
  }
  if (role == Qt::TextAlignmentRole)
    return index.column() == Class ? int(Qt::AlignLeft | Qt::AlignVCenter) : int(Qt::AlignRight | Qt::AlignVCenter);
  if (role == Qt::DecorationRole && index.column() == Class && ci >= 0)
    return QColor(QString::fromStdString(schema.colour(ci)));
  if (role == Qt::FontRole && session_->current() && *session_->current() == id) {
    QFont f;
    f.setBold(true);
    return f;
  }
  if (role == Qt::ToolTipRole) {
    return QString("cluster %1: %2 points, %3 m² in plan, mean height change %4 m, %5 % without an epoch-1 point within "
                   "1 m, %6 % where epoch 1 has no point within %7 m in plan (not surveyed then)")
        .arg(id).arg(qlonglong(s->points)).arg(s->planArea, 0, 'f', 0).arg(s->meanHeightChange, 0, 'f', 2)
        .arg(100.0 * s->shareWithoutEpoch1, 0, 'f', 0).arg(100.0 * s->shareOutsideEpoch1, 0, 'f', 0)
        .arg(session_->clusters().options.coverageRadius, 0, 'f', 0);
  }
  return {};
}

QVariant ClusterTableModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal) return {};
  if (role == Qt::DisplayRole) {
    switch (section) {
      case Position: return "#";
      case Id: return "Cluster";
      case Points: return "Points";
      case Area: return "Area m²";
      case HeightChange: return "Δz m";
      case NewShare: return "New";
      case Class: return "Class";
    }
  }
  if (role == Qt::ToolTipRole) {
    switch (section) {
      case Position: return "Position in the review order (biggest cluster first)";
      case Area: return "Plan area: occupied 1 m cells";
      case HeightChange: return "Mean height change: epoch-2 z minus the planar-nearest epoch-1 z";
      case NewShare: return "Share of points with no epoch-1 point within 1 m";
    }
  }
  return {};
}

void ClusterTableModel::onChange(const ReviewChange& change) {
  if (!session_) return;
  if (change.has(ReviewChange::Clusters) || change.has(ReviewChange::Order)) {
    // A split (or its undo) added or removed rows; a new review order moved them.
    beginResetModel();
    indexRows();
    endResetModel();
  }
  for (std::int32_t id : change.clusters) {
    const int r = rowOf(id);
    if (r >= 0) emit dataChanged(index(r, 0), index(r, ColumnCount - 1));
  }
  if (change.has(ReviewChange::Cursor)) {
    // Bold follows the cursor: refresh everything cheaply (K rows).
    if (rowCount() > 0) emit dataChanged(index(0, 0), index(rowCount() - 1, ColumnCount - 1), {Qt::FontRole});
    if (session_->current()) emit currentClusterChanged(*session_->current());
  }
}

}  // namespace dc3dcd::ui
