// The mouse of the studio's 3-D views, and nothing else: orbit with Z kept up (left drag, as in
// Potree / CloudCompare's "object-centred" mode), pan (middle or Shift+left), dolly (wheel, right
// drag). Every keyboard binding of VTK's default styles (3 stereo, e/q exit, w/s wireframe/surface,
// p pick, r reset, f fly-to, j/t joystick/trackball, u user) is swallowed: the studio's own
// shortcuts decide what keys do, wherever the focus is.
#pragma once

#include <vtkInteractorStyleTrackballCamera.h>

namespace dc3dcd::ui {

class TerrainStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static TerrainStyle* New();
  vtkTypeMacro(TerrainStyle, vtkInteractorStyleTrackballCamera);

  void OnChar() override {}
  void OnKeyPress() override {}
  void OnKeyRelease() override {}
  void OnKeyDown() override {}
  void OnKeyUp() override {}
  void Rotate() override;

 protected:
  TerrainStyle() = default;
};

}  // namespace dc3dcd::ui
