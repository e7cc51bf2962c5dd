// The studio's actions and keymap: every menu entry, toolbar button and key, and what each does.
// What "3" does: the class with hotkey 3 names the current cluster and the next one comes
// (classActions, assignHotkey); Ctrl+3 names the current group, Alt+3 every unnamed cluster.
// Keys are application-wide (they win wherever the focus is; VTK's own key bindings are off).
#pragma once

#include <QList>
#include <QObject>
#include <functional>

#include "studio/studio_document.h"

class QAction;
class QMainWindow;
class QMenu;
class QSpinBox;

namespace dc3dcd::ui {

class GroupsPanel;
class SessionController;
class ShortcutOverlay;
class ViewPainter;

class StudioActions : public QObject {
  Q_OBJECT
 public:
  struct Parts {
    StudioDocument& doc;
    StudioCommands& commands;
    ViewPainter& painter;
    GroupsPanel& groups;
    SessionController& sessions;
    ShortcutOverlay& overlay;
    std::function<bool(const ClassSchema&)> applySchema;  // Review > Edit classes
  };
  // Adds the actions to `window` (active without a menu showing them), its menus and its toolbar.
  StudioActions(QMainWindow* window, Parts parts);

  // The session's class keys, made again for its schema (digit, Ctrl+digit, Alt+digit); returns
  // the digit ones, for the class buttons.
  QList<QAction*> rebuildClassActions();
  // Enables what the document and the running job allow.
  void update(bool busy);

 private:
  QAction* make(const QString& text, const QList<QKeySequence>& keys, std::function<void()> slot);
  void buildMenus();
  void buildToolbar();
  void assignHotkey(int classCode);
  void openEpochs();
  void openClustersFile();
  void trainDialog();
  void exportDialog();
  void editClasses();
  void toggleOverlay();

  QMainWindow* window_;
  Parts p_;
  QSpinBox *kSpin_ = nullptr, *seedSpin_ = nullptr;
  QList<QAction*> classActions_, groupActions_;
  QAction *openAct_ = nullptr, *openClustersAct_ = nullptr, *openSessionAct_ = nullptr, *kmeansAct_ = nullptr,
          *trainAct_ = nullptr, *refineAct_ = nullptr, *saveAct_ = nullptr, *exportAct_ = nullptr,
          *undoAct_ = nullptr, *redoAct_ = nullptr, *nextAct_ = nullptr, *prevAct_ = nullptr,
          *nextUnnamedAct_ = nullptr, *unassignAct_ = nullptr, *acceptAct_ = nullptr, *acceptAllAct_ = nullptr,
          *openGroupAct_ = nullptr, *splitAct_ = nullptr, *mergeAct_ = nullptr, *frameAct_ = nullptr,
          *colorAct_ = nullptr, *helpAct_ = nullptr, *schemaAct_ = nullptr;
};

}  // namespace dc3dcd::ui
