/// @file FuzzRedwoodReader.cpp
/// @brief The "redwood" reader's trajectory.log on any text; the folder holds two depth images
/// and one colour image, and every frame the log yields is read.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

using namespace vdbpaint;
namespace fs = std::filesystem;

namespace {
const fs::path& dir()
{
    static const fs::path d = fuzz::scratchDir() / "redwood";
    return d;
}
} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    fuzz::writeTinyFrame(dir() / "depth", "000000.png", "");
    fuzz::writeTinyFrame(dir() / "depth", "000001.png", "");
    fuzz::writeTinyFrame(dir() / "image", "", "000000.png");
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    fuzz::writeFile(dir() / "trajectory.log", fuzz::asText(data, size));
    try {
        SequenceOptions opts;
        opts.format = "redwood";
        const auto sequence = openSequence(dir(), opts);
        for (size_t i = 0; i < sequence->size(); ++i) {
            try {
                sequence->read(i);
            } catch (const FrameError&) {
            }
        }
    } catch (const InputError&) {
    }
    return 0;
}
