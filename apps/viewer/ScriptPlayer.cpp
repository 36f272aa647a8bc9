// The viewer's scripted events (--events): each becomes the mouse or key events a user would
// make, sent through the interactor, with a frame of the main loop after each.
#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <vtkCommand.h>
#include <vtkRenderWindowInteractor.h>

#include <thread>

namespace vdbpaint::viewer {

int Viewer::runScript(const std::vector<ScriptEvent>& events)
{
    mInteractor->Initialize();
    render();
    for (const ScriptEvent& e : events) {
        runEvent(e);
        if (mQuit) break; // the user quit (q, then y or n at the unsaved-strokes prompt)
    }
    if (!mQuit && mSaveAtExit) save(false);
    endSessionLog();
    reportFailedSave();
    reportStrictStop();
    return 0;
}

void Viewer::runEvent(const ScriptEvent& e)
{
    using Kind = ScriptEvent::Kind;
    switch (e.kind) {
    case Kind::Class:
        if (!mSession->scene().classes.contains(e.classId)) throw InputError(fmt::format("{}:{}: class {} is not in the class table", e.source, e.line, e.classId));
        selectClass(e.classId);
        break;
    case Kind::Paint: scriptDrag(e, false); break;
    case Kind::Erase: scriptDrag(e, true); break;
    case Kind::Lasso: {
        const bool tool = mLassoTool;
        mLassoTool = true;
        scriptDrag(e, false);
        mLassoTool = tool;
        break;
    }
    case Kind::Key: scriptKey(e); break;
    case Kind::Type: scriptType(e); break;
    case Kind::Mode: setMode(parseMode(e.text)); break;
    case Kind::Display:
        setDisplay(parseDisplayMode(e.text));
        frame();
        break;
    case Kind::Radius: mBrushRadius = e.value; break;
    case Kind::Wait: scriptWait(e.value); break;
    case Kind::Screenshot: screenshot(e.file); break;
    case Kind::Camera: setCameraPose(readPoseFile(e.file), mOptions.verticalFovDegrees); break;
    case Kind::Step:
    case Kind::Seek:
        if (!mReplay) throw InputError(fmt::format("{}:{}: '{}' needs --replay", e.source, e.line, e.kind == Kind::Step ? "step" : "seek"));
        if (e.kind == Kind::Step) stepReplay(int(e.value));
        else seekReplay(e.value < 0 ? mReplay->eventCount() : size_t(e.value));
        frame();
        break;
    }
}

/// A drag through the event's pixels with the left (paint, lasso) or right (erase) button.
void Viewer::scriptDrag(const ScriptEvent& e, bool right)
{
    const auto [x0, y0] = displayPixel(e.pixels.front());
    mInteractor->SetEventInformation(x0, y0, 0, 0);
    mInteractor->InvokeEvent(vtkCommand::MouseMoveEvent);
    mInteractor->InvokeEvent(right ? vtkCommand::RightButtonPressEvent : vtkCommand::LeftButtonPressEvent);
    frame();
    for (size_t i = 1; i < e.pixels.size(); ++i) {
        const auto [x, y] = displayPixel(e.pixels[i]);
        mInteractor->SetEventInformation(x, y, 0, 0);
        mInteractor->InvokeEvent(vtkCommand::MouseMoveEvent);
        frame();
    }
    mInteractor->InvokeEvent(right ? vtkCommand::RightButtonReleaseEvent : vtkCommand::LeftButtonReleaseEvent);
    frame();
}

/// A key with modifiers, as "ctrl+z" or "shift+3".
void Viewer::scriptKey(const ScriptEvent& e)
{
    std::string name = e.text;
    bool ctrl = false, shift = false;
    for (size_t plus; (plus = name.find('+')) != std::string::npos && plus + 1 < name.size();) {
        const std::string mod = name.substr(0, plus);
        if (mod == "ctrl") ctrl = true;
        else if (mod == "shift") shift = true;
        else throw InputError(fmt::format("{}:{}: unknown modifier '{}' (ctrl, shift)", e.source, e.line, mod));
        name = name.substr(plus + 1);
    }
    const char code = name.size() == 1 ? name[0] : name == "space" ? ' ' : 0;
    mInteractor->SetKeyEventInformation(ctrl, shift, code, 1, name.c_str());
    mInteractor->InvokeEvent(vtkCommand::KeyPressEvent);
    // Paint suggestions come from a worker thread: a script waits for them, whatever the load, so
    // that the next event sees the camera they turn to.
    if (mSuggesting.valid()) mSuggesting.wait();
    frame();
}

/// Text typed a character at a time (a new class's name).
void Viewer::scriptType(const ScriptEvent& e)
{
    for (const char c : e.text) {
        const std::string sym(1, c);
        mInteractor->SetKeyEventInformation(0, 0, c, 1, sym.c_str());
        mInteractor->InvokeEvent(vtkCommand::KeyPressEvent);
    }
    frame();
}

/// Runs the main loop for @a ms milliseconds, resting between frames where nothing changed.
void Viewer::scriptWait(double ms)
{
    const auto start = Clock::now();
    while (millisecondsSince(start) < ms) {
        frame();
        // Idle frames sleep as the window's timer would; a playing sequence runs frame after frame.
        if (!mLastTick.qChanged && !mPlaying && !mReplayPlaying) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
}

} // namespace vdbpaint::viewer
