// TemporaryFile: a signal during a write removes the temporary and keeps the previous file; the
// temporaries of writers that are gone are removed by the next write of the same file.
#include "../CliRunner.h"
#include "../TestData.h"

#include "vdbpaint/core/AtomicFile.h"
#include "vdbpaint/core/Error.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> filesIn(const fs::path& dir)
{
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

/// The pid of a process that has exited (and been reaped).
pid_t deadPid()
{
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return pid;
}

/// Writes "partial" to a temporary of @a file, then raises @a sig while the temporary is open.
void raiseDuringWrite(const fs::path& file, int sig)
{
    writeFileAtomically(file, [sig](std::ostream& out) {
        out << "partial" << std::flush;
        std::raise(sig);
    });
}

} // namespace

TEST(TemporaryFile, SignalDuringAWriteRemovesTheTemporaryAndKeepsTheFile)
{
#if defined(__SANITIZE_THREAD__)
    // ThreadSanitizer delivers a raise()d signal only after the write has finished; signals from
    // another process (Kill.SignalsDuringTheWriteRemoveTheTemporary) it delivers in time.
    GTEST_SKIP() << "raise() is deferred under ThreadSanitizer";
#endif
    TempDir tmp;
    const fs::path file = tmp.path / "out.txt";
    writeFileAtomically(file, [](std::ostream& o) { o << "old"; });
    // A test run in the background (nohup, a shell's &) inherits SIGINT and SIGHUP ignored.
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, SIG_DFL);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        SCOPED_TRACE(sig);
        // The child would die of the signal without the handler too: what the handler adds is
        // that no temporary is left.
        EXPECT_EXIT(raiseDuringWrite(file, sig), ::testing::KilledBySignal(sig), "");
        EXPECT_EQ(readText(file), "old");
        EXPECT_EQ(filesIn(tmp.path), std::vector<std::string>{"out.txt"});
    }
}

TEST(TemporaryFile, AWriteRemovesTheTemporariesOfGoneWritersOnly)
{
    TempDir tmp;
    const pid_t gone = deadPid(), alive = ::getppid();
    for (const pid_t pid : {gone, alive}) {
        std::ofstream(tmp.path / ("scene.tmp-" + std::to_string(pid) + ".vdb")) << "stale";
        // Another output's temporary, whatever its pid, is not this write's business.
        std::ofstream(tmp.path / ("other.tmp-" + std::to_string(pid) + ".vdb")) << "stale";
    }
    writeFileAtomically(tmp.path / "scene.vdb", [](std::ostream& o) { o << "new"; });
    EXPECT_EQ(readText(tmp.path / "scene.vdb"), "new");
    std::vector<std::string> expected{"other.tmp-" + std::to_string(alive) + ".vdb", "other.tmp-" + std::to_string(gone) + ".vdb",
                                      "scene.tmp-" + std::to_string(alive) + ".vdb", "scene.vdb"};
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(filesIn(tmp.path), expected);
}

TEST(TemporaryFile, DestroyedUncommittedRemovesItsFile)
{
    TempDir tmp;
    {
        TemporaryFile t(tmp.path / "a.exr");
        EXPECT_EQ(t.path().filename().string(), "a.tmp-" + std::to_string(::getpid()) + ".exr");
        std::ofstream(t.path()) << "x";
    }
    EXPECT_TRUE(filesIn(tmp.path).empty());
    TemporaryFile t(tmp.path / "b.txt");
    std::ofstream(t.path()) << "y";
    t.commit();
    EXPECT_EQ(readText(tmp.path / "b.txt"), "y");
    EXPECT_THROW(TemporaryFile(tmp.path / "missing" / "c.txt").commit(), InputError);
}
