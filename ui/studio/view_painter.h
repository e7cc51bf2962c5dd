// The studio's colouring and highlight controller: the colour mode of both views (and which modes
// this pair has data for), the current cluster lit in epoch 2 and the epoch-1 points under it,
// framing, the views' info lines, point size and eye-dome lighting (their toolbar controls), the
// view settings a session keeps, and the draw itself: previews while a key repeats or the camera
// moves, the full clouds once they pause.
#pragma once

#include <QElapsedTimer>
#include <QObject>
#include <cstdint>
#include <vector>

#include "render/point_colors.h"
#include "studio/studio_document.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QTimer;
class QToolBar;

namespace dc3dcd::ui {

class CloudView;

class ViewPainter : public QObject {
  Q_OBJECT
 public:
  ViewPainter(StudioDocument& doc, StudioCommands& commands, CloudView* view1, CloudView* view2, QObject* parent);

  // The colour, size and EDL controls, appended to `toolbar`.
  void addControls(QToolBar* toolbar);

  render::ColorMode mode() const { return mode_; }
  void setMode(render::ColorMode mode);  // recolours, redraws and keeps it in the session
  void nextMode();                       // C: the next mode this pair has data for
  void changePointSize(double by);       // + / -
  void toggleEyeDomeLighting();          // L

  // A pair was just opened: point size and eye-dome lighting from its density, the height-change
  // colours for review, unless the session to be installed says otherwise (`sessionView`).
  void adoptPairDefaults(double pointsPerSquareMetre, const nlohmann::json& sessionView);
  void restoreFromSession();
  void saveToSession();

  // Recomputes both views' colours from the document (mode, classes, clusters).
  void recolor();
  // Lights the current cluster (and frames it), updates the info lines and draws.
  void highlight(bool frame);
  void updateInfo();
  void frameCurrent();
  void render();
  // The next draw follows an analyst's command: it is timed (redrawn()) and, on big clouds, the
  // previews are drawn first (`quick`).
  void beginCommand(bool quick);
  void endCommand();
  // The first draw after new data is a preview, like a key's.
  void drawPreviewFirst() { quickRender_ = true; }
  bool autoFrame() const { return autoFrame_; }

  double lastRedrawMs() const { return lastRedrawMs_; }
  std::vector<std::uint8_t> highlightMask1() const;
  std::vector<std::uint8_t> highlightMask2() const;
  void saveSnapshots(const QString& path1, const QString& path2);

 signals:
  void redrawn(double milliseconds);

 private:
  void setPreview(bool on);
  void applyPointSize(float size);
  void applyEyeDomeLighting(bool on);
  void showModeInCombo();
  // Elevation and intensity: epoch 1 coloured on epoch 2's range (the same colour is the same height).
  void colourOnEpoch2Range(const render::ColorInputs& in1, std::vector<std::uint8_t>& rgb1) const;

  StudioDocument& doc_;
  StudioCommands& commands_;
  CloudView *view1_, *view2_;
  QComboBox* colorCombo_ = nullptr;
  QDoubleSpinBox* pointSizeSpin_ = nullptr;
  QCheckBox* edlCheck_ = nullptr;
  render::ColorMode mode_ = render::ColorMode::Elevation;
  render::ColorScale scale2_;
  float pointSize_ = 2.0f;
  bool autoFrame_ = true;
  // After a key: draw the previews at once, the full clouds when the keys pause.
  bool quickRender_ = false;
  QTimer* settleTimer_ = nullptr;
  QElapsedTimer commandClock_;
  bool timing_ = false;
  double lastRedrawMs_ = 0;
};

}  // namespace dc3dcd::ui
