/// @file FuzzDepthImage.cpp
/// @brief The depth and label image readers on any bytes: as a .png (OpenCV, 16-bit depth and
/// 8/16-bit labels) and as an .exr (OpenEXR, the depth channel search, the data window).

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"

using namespace vdbpaint;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string_view bytes = fuzz::asText(data, size);
    for (const char* name : {"depth.png", "depth.exr"}) {
        const fs::path file = fuzz::writeScratch(name, bytes);
        try {
            readDepthImage(file, 1000.0);
        } catch (const InputError&) {
        }
    }
    try {
        readLabelImage(fuzz::scratchDir() / "depth.png");
    } catch (const InputError&) {
    }
    return 0;
}
