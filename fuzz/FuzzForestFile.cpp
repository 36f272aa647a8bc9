/// @file FuzzForestFile.cpp
/// @brief loadForest on any payload: the target appends the FNV-1a 64 checksum the file format
/// ends with, so the mutations reach the parser rather than the checksum test; a forest that
/// loads must predict.

#include "FuzzInput.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/learn/ForestFile.h"

#include <cstring>
#include <vector>

using namespace vdbpaint;
namespace fs = std::filesystem;

namespace {
uint64_t fnv1a64(const uint8_t* data, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ull;
    for (size_t i = 0; i < n; ++i) {
        h ^= data[i];
        h *= 0x100000001b3ull;
    }
    return h;
}
} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    fuzz::setUpTarget();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    std::string bytes(fuzz::asText(data, size));
    const uint64_t checksum = fnv1a64(data, size);
    bytes.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
    const fs::path file = fuzz::writeScratch("model.forest", bytes);
    try {
        const StreamingForest forest = loadForest(file);
        const int dimension = forest.schema().dimension;
        std::vector<float> features(size_t(dimension) * 2, 0.5f);
        std::fill(features.begin() + dimension, features.end(), std::numeric_limits<float>::quiet_NaN());
        std::vector<float> probabilities(size_t(std::max(forest.classCount(), 1)) * 2);
        forest.predict(features.data(), 2, probabilities.data());
    } catch (const InputError&) {
    }
    return 0;
}
