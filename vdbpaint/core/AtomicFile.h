#pragma once
/// @file AtomicFile.h
/// @brief Writing an output so that an interrupted run leaves the previous file intact.

#include <filesystem>
#include <functional>
#include <ostream>

namespace vdbpaint {

/// The temporary name used beside @a file while it is written ("<stem>.tmp-<pid><ext>").
std::filesystem::path temporaryPathFor(const std::filesystem::path& file);

/// The temporary of one write of @a file (temporaryPathFor). While it exists, SIGINT, SIGTERM and
/// SIGHUP remove it before the process dies of the signal (exit status 130, 143, 129): the
/// handler is installed with the first one, where the program left the default action. Creating
/// one first removes the temporaries of @a file whose process is gone (killed by SIGKILL). The
/// destructor removes the temporary unless commit() renamed it.
class TemporaryFile {
public:
    explicit TemporaryFile(const std::filesystem::path& file);
    ~TemporaryFile();
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;

    const std::filesystem::path& path() const { return mTmp; }
    /// Renames the finished temporary over the file, or removes it and throws InputError.
    void commit();

private:
    std::filesystem::path mFile, mTmp;
    int mSlot; ///< its entry in the signal handler's list, -1 if the list is full
    bool mCommitted = false;
};

/// Calls @a write with a binary stream on a TemporaryFile beside @a file, then renames it over
/// @a file. On any failure the temporary is removed and InputError naming @a file is thrown.
void writeFileAtomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write);

} // namespace vdbpaint
