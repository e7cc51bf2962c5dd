// The studio's right-hand panel: the summary line (progress, files, current cluster), the cluster
// table (one row per cluster in review order, sortable; a click makes its cluster the current one)
// beside the Groups tab, and the class buttons (one per class of the session's schema, each the
// QAction of its key: studio_actions.h).
#pragma once

#include <QList>
#include <QWidget>

#include "studio/studio_document.h"

class QAction;
class QLabel;
class QSortFilterProxyModel;
class QTableView;
class QTabWidget;
class QVBoxLayout;

namespace dc3dcd::ui {

class ClusterTableModel;
class GroupsPanel;

class ClustersPanel : public QWidget {
  Q_OBJECT
 public:
  ClustersPanel(StudioDocument& doc, GroupsPanel* groups, QWidget* parent = nullptr);

  QTableView* table() const { return table_; }
  // The session the table shows (nullptr before a session goes); the current row follows its cursor.
  void setSession(ReviewSession* session);
  void showGroupsTab();
  // One button per class action (their keys and swatches); nothing without a session.
  void setClassButtons(const QList<QAction*>& classActions);
  // The summary line from the document (or `hint` when there is no session).
  void updateSummary(const QString& hint);

 signals:
  // A row was chosen: its cluster should become the current one.
  void clusterChosen(int clusterId);

 private:
  StudioDocument& doc_;
  QLabel* summary_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QTableView* table_ = nullptr;
  ClusterTableModel* model_ = nullptr;
  QSortFilterProxyModel* proxy_ = nullptr;
  QVBoxLayout* classLayout_ = nullptr;
};

}  // namespace dc3dcd::ui
