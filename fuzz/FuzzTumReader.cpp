/// @file FuzzTumReader.cpp
/// @brief The "tum" reader's lists: the input is depth.txt, rgb.txt and groundtruth.txt separated
/// by "----" lines; the sequence is opened and its first frames read (the folder holds the images
/// d.png and c.png for the lists to name).

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

#include <algorithm>

using namespace vdbpaint;
namespace fs = std::filesystem;

namespace {
const fs::path& dir()
{
    static const fs::path d = fuzz::scratchDir() / "tum";
    return d;
}
constexpr size_t kFramesRead = 4; // a list may name thousands of frames; the first few show the parsing
} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    fuzz::writeTinyFrame(dir(), "d.png", "c.png");
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::vector<std::string> parts = fuzz::splitParts(fuzz::asText(data, size), 3);
    fuzz::writeFile(dir() / "depth.txt", parts[0]);
    fuzz::writeFile(dir() / "rgb.txt", parts[1]);
    fuzz::writeFile(dir() / "groundtruth.txt", parts[2]);
    try {
        SequenceOptions opts;
        opts.format = "tum";
        const auto sequence = openSequence(dir(), opts);
        for (size_t i = 0; i < std::min(sequence->size(), kFramesRead); ++i) {
            try {
                sequence->read(i);
            } catch (const FrameError&) {
            }
        }
    } catch (const InputError&) {
    }
    return 0;
}
