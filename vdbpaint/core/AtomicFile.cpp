#include "vdbpaint/core/AtomicFile.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace vdbpaint {

namespace {

// The temporaries being written, for the signal handler: fixed storage, no allocation. A slot is
// owned by whoever moved it to kBusy (a writer filling or emptying it, or the handler reading
// it), so the path is never read while it is written.
enum SlotState : int { kFree, kBusy, kLive };
struct Slot {
    std::atomic<int> state{kFree};
    char path[4096];
};
constexpr int kSlots = 64;
Slot gSlots[kSlots];

extern "C" void removeTemporariesAndDie(int sig)
{
    for (Slot& slot : gSlots) {
        int live = kLive;
        if (slot.state.compare_exchange_strong(live, kBusy)) ::unlink(slot.path);
    }
    // Back to the default action (set here rather than by SA_RESETHAND, which ThreadSanitizer's
    // signal emulation ignores), then, with SA_NODEFER, the process dies of the signal at once:
    // the shell sees 128 + sig.
    struct sigaction fallback {};
    fallback.sa_handler = SIG_DFL;
    sigemptyset(&fallback.sa_mask);
    ::sigaction(sig, &fallback, nullptr);
    ::raise(sig);
}

/// Installs the handler for the signals a user or a session manager ends a run with, where the
/// program has the default action now (an own handler, or SIG_IGN under nohup, stays). Checked
/// at every write, as the program may change an action between writes.
void installSignalHandlers()
{
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old {};
        if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
        struct sigaction action {};
        action.sa_handler = removeTemporariesAndDie;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_NODEFER;
        ::sigaction(sig, &action, nullptr);
    }
}

/// The slot now holding @a tmp (absolute, as the handler may run after a change of folder), or
/// -1 when the path is too long or all slots are taken: the write then goes on unprotected.
int registerTemporary(const std::filesystem::path& tmp)
{
    installSignalHandlers();
    std::error_code ec;
    const std::string path = std::filesystem::absolute(tmp, ec).string();
    if (ec || path.size() >= sizeof(Slot::path)) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int free = kFree;
        if (!gSlots[i].state.compare_exchange_strong(free, kBusy)) continue;
        std::memcpy(gSlots[i].path, path.c_str(), path.size() + 1);
        gSlots[i].state.store(kLive);
        return i;
    }
    return -1;
}

void unregisterTemporary(int slot)
{
    int live = kLive;
    // Fails only while the handler owns the slot, and then the process is about to die.
    if (slot >= 0) gSlots[slot].state.compare_exchange_strong(live, kFree);
}

/// The pid in @a name if it is "<prefix><digits><suffix>", else 0.
pid_t pidInName(const std::string& name, const std::string& prefix, const std::string& suffix)
{
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
        return 0;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
    return pid_t(std::stol(digits));
}

/// Removes the temporaries of @a file left by processes that no longer exist (a SIGKILL, a
/// crash). A temporary whose pid is alive, even if reused by another program, stays.
void removeStaleTemporaries(const std::filesystem::path& file)
{
    const std::string prefix = file.stem().string() + ".tmp-", suffix = file.extension().string();
    const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const pid_t pid = pidInName(it->path().filename().string(), prefix, suffix);
        std::error_code ignored;
        if (pid > 0 && pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH) std::filesystem::remove(it->path(), ignored);
    }
}

} // namespace

std::filesystem::path temporaryPathFor(const std::filesystem::path& file)
{
    // Keeps the extension, so writers that pick the encoding by extension (OpenCV, OpenEXR) work.
    std::filesystem::path tmp = file;
    tmp.replace_filename(fmt::format("{}.tmp-{}{}", file.stem().string(), ::getpid(), file.extension().string()));
    return tmp;
}

TemporaryFile::TemporaryFile(const std::filesystem::path& file)
    : mFile(file), mTmp(temporaryPathFor(file)), mSlot(registerTemporary(mTmp))
{
    removeStaleTemporaries(file);
}

TemporaryFile::~TemporaryFile()
{
    std::error_code ec;
    if (!mCommitted) std::filesystem::remove(mTmp, ec);
    unregisterTemporary(mSlot);
}

void TemporaryFile::commit()
{
    std::error_code ec;
    std::filesystem::rename(mTmp, mFile, ec);
    if (ec) throw InputError(fmt::format("{}: cannot write: {}", mFile.string(), ec.message()));
    mCommitted = true;
}

void writeFileAtomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write)
{
    TemporaryFile tmp(file);
    {
        std::ofstream out(tmp.path(), std::ios::binary | std::ios::trunc);
        if (!out) throw InputError(fmt::format("{}: cannot create file", file.string()));
        write(out);
        // A full disk or a file-size limit shows as a failed write, flush or close.
        out.flush();
        out.close();
        if (out.fail()) throw InputError(fmt::format("{}: write failed (disk full?); the previous file is kept", file.string()));
    }
    tmp.commit();
}

} // namespace vdbpaint
