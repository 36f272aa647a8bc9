/// @file FuzzPlyFile.cpp
/// @brief readPly on any bytes: ascii and both binary encodings, every scalar type, lists.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/PlyFile.h"

#include <cstdlib>

using namespace vdbpaint;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const fs::path file = fuzz::writeScratch("scan.ply", fuzz::asText(data, size));
    try {
        const ScanData scan = readPly(file);
        // What the reader promises: optional attributes have one entry per point, faces index points.
        for (const auto* attribute : {&scan.normals, &scan.colors})
            if (!attribute->empty() && attribute->size() != scan.points.size()) std::abort();
        for (const Eigen::Vector3i& t : scan.triangles)
            if ((t.array() < 0).any() || (t.array() >= int(scan.points.size())).any()) std::abort();
    } catch (const InputError&) {
    }
    return 0;
}
