/// @file FuzzSceneLoad.cpp
/// @brief Scene::load (every command's VDB input) on any bytes: OpenVDB's reader behind the
/// magic-number check and the checked stream, then the scene's grids and class metadata.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/scene/Scene.h"

#include <cstdlib>
#include <new>

using namespace vdbpaint;
namespace fs = std::filesystem;

// OpenVDB allocates a compressed block (new char[n]) at the size its header states before reading
// it. Past the memory a process can have, the C++ runtime throws std::bad_alloc, which readVdb
// reports as a damaged file; ASan's operator new instead ends the process on any request over
// 1 TiB. These replacements of every form of new and delete (on malloc and free, which ASan
// still checks) throw std::bad_alloc for a request over kImpossible, below libFuzzer's malloc
// limit (fuzz.sh: 2 GB), so that only what a user would see counts as a finding.
namespace {
constexpr size_t kImpossible = size_t(1) << 30;
void* allocate(size_t size)
{
    if (size > kImpossible) throw std::bad_alloc();
    if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
    throw std::bad_alloc();
}
void* allocateOrNull(size_t size) noexcept { return size > kImpossible ? nullptr : std::malloc(size == 0 ? 1 : size); }
} // namespace
void* operator new(size_t size) { return allocate(size); }
void* operator new[](size_t size) { return allocate(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return allocateOrNull(size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return allocateOrNull(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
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
