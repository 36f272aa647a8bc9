#pragma once
// The viewer's interactor style: mouse buttons, wheel and keys go to the Viewer (painting, brush,
// key map); camera rotation, pan and zoom stay with VTK's trackball style.
#include <vtkInteractorStyleTrackballCamera.h>

namespace vdbpaint::viewer {

class Viewer;

class BrushStyle : public vtkInteractorStyleTrackballCamera {
public:
    static BrushStyle* New();
    vtkTypeMacro(BrushStyle, vtkInteractorStyleTrackballCamera);
    Viewer* viewer = nullptr;

    void OnLeftButtonDown() override;
    void OnLeftButtonUp() override { finish(); }
    void OnRightButtonDown() override;
    void OnRightButtonUp() override { finish(); }
    void OnMiddleButtonDown() override;
    void OnMiddleButtonUp() override { finish(); }
    void OnMouseMove() override;
    void OnMouseWheelForward() override { wheel(1); }
    void OnMouseWheelBackward() override { wheel(-1); }
    void OnKeyPress() override;
    // The default key bindings (wireframe, stereo, exit on 'e', ...) do not apply here.
    void OnChar() override {}
    void OnKeyRelease() override {}

private:
    void startCamera(bool pan);
    void finish();
    void wheel(int steps);
};

} // namespace vdbpaint::viewer
