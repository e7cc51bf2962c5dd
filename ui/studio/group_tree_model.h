// The review session's groups as a tree (QTreeView): one row per group in the session's review
// order (groupOrder()), its member clusters as children when it has several. Columns: the group
// (or cluster), points, class (the members' shared class, "mixed", or none), and the suggested class
// with its confidence. Read-only: the window sends every action to the ReviewSession (so undo and
// the journal see it) and calls refresh() on its ReviewChange (groups, order, mapping).
#pragma once

#include <QAbstractItemModel>

#include "review/review_session.h"

namespace dc3dcd::ui {

class GroupTreeModel : public QAbstractItemModel {
  Q_OBJECT
 public:
  enum Column { Group, Points, Class, Suggestion, ColumnCount };
  enum Role { ClusterIdRole = Qt::UserRole + 1, GroupIdRole, IsGroupRole };

  explicit GroupTreeModel(QObject* parent = nullptr);
  void setSession(const ReviewSession* session);
  void refresh();  // groups, order, classes or suggestions changed: a reset (a few hundred rows)

  // The row of a group (top level) or of a member cluster inside its group.
  QModelIndex indexOfGroup(std::int32_t group) const;
  QModelIndex indexOfCluster(std::int32_t cluster) const;

  QModelIndex index(int row, int column, const QModelIndex& parent = {}) const override;
  QModelIndex parent(const QModelIndex& child) const override;
  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override { return ColumnCount; }
  QVariant data(const QModelIndex& index, int role) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role) const override;

 private:
  const ReviewGroup* groupAt(int row) const;
  QString className(int code) const;
  QVariant suggestionText(const dc3dcd::Suggestion& s) const;

  const ReviewSession* session_ = nullptr;
};

}  // namespace dc3dcd::ui
