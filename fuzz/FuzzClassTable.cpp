/// @file FuzzClassTable.cpp
/// @brief ClassTable::parse on any text (class files, a volume's "vdbpaint_classes" metadata);
/// a table it accepts must read back the same from its own toText().

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/ClassTable.h"

#include <cstdlib>
#include <sstream>

using namespace vdbpaint;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        std::istringstream in{std::string(fuzz::asText(data, size))};
        const ClassTable table = ClassTable::parse(in, "fuzz");
        std::istringstream again(table.toText());
        if (ClassTable::parse(again, "fuzz (toText)").toText() != table.toText()) std::abort();
    } catch (const InputError&) {
    }
    return 0;
}
