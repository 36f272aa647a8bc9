#include "vdbpaint/core/AtomicFile.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <unistd.h>

#include <fstream>

namespace vdbpaint {

std::filesystem::path temporaryPathFor(const std::filesystem::path& file)
{
    // Keeps the extension, so writers that pick the encoding by extension (OpenCV, OpenEXR) work.
    std::filesystem::path tmp = file;
    tmp.replace_filename(fmt::format("{}.tmp-{}{}", file.stem().string(), ::getpid(), file.extension().string()));
    return tmp;
}

void commitTemporary(const std::filesystem::path& tmp, const std::filesystem::path& file)
{
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw InputError(fmt::format("{}: cannot write: {}", file.string(), ec.message()));
    }
}

void writeFileAtomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write)
{
    const std::filesystem::path tmp = temporaryPathFor(file);
    const auto discard = [&tmp] {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
    };
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw InputError(fmt::format("{}: cannot create file", file.string()));
        try {
            write(out);
        } catch (...) {
            out.close();
            discard();
            throw;
        }
        // A full disk or a file-size limit shows as a failed write, flush or close.
        out.flush();
        out.close();
        if (out.fail()) {
            discard();
            throw InputError(fmt::format("{}: write failed (disk full?); the previous file is kept", file.string()));
        }
    }
    commitTemporary(tmp, file);
}

} // namespace vdbpaint
