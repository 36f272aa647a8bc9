/// @file FuzzSceneLoad.cpp
/// @brief Scene::load (every command's VDB input) on any bytes: OpenVDB's reader behind the
/// magic-number check and the checked stream, then the scene's grids and class metadata.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"

using namespace vdbpaint;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::quietLogging();
    fuzz::limitMemory();
    initializeOpenVdb();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const fs::path file = fuzz::writeScratch("scene.vdb", fuzz::asText(data, size));
    try {
        const Scene scene = Scene::load(file);
        scene.activeVoxelCount();
        scene.memoryBytes();
    } catch (const InputError&) {
    }
    return 0;
}
