/// @file FuzzColorImage.cpp
/// @brief readColorImage (the colour frames of every layout) on any bytes: OpenCV picks the
/// decoder by the content, whatever the name.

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
    const fs::path file = fuzz::writeScratch("color.jpg", fuzz::asText(data, size));
    try {
        readColorImage(file);
    } catch (const InputError&) {
    }
    return 0;
}
