#include "views/cloud_view.h"

#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkNew.h>
#include <vtkRenderPass.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include "views/terrain_style.h"

namespace dc3dcd::ui {

CloudView::CloudView(const QString& title, QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
  window_ = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  // No multisampling: on a software rasteriser (llvmpipe) 4 samples made every frame ~4x the
  // fill (76 ms for a view with no points drawn); points gain nothing from it.
  window_->SetMultiSamples(0);
  setRenderWindow(window_);
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->SetBackground(0.09, 0.10, 0.12);
  renderer_->SetBackground2(0.20, 0.22, 0.26);
  renderer_->GradientBackgroundOn();
  window_->AddRenderer(renderer_);
  overlay_ = vtkSmartPointer<vtkRenderer>::New();
  overlay_->SetLayer(1);
  overlay_->InteractiveOff();
  window_->SetNumberOfLayers(2);
  window_->AddRenderer(overlay_);

  title_ = vtkSmartPointer<vtkTextActor>::New();
  title_->GetTextProperty()->SetFontSize(16);
  title_->GetTextProperty()->SetBold(true);
  title_->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
  title_->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  title_->GetPositionCoordinate()->SetValue(0.015, 0.95);
  overlay_->AddActor2D(title_);
  info_ = vtkSmartPointer<vtkTextActor>::New();
  info_->GetTextProperty()->SetFontSize(13);
  info_->GetTextProperty()->SetColor(0.85, 0.85, 0.85);
  info_->SetDisplayPosition(10, 8);
  overlay_->AddActor2D(info_);
  setTitle(title);

  vtkNew<TerrainStyle> style;
  style->SetDefaultRenderer(renderer_);
  window_->GetInteractor()->SetInteractorStyle(style);

  // Camera moved by the mouse: tell the linked view.
  vtkNew<vtkCallbackCommand> cb;
  cb->SetClientData(this);
  cb->SetCallback([](vtkObject*, unsigned long, void* self, void*) {
    emit static_cast<CloudView*>(self)->cameraInteracted();
  });
  style->AddObserver(vtkCommand::InteractionEvent, cb);
  vtkNew<vtkCallbackCommand> start, end;
  start->SetClientData(this);
  start->SetCallback([](vtkObject*, unsigned long, void* self, void*) { emit static_cast<CloudView*>(self)->interactionStarted(); });
  end->SetClientData(this);
  end->SetCallback([](vtkObject*, unsigned long, void* self, void*) { emit static_cast<CloudView*>(self)->interactionEnded(); });
  style->AddObserver(vtkCommand::StartInteractionEvent, start);
  style->AddObserver(vtkCommand::EndInteractionEvent, end);
  setFocusPolicy(Qt::StrongFocus);
}

CloudView::~CloudView() = default;

void CloudView::setCloud(const PointCloud& cloud, std::vector<std::uint32_t> displayIndex,
                         const std::vector<std::int32_t>& groupOfPoint) {
  clearCloud();
  scene_ = std::make_unique<render::PointScene>(cloud, std::move(displayIndex), render::kDefaultPreviewBudget, groupOfPoint);
  scene_->setPointSize(pointSize_);
  renderer_->AddActor(scene_->actor());
  if (scene_->previewActor()) renderer_->AddActor(scene_->previewActor());
}

void CloudView::clearCloud() {
  if (scene_) {
    renderer_->RemoveActor(scene_->actor());
    if (scene_->previewActor()) renderer_->RemoveActor(scene_->previewActor());
  }
  scene_.reset();
}

void CloudView::setTitle(const QString& title) { title_->SetInput(title.toUtf8().constData()); }
void CloudView::setInfo(const QString& text) { info_->SetInput(text.toUtf8().constData()); }

void CloudView::setColors(std::vector<std::uint8_t> rgb) {
  if (scene_) scene_->setColors(std::move(rgb));
}

void CloudView::setLegend(const render::ColorScale& scale) {
  if (legend_) overlay_->RemoveActor2D(legend_);
  legend_ = render::makeLegend(scale);
  if (legend_) overlay_->AddActor2D(legend_);
}

void CloudView::setPointSize(float size) {
  pointSize_ = size;
  if (scene_) scene_->setPointSize(size);
}

void CloudView::setEyeDomeLighting(bool on) {
  edl_ = on;
  applyRenderPass();
}

void CloudView::applyRenderPass() {
  const bool on = edl_ && !(preview_ && scene_ && scene_->previewActor());
  if (on && !edlPass_) edlPass_ = render::makeEyeDomeLightingPass();
  renderer_->SetPass(on ? edlPass_.Get() : nullptr);
}

void CloudView::setCamera(vtkCamera* camera) { renderer_->SetActiveCamera(camera); }

void CloudView::renderNow() { window_->Render(); }

void CloudView::setPreview(bool on) {
  preview_ = on;
  if (scene_) scene_->setPreview(on);
  applyRenderPass();
}

}  // namespace dc3dcd::ui
