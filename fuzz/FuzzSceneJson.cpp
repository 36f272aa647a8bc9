/// @file FuzzSceneJson.cpp
/// @brief SyntheticScene::fromJson (`vdbpaint sample --scene FILE`) on any text; a scene it
/// accepts renders one small view from its camera path.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/sample/SyntheticScene.h"

#include <random>

using namespace vdbpaint;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    try {
        const auto scene = sample::SyntheticScene::fromJson(std::string(fuzz::asText(data, size)), "fuzz");
        std::mt19937_64 rng(1);
        scene.render(sample::sampleIntrinsics(8, 6), scene.cameraPath(1).front(), true, rng);
    } catch (const InputError&) {
    }
    return 0;
}
