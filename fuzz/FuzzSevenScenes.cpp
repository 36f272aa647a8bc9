/// @file FuzzSevenScenes.cpp
/// @brief The "7scenes" reader's text files: the input is a frame's pose file, then (after a
/// "----" line) camera-intrinsics.txt (none without the separator); the frame is opened and read.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

using namespace vdbpaint;
namespace fs = std::filesystem;

namespace {
const fs::path& dir()
{
    static const fs::path d = fuzz::scratchDir() / "7scenes";
    return d;
}
} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    fuzz::writeTinyFrame(dir(), "frame-000000.depth.png", "frame-000000.color.png");
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::vector<std::string> parts = fuzz::splitParts(fuzz::asText(data, size), 2);
    fuzz::writeFile(dir() / "frame-000000.pose.txt", parts[0]);
    const fs::path intrinsics = dir() / "camera-intrinsics.txt";
    if (parts[1].empty()) fs::remove(intrinsics);
    else fuzz::writeFile(intrinsics, parts[1]);
    try {
        SequenceOptions opts;
        opts.format = "7scenes";
        const auto sequence = openSequence(dir(), opts);
        sequence->read(0);
    } catch (const InputError&) {
    }
    return 0;
}
