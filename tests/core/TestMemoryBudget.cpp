#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace vdbpaint;

TEST(MemoryBudget, SizesParseWithBinaryUnits)
{
    EXPECT_EQ(parseByteSize("1000", "--max-memory"), 1000u);
    EXPECT_EQ(parseByteSize("512K", "--max-memory"), 512u * 1024);
    EXPECT_EQ(parseByteSize("2G", "--max-memory"), 2ull << 30);
    EXPECT_EQ(parseByteSize("1.5GiB", "--max-memory"), 3ull << 29);
    EXPECT_EQ(parseByteSize("3mb", "--max-memory"), 3ull << 20);
    for (const char* bad : {"", "G", "-1G", "0", "2X", "nan", "inf", "1e30T", "2 G", "4GX"}) {
        try {
            parseByteSize(bad, "--max-memory");
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
        }
    }
}

TEST(MemoryBudget, RequireMemoryRefusesAboveTheBudgetWithTheEstimate)
{
    setMemoryBudget(1ull << 30);
    EXPECT_EQ(memoryBudgetBytes(), 1ull << 30);
    EXPECT_NO_THROW(requireMemory(512.0 * 1024 * 1024, "a test", "use less"));
    try {
        requireMemory(3.0 * (1ull << 30), "a test", "use less");
        ADD_FAILURE() << "3 GiB fit a 1 GiB budget";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("a test would need about 3.0 GiB"), std::string::npos) << m;
        EXPECT_NE(m.find("1.0 GiB --max-memory"), std::string::npos) << m;
        EXPECT_NE(m.find("use less"), std::string::npos) << m;
    }
    EXPECT_THROW(requireMemory(std::numeric_limits<double>::infinity(), "a test", "use less"), InputError);
    EXPECT_THROW(requireMemory(std::nan(""), "a test", "use less"), InputError);
    setMemoryBudget(0);
    EXPECT_GT(memoryBudgetBytes(), 1ull << 20) << "the machine's available memory";
}

TEST(MemoryBudget, FormatsBytesReadably)
{
    EXPECT_EQ(formatBytes(512), "512 B");
    EXPECT_EQ(formatBytes(1536), "1.5 KiB");
    EXPECT_EQ(formatBytes(320.0 * 1024 * 1024), "320 MiB");
    EXPECT_EQ(formatBytes(5.0 * (1ull << 40)), "5.0 TiB");
}
