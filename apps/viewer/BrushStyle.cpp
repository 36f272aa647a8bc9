#include "viewer/BrushStyle.h"

#include "viewer/Viewer.h"

#include <vtkCallbackCommand.h>
#include <vtkObjectFactory.h>
#include <vtkRenderWindowInteractor.h>

namespace vdbpaint::viewer {

vtkStandardNewMacro(BrushStyle);

void BrushStyle::OnLeftButtonDown()
{
    if (Interactor->GetControlKey()) return startCamera(false);
    const int* p = Interactor->GetEventPosition();
    viewer->beginDrag(p[0], p[1], false);
}

void BrushStyle::OnRightButtonDown()
{
    const int* p = Interactor->GetEventPosition();
    viewer->beginDrag(p[0], p[1], true);
}

void BrushStyle::OnMiddleButtonDown() { startCamera(Interactor->GetShiftKey()); }

void BrushStyle::OnMouseMove()
{
    const int* p = Interactor->GetEventPosition();
    if (viewer->dragging()) viewer->dragTo(p[0], p[1]);
    else if (State == VTKIS_ROTATE || State == VTKIS_PAN) Superclass::OnMouseMove();
    else viewer->hover(p[0], p[1]);
}

void BrushStyle::OnKeyPress()
{
    const char* sym = Interactor->GetKeySym();
    viewer->keyPress(sym ? sym : "", Interactor->GetKeyCode(), Interactor->GetControlKey(), Interactor->GetShiftKey());
}

void BrushStyle::startCamera(bool pan)
{
    const int* p = Interactor->GetEventPosition();
    FindPokedRenderer(p[0], p[1]);
    if (!CurrentRenderer) return;
    GrabFocus(EventCallbackCommand);
    pan ? StartPan() : StartRotate();
}

void BrushStyle::finish()
{
    if (viewer->dragging()) viewer->endDrag();
    if (State == VTKIS_ROTATE) EndRotate();
    if (State == VTKIS_PAN) EndPan();
    if (Interactor) ReleaseFocus();
}

void BrushStyle::wheel(int steps)
{
    if (Interactor->GetControlKey()) {
        FindPokedRenderer(Interactor->GetEventPosition()[0], Interactor->GetEventPosition()[1]);
        if (CurrentRenderer) steps > 0 ? Superclass::OnMouseWheelForward() : Superclass::OnMouseWheelBackward();
        return;
    }
    viewer->wheel(steps);
}

} // namespace vdbpaint::viewer
