#include "views/terrain_style.h"

#include <algorithm>
#include <cmath>

#include <vtkCamera.h>
#include <vtkObjectFactory.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>

namespace dc3dcd::ui {

vtkStandardNewMacro(TerrainStyle);

void TerrainStyle::Rotate() {
  if (!this->CurrentRenderer) return;
  vtkRenderWindowInteractor* rwi = this->Interactor;
  const int dx = rwi->GetEventPosition()[0] - rwi->GetLastEventPosition()[0];
  const int dy = rwi->GetEventPosition()[1] - rwi->GetLastEventPosition()[1];
  const int* size = this->CurrentRenderer->GetRenderWindow()->GetSize();
  const double factor = 200.0;  // degrees for a drag across the window
  vtkCamera* cam = this->CurrentRenderer->GetActiveCamera();
  cam->SetViewUp(0, 0, 1);
  cam->Azimuth(-dx * factor / std::max(1, size[0]));
  // Elevation, clamped so the view never goes past vertical (Z stays up).
  double pos[3], fp[3];
  cam->GetPosition(pos);
  cam->GetFocalPoint(fp);
  const double d[3] = {pos[0] - fp[0], pos[1] - fp[1], pos[2] - fp[2]};
  const double horiz = std::hypot(d[0], d[1]);
  const double current = std::atan2(d[2], horiz) * 180.0 / M_PI;  // -90..90
  double want = current - dy * factor / std::max(1, size[1]);
  want = std::clamp(want, -85.0, 89.0);
  cam->Elevation(want - current);
  cam->SetViewUp(0, 0, 1);
  cam->OrthogonalizeViewUp();
  if (this->AutoAdjustCameraClippingRange) this->CurrentRenderer->ResetCameraClippingRange();
  rwi->Render();
}

}  // namespace dc3dcd::ui
