#pragma once
// The viewer's key map: one table says which keys do what, and both the key dispatch and the
// help overlay are generated from it.
#include <string>
#include <vector>

namespace vdbpaint::viewer {

class Viewer;

/// A key press as the map sees it. A shifted digit arrives as its digit with shift set (layouts
/// give "exclam", "at", ... for shift+1, shift+2, ...).
struct KeyEvent {
    std::string keysym; ///< VTK key name ("a", "space", "bracketleft", ...)
    bool ctrl = false, shift = false;
};

/// One row of the map: the keys (with or without Ctrl), their line in the help, what they do.
struct KeyBinding {
    bool ctrl = false;
    std::vector<std::string> keysyms; ///< the VTK key names that trigger it
    const char* keys;                 ///< the keys as the help shows them
    const char* help;
    void (*action)(Viewer&, const KeyEvent&);
};

/// Reads a VTK key press (name, character, modifiers) as a KeyEvent.
KeyEvent keyEvent(const std::string& keysym, char character, bool ctrl, bool shift);

/// The row @a key triggers in @a map, or null.
const KeyBinding* findBinding(const std::vector<KeyBinding>& map, const KeyEvent& key);

/// The help overlay: the mouse, then one line per row of @a map.
std::string helpText(const std::vector<KeyBinding>& map);

} // namespace vdbpaint::viewer
