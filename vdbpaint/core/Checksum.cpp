#include "vdbpaint/core/Checksum.h"
#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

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

uint64_t fileChecksum(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(fmt::format("{}: cannot be read", file.string()));
    std::vector<char> chunk(1 << 20);
    uint64_t hash = kFnv1aBasis;
    while (in) {
        in.read(chunk.data(), std::streamsize(chunk.size()));
        hash = fnv1a64(chunk.data(), size_t(in.gcount()), hash);
    }
    if (in.bad()) throw InputError(fmt::format("{}: read error", file.string()));
    return hash;
}

} // namespace vdbpaint
