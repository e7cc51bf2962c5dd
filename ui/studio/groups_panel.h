// The studio's coarse-to-fine review, the Groups tab: the review order, the tree of groups (cut
// into N groups, or "from the data"), naming a whole group, opening and merging groups, and
// splitting a cluster. It also keeps the per-point ids the views draw in step with the session's
// splits: a new split moves only its points; undo, redo and resume replay every split over every
// point, in a worker (never on the GUI thread).
#pragma once

#include <QWidget>
#include <cstdint>

#include "studio/studio_document.h"

class QComboBox;
class QSpinBox;
class QTreeView;

namespace dc3dcd::ui {

class GroupTreeModel;

class GroupsPanel : public QWidget {
  Q_OBJECT
 public:
  GroupsPanel(StudioDocument& doc, StudioCommands& commands, QWidget* parent = nullptr);

  QTreeView* tree() const { return tree_; }
  GroupTreeModel* model() const { return model_; }

  // The session the tree shows (nullptr before a session goes).
  void setSession(ReviewSession* session);
  // Redraws the tree from the session (false: only the current row follows the cursor).
  void refresh(bool reset = true);
  // Cuts the clusters into `groups` groups (builds the session's tree in a worker the first time).
  void groupClusters(int groups);
  void nameCurrentGroup(int classCode);
  // Merges the groups selected in the tree (two or more), one undoable command per merge.
  void mergeSelectedGroups();
  // Splits the current cluster into `parts` sub-clusters (planned in a worker, applied through the
  // session: undoable).
  void splitCurrent(int parts = 2);
  // The session's splits changed (ReviewChange::Clusters): the drawn ids follow. A split on top of
  // those drawn is applied here at once (only its points move); anything else is replayed in a
  // worker job, and pointIdsChanged() tells when the ids are in.
  void followSplits();

 signals:
  // A row of the tree was chosen: its cluster should become the current one.
  void clusterChosen(int clusterId);
  // Cutting into groups asks for the Groups tab to be shown.
  void shown();
  // The drawn per-point ids changed (clusters->clusterOfPoint, clusterOf1).
  void pointIdsChanged();

 private:
  void replaySplits();

  StudioDocument& doc_;
  StudioCommands& commands_;
  QComboBox* orderCombo_ = nullptr;
  QSpinBox* groupSpin_ = nullptr;
  QTreeView* tree_ = nullptr;
  GroupTreeModel* model_ = nullptr;
};

}  // namespace dc3dcd::ui
