// One epoch in a 3-D view: a QVTKOpenGLNativeWidget drawing a PointScene, with a title, a legend
// and the studio's mouse style (TerrainStyle: no VTK key bindings). Two of them share one
// vtkCamera (LinkedViews). The view owns no data: the window hands it the colours to draw.
#pragma once

#include <QVTKOpenGLNativeWidget.h>
#include <memory>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include "render/point_colors.h"
#include "render/point_scene.h"

class vtkTextActor;
class vtkScalarBarActor;
class vtkCamera;
class vtkRenderPass;

namespace dc3dcd::ui {

class CloudView : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit CloudView(const QString& title, QWidget* parent = nullptr);
  ~CloudView() override;

  // Replaces the drawn cloud (builds the geometry once per cloud).
  // `groupOfPoint` (per cloud point, optional): the preview keeps every cluster represented.
  void setCloud(const PointCloud& cloud, std::vector<std::uint32_t> displayIndex = {},
                const std::vector<std::int32_t>& groupOfPoint = {});
  void clearCloud();
  render::PointScene* scene() const { return scene_.get(); }
  vtkRenderer* renderer() const { return renderer_; }
  vtkGenericOpenGLRenderWindow* window() const { return window_; }

  void setTitle(const QString& title);
  void setInfo(const QString& text);      // lower-left line (current cluster, counts)
  // The colour mode's colours, 3 bytes per drawn point (the highlight is drawn over them).
  void setColors(std::vector<std::uint8_t> rgb);
  void setLegend(const render::ColorScale& scale);
  void setPointSize(float size);
  void setEyeDomeLighting(bool on);
  bool eyeDomeLighting() const { return edl_; }
  void setCamera(vtkCamera* camera);
  void renderNow();
  // Draws the preview (a sparser subset) instead of the full set; see PointScene. Eye-dome
  // lighting is left out of the preview frames: on a software rasteriser (llvmpipe) its
  // full-screen passes cost more than the points, so it shades the still frame only.
  void setPreview(bool on);


 signals:
  // The user moved the camera with the mouse (the linked view re-renders).
  void cameraInteracted();
  // A mouse drag started / ended (the window switches both views to the preview meanwhile).
  void interactionStarted();
  void interactionEnded();

 private:
  vtkSmartPointer<vtkGenericOpenGLRenderWindow> window_;
  vtkSmartPointer<vtkRenderer> renderer_;
  // Texts and legend on a layer above, outside the eye-dome-lighting pass.
  vtkSmartPointer<vtkRenderer> overlay_;
  vtkSmartPointer<vtkTextActor> title_, info_;
  vtkSmartPointer<vtkScalarBarActor> legend_;
  std::unique_ptr<render::PointScene> scene_;
  bool edl_ = false, preview_ = false;
  vtkSmartPointer<vtkRenderPass> edlPass_;
  void applyRenderPass();
  float pointSize_ = 2.0f;
};

}  // namespace dc3dcd::ui
