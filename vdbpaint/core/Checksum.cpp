#include "vdbpaint/core/Checksum.h"
#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <vector>

namespace vdbpaint {

uint64_t fnv1a64(const void* bytes, size_t n, uint64_t hash)
{
    const auto* p = static_cast<const unsigned char*>(bytes);
    for (size_t i = 0; i < n; ++i) {
        hash ^= p[i];
        hash *= 0x100000001b3ull;
    }
    return hash;
}

uint64_t fileChecksum(const std::filesystem::path& file, uint64_t bytes)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(fmt::format("{}: cannot be read", file.string()));
    std::vector<char> chunk(1 << 20);
    uint64_t hash = kFnv1aBasis;
    for (uint64_t left = bytes; left > 0 && in;) {
        in.read(chunk.data(), std::streamsize(std::min<uint64_t>(chunk.size(), left)));
        hash = fnv1a64(chunk.data(), size_t(in.gcount()), hash);
        left -= uint64_t(in.gcount());
        if (bytes != UINT64_MAX && left > 0 && !in) throw InputError(fmt::format("{}: read error", file.string()));
    }
    if (in.bad()) throw InputError(fmt::format("{}: read error", file.string()));
    return hash;
}

} // namespace vdbpaint
