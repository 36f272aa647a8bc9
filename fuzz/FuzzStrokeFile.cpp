/// @file FuzzStrokeFile.cpp
/// @brief parseStrokes on any text, with the sample class table and a valid pose file
/// "pose.txt" beside the strokes (for enclose lines).

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/StrokeFile.h"

#include <cstdlib>
#include <sstream>

using namespace vdbpaint;

namespace {

const ClassTable& classes()
{
    static const ClassTable table = [] {
        std::istringstream text("1 wall\n2 floor\n3 table\n4 chair\n7 lamp\n255 last\n");
        return ClassTable::parse(text, "fuzz classes");
    }();
    return table;
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::writeScratch("pose.txt", "1 0 0 0.5\n0 1 0 0.25\n0 0 1 -1\n0 0 0 1\n");
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        std::istringstream in{std::string(fuzz::asText(data, size))};
        for (const Stroke& s : parseStrokes(in, "fuzz", classes(), fuzz::scratchDir())) {
            // formatStroke writes numbers that read back exactly (simulate-strokes and the
            // viewer's session log rely on it), enclose poses inline.
            std::istringstream line(formatStroke(s));
            const std::vector<Stroke> again = parseStrokes(line, "fuzz (formatStroke)", classes(), fuzz::scratchDir());
            if (again.size() != 1 || again[0].kind != s.kind || again[0].radius != s.radius || again[0].points != s.points)
                std::abort();
        }
    } catch (const InputError&) {
    }
    return 0;
}
