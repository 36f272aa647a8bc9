#include "viewer/KeyMap.h"

#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <vtkCamera.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>

#include <algorithm>
#include <cctype>

namespace vdbpaint::viewer {

KeyEvent keyEvent(const std::string& keysym, char character, bool ctrl, bool shift)
{
    static const std::string kShiftedDigits = "!@#$%^&*(";
    KeyEvent key{keysym, ctrl, shift};
    // Shift gives "exclam", "at", ... on most layouts, so the character is read too.
    const bool digit = keysym.size() == 1 && keysym[0] >= '1' && keysym[0] <= '9';
    if (const size_t d = kShiftedDigits.find(character); !digit && character && d != std::string::npos) {
        key.keysym = std::string(1, char('1' + d));
        key.shift = true;
    }
    return key;
}

const KeyBinding* findBinding(const std::vector<KeyBinding>& map, const KeyEvent& key)
{
    for (const KeyBinding& b : map)
        if (b.ctrl == key.ctrl && std::find(b.keysyms.begin(), b.keysyms.end(), key.keysym) != b.keysyms.end()) return &b;
    return nullptr;
}

std::string helpText(const std::vector<KeyBinding>& map)
{
    std::string text = "Mouse\n"
                       "  left drag         paint the current class (lasso tool: enclose)\n"
                       "  right drag        erase user labels\n"
                       "  middle drag       rotate (shift: pan); ctrl+left drag also rotates\n"
                       "  wheel             brush radius (ctrl: zoom)\n"
                       "Keys";
    for (const KeyBinding& b : map) text += fmt::format("\n  {:<18}{}", b.keys, b.help);
    return text;
}

const std::vector<KeyBinding>& Viewer::keyMap()
{
    static const std::vector<KeyBinding> map = {
        {false, {"1", "2", "3", "4", "5", "6", "7", "8", "9"}, "1-9", "choose a class (shift+1-9: hide/show it)",
         [](Viewer& v, const KeyEvent& k) { v.chooseClassByKey(k.keysym[0] - '0', k.shift); }},
        {false, {"plus", "equal", "KP_Add", "minus", "KP_Subtract"}, "+  -", "next, previous class",
         [](Viewer& v, const KeyEvent& k) { v.nextClass(k.keysym == "minus" || k.keysym == "KP_Subtract" ? -1 : 1); }},
        {false, {"bracketleft", "bracketright"}, "[  ]", "brush radius",
         [](Viewer& v, const KeyEvent& k) { v.wheel(k.keysym == "bracketleft" ? -1 : 1); }},
        {false, {"a", "t", "p"}, "a  t  p", "annotate, train, predict",
         [](Viewer& v, const KeyEvent& k) {
             v.setMode(k.keysym == "a" ? SessionMode::Annotate : k.keysym == "t" ? SessionMode::Train : SessionMode::Predict);
         }},
        {false, {"c"}, "c", "colour / labels / labels over colour", [](Viewer& v, const KeyEvent&) { v.cycleDisplay(); }},
        {false, {"h"}, "h", "hide/show the current class",
         [](Viewer& v, const KeyEvent&) {
             v.mHidden.flip(size_t(v.mClass));
             v.mImageStale = true;
         }},
        {false, {"l"}, "l", "lasso (enclose) tool on/off",
         [](Viewer& v, const KeyEvent&) {
             v.mLassoTool = !v.mLassoTool;
             v.message(v.mLassoTool ? "lasso tool: drag around an object to enclose it" : "brush tool");
         }},
        {false, {"g"}, "g", "next paint suggestion (where labels are unsure)",
         [](Viewer& v, const KeyEvent&) { v.nextSuggestion(); }},
        {false, {"m"}, "m", "segments view on/off (surface segments in colour)", [](Viewer& v, const KeyEvent&) { v.toggleSegmentsView(); }},
        {false, {"o"}, "o", "provenance view on/off (painted, propagated, forest)",
         [](Viewer& v, const KeyEvent&) { v.toggleProvenanceView(); }},
        {false, {"b"}, "b", "snap brush on/off (paints whole segments)", [](Viewer& v, const KeyEvent&) { v.toggleSnapBrush(); }},
        {true, {"n"}, "ctrl+n", "new class (type its name, Return)",
         [](Viewer& v, const KeyEvent&) {
             if (v.mReplay) v.message("replay: the classes are the session log's");
             else v.mTyping = std::string();
         }},
        {true, {"z", "y"}, "ctrl+z  ctrl+y", "undo, redo", [](Viewer& v, const KeyEvent& k) { v.undoOrRedo(k.keysym == "y"); }},
        {true, {"s"}, "ctrl+s", "save", [](Viewer& v, const KeyEvent&) { v.save(false); }},
        {true, {"e"}, "ctrl+e", "export for Houdini/Blender", [](Viewer& v, const KeyEvent&) { v.exportDcc(); }},
        {false, {"space"}, "space", "play/pause the sequence or the replay",
         [](Viewer& v, const KeyEvent&) {
             if (v.mSequence) v.mPlaying = !v.mPlaying;
             if (v.mReplay) v.toggleReplayPlaying();
         }},
        {false, {"Left", "Right"}, "Left  Right", "replay: previous, next event",
         [](Viewer& v, const KeyEvent& k) { v.stepReplay(k.keysym == "Left" ? -1 : 1); }},
        {false, {"Home", "End"}, "Home  End", "replay: the start, the end",
         [](Viewer& v, const KeyEvent& k) { v.seekReplay(k.keysym == "Home" || !v.mReplay ? 0 : v.mReplay->eventCount()); }},
        {false, {"less", "greater", "comma", "period"}, "<  >", "replay: slower, faster",
         [](Viewer& v, const KeyEvent& k) { v.changeReplaySpeed(k.keysym == "less" || k.keysym == "comma" ? 0.5 : 2.0); }},
        {false, {"n"}, "n", "step a frame of the sequence",
         [](Viewer& v, const KeyEvent&) {
             if (v.mSequence) v.stepSequence();
         }},
        {false, {"f"}, "f", "follow the sensor on/off",
         [](Viewer& v, const KeyEvent&) {
             v.mFollow = !v.mFollow;
             v.updateFrustum();
         }},
        {false, {"r"}, "r", "reset camera", [](Viewer& v, const KeyEvent&) { v.resetCamera(); }},
        {false, {"z", "x"}, "z  x", "zoom in, zoom out",
         [](Viewer& v, const KeyEvent& k) {
             v.mOverlay->GetActiveCamera()->Dolly(k.keysym == "z" ? 1.25 : 0.8);
             v.mViewStale = true;
         }},
        {false, {"question", "F1"}, "?", "this help", [](Viewer& v, const KeyEvent&) { v.mShowHelp = !v.mShowHelp; }},
        {false, {"q", "Escape"}, "q  Esc", "quit", [](Viewer& v, const KeyEvent&) { v.requestQuit(); }},
    };
    return map;
}

void Viewer::keyPress(const std::string& keysym, char character, bool ctrl, bool shift)
{
    mTextDirty = true;
    if (mTyping) return typeClassName(keysym, character);
    if (mQuitAsked) return answerQuit(keysym);
    const KeyEvent key = keyEvent(keysym, character, ctrl, shift);
    if (const KeyBinding* binding = findBinding(keyMap(), key)) binding->action(*this, key);
}

void Viewer::typeClassName(const std::string& keysym, char character)
{
    if (keysym == "Return" || keysym == "KP_Enter") {
        try {
            selectClass(mSession->addClass(*mTyping));
            logClassAdded(mClass);
            message(fmt::format("new class {} '{}'", mClass, *mTyping));
        }
        catch (const InputError& e) {
            message(e.what());
        }
        mTyping.reset();
    }
    else if (keysym == "Escape") mTyping.reset();
    else if (keysym == "BackSpace") {
        if (!mTyping->empty()) mTyping->pop_back();
    }
    else if (std::isalnum(static_cast<unsigned char>(character)) || character == '_' || character == '-')
        mTyping->push_back(character);
}

void Viewer::answerQuit(const std::string& keysym)
{
    if (keysym == "y") {
        // A failed save keeps the window open: the strokes are still there to save elsewhere.
        if (save(false)) mQuit = true;
    }
    else if (keysym == "n") mQuit = true;
    else if (keysym == "Escape") mQuitAsked = false;
    if (mQuit && mInteractor) mInteractor->TerminateApp();
}

void Viewer::chooseClassByKey(int digit, bool hide)
{
    const std::vector<ClassInfo>& classes = mSession->scene().classes.classes();
    if (size_t(digit) >= classes.size()) return;
    if (hide) mHidden.flip(size_t(classes[size_t(digit)].id));
    else selectClass(classes[size_t(digit)].id);
    mImageStale = true;
}

void Viewer::nextClass(int step)
{
    const std::vector<ClassInfo>& classes = mSession->scene().classes.classes();
    size_t position = 1;
    for (size_t i = 0; i < classes.size(); ++i)
        if (classes[i].id == mClass) {
            position = i;
            break;
        }
    const size_t next = step > 0 ? std::min(position + 1, classes.size() - 1) : std::max<size_t>(1, position - 1);
    selectClass(classes[next].id);
}

void Viewer::cycleDisplay()
{
    // From the segments and provenance views, c returns to the colour.
    mDisplay = mDisplay == DisplayMode::Colour ? DisplayMode::Labels : mDisplay == DisplayMode::Labels ? DisplayMode::Blend : DisplayMode::Colour;
    mImageStale = true;
}

} // namespace vdbpaint::viewer
