#include "vdbpaint/core/OutputPath.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

namespace vdbpaint {

namespace fs = std::filesystem;

namespace internal {

std::string lowerCaseExtension(const fs::path& file)
{
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

/// Whether @a a and @a b name one file: equal once made absolute and normal, or one inode.
bool sameFile(const fs::path& a, const fs::path& b)
{
    std::error_code ec;
    if (fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec) && !ec) return true;
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

void checkExtension(const fs::path& output, const std::vector<std::string>& extensions)
{
    const std::string ext = lowerCaseExtension(output);
    if (extensions.empty()) {
        const auto& binary = binaryExtensions();
        if (std::find(binary.begin(), binary.end(), ext) != binary.end())
            throw InputError(fmt::format("{}: this output is a text file; a '{}' name would replace a file of "
                                         "another kind (choose another name)", output.string(), ext));
        return;
    }
    if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
        throw InputError(fmt::format("{}: the output must be a {} file", output.string(), fmt::join(extensions, " or ")));
}

void checkFolder(const fs::path& output)
{
    std::error_code ec;
    if (fs::is_directory(output, ec))
        throw InputError(fmt::format("{}: is a folder; give a file name for the output", output.string()));
    const fs::path folder = output.parent_path().empty() ? fs::path(".") : output.parent_path();
    if (!fs::is_directory(folder, ec))
        throw InputError(fmt::format("{}: cannot write: folder {} does not exist", output.string(), folder.string()));
    if (::access(folder.c_str(), W_OK | X_OK) != 0)
        throw InputError(fmt::format("{}: cannot write: folder {} is not writable", output.string(), folder.string()));
    if (fs::exists(output, ec) && ::access(output.c_str(), W_OK) != 0 && !fs::is_symlink(output, ec))
        throw InputError(fmt::format("{}: cannot write: the file is read-only", output.string()));
}

} // namespace internal

const std::vector<std::string>& binaryExtensions()
{
    static const std::vector<std::string> kBinary = {".vdb", ".ply", ".forest", ".png", ".jpg", ".jpeg", ".exr"};
    return kBinary;
}

void checkOutputPath(const fs::path& output, const std::vector<std::string>& extensions, const std::vector<fs::path>& inputs)
{
    if (output.empty()) throw InputError("the output file name is empty");
    internal::checkFolder(output);
    checkOutputKind(output, extensions, inputs);
}

void checkOutputKind(const fs::path& output, const std::vector<std::string>& extensions, const std::vector<fs::path>& inputs)
{
    if (output.empty()) throw InputError("the output file name is empty");
    internal::checkExtension(output, extensions);
    for (const fs::path& input : inputs)
        if (!input.empty() && internal::sameFile(output, input))
            throw InputError(fmt::format("{}: is also an input of this command; writing it would destroy the input "
                                         "(choose another output name)", output.string()));
}

void prepareOutputFolder(const fs::path& dir)
{
    if (dir.empty()) throw InputError("the output folder name is empty");
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw InputError(fmt::format("{}: is a file; give a folder for the output", dir.string()));
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir, ec))
        throw InputError(fmt::format("{}: cannot create the output folder{}", dir.string(), ec ? ": " + ec.message() : ""));
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
        throw InputError(fmt::format("{}: cannot write: the folder is not writable", dir.string()));
}

void checkDistinctOutputs(const std::vector<fs::path>& outputs)
{
    for (size_t i = 0; i < outputs.size(); ++i)
        for (size_t j = i + 1; j < outputs.size(); ++j)
            if (!outputs[i].empty() && internal::sameFile(outputs[i], outputs[j]))
                throw InputError(fmt::format("{}: given as two outputs of this command", outputs[i].string()));
}

} // namespace vdbpaint
