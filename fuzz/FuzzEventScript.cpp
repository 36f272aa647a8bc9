/// @file FuzzEventScript.cpp
/// @brief parseEventScript (vdbpaint-viewer --events) on any text.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/session/EventScript.h"

#include <sstream>

using namespace vdbpaint;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        std::istringstream in{std::string(fuzz::asText(data, size))};
        parseEventScript(in, "fuzz", "/nonexistent");
    } catch (const InputError&) {
    }
    return 0;
}
