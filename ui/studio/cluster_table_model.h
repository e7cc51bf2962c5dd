// The cluster table as Qt sees it: a QAbstractTableModel ADAPTING the core ReviewSession (no state
// of its own). One row per cluster in review order (biggest first); columns: review position,
// cluster id, points, plan area, mean height change, share of points with no epoch-1 point
// within 1 m, class. It observes the session and refreshes only the rows whose class changed.
// Sorting goes through a QSortFilterProxyModel on SortRole (numbers, not text).
#pragma once

#include <QAbstractTableModel>
#include <unordered_map>

#include "review/review_session.h"

namespace dc3dcd::ui {

class ClusterTableModel : public QAbstractTableModel {
  Q_OBJECT
 public:
  enum Column { Position, Id, Points, Area, HeightChange, NewShare, Class, ColumnCount };
  static constexpr int SortRole = Qt::UserRole + 1;
  static constexpr int ClusterIdRole = Qt::UserRole + 2;

  explicit ClusterTableModel(QObject* parent = nullptr);
  ~ClusterTableModel() override;

  // Observes `session` (nullptr: empty table). The session must outlive the model or be reset first.
  void setSession(ReviewSession* session);
  ReviewSession* session() const { return session_; }
  // Row of a cluster in this (unsorted) model, or -1.
  int rowOf(std::int32_t cluster) const;
  std::int32_t clusterAt(int row) const;

  int rowCount(const QModelIndex& parent = {}) const override;
  int columnCount(const QModelIndex& parent = {}) const override;
  QVariant data(const QModelIndex& index, int role) const override;
  QVariant headerData(int section, Qt::Orientation orientation, int role) const override;

 signals:
  void currentClusterChanged(int cluster);

 private:
  void onChange(const ReviewChange& change);
  void indexRows();
  ReviewSession* session_ = nullptr;
  int token_ = 0;
  std::unordered_map<std::int32_t, int> rowOfCluster_;
};

}  // namespace dc3dcd::ui
