#include "IoTestHelpers.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/SequenceReader.h"

using namespace vdbpaint;
using namespace vdbpaint::test;

TEST(SequenceFormat, TableListsLayoutsInDetectionOrder)
{
    const auto& formats = sequenceFormats();
    ASSERT_EQ(formats.size(), 3u);
    EXPECT_EQ(formats[0].name, "7scenes");
    EXPECT_EQ(formats[1].name, "redwood");
    EXPECT_EQ(formats[2].name, "tum");
    for (const SequenceFormat& f : formats) {
        EXPECT_FALSE(f.description.empty());
        EXPECT_NE(f.detect, nullptr);
        EXPECT_NE(f.open, nullptr);
    }
}

TEST(SequenceFormat, MissingFolderIsInputErrorNamingIt)
{
    TempDir tmp;
    const fs::path missing = tmp.path / "no-such-sequence";
    const std::string msg = messageOf<InputError>([&] { openSequence(missing); });
    EXPECT_PRED2(contains, msg, missing.string());
    EXPECT_PRED2(contains, msg, "no such folder");
}

TEST(SequenceFormat, FileInsteadOfFolderIsInputError)
{
    TempDir tmp;
    writeText(tmp.path / "depth.txt", "1 a.png\n");
    const std::string msg = messageOf<InputError>([&] { openSequence(tmp.path / "depth.txt"); });
    EXPECT_PRED2(contains, msg, (tmp.path / "depth.txt").string() + ": not a folder");
}

TEST(SequenceFormat, EmptyFolderIsInputErrorListingExpectedLayouts)
{
    TempDir tmp;
    const std::string msg = messageOf<InputError>([&] { openSequence(tmp.path); });
    EXPECT_PRED2(contains, msg, tmp.path.string());
    for (const char* name : {"7scenes", "redwood", "tum", "trajectory.log", "rgb.txt"}) EXPECT_PRED2(contains, msg, name);
}

TEST(SequenceFormat, LayoutWithZeroFramesIsInputError)
{
    TempDir tmp;
    fs::create_directories(tmp.path / "depth");
    writeText(tmp.path / "trajectory.log", "");
    const std::string msg = messageOf<InputError>([&] { openSequence(tmp.path); });
    EXPECT_PRED2(contains, msg, tmp.path.string());
    EXPECT_PRED2(contains, msg, "no frames");
}

TEST(SequenceFormat, UnknownFormatIsInputErrorListingKnownNames)
{
    VDBPAINT_REQUIRE_DATA("formats");
    SequenceOptions opts;
    opts.format = "scannet";
    const std::string msg = messageOf<InputError>([&] { openSequence(sharedData() / "formats", opts); });
    EXPECT_PRED2(contains, msg, "'scannet'");
    EXPECT_PRED2(contains, msg, "7scenes, redwood, tum");
}

TEST(SequenceFormat, ExplicitFormatOverridesDetection)
{
    VDBPAINT_REQUIRE_DATA("formats");
    TempDir tmp;
    // A TUM folder that also holds a stray 7-Scenes depth file, which auto-detection sees first.
    fs::create_directories(tmp.path / "depth");
    fs::create_directories(tmp.path / "rgb");
    const fs::path tum = sharedData() / "formats" / "other_formats";
    fs::copy_file(tum / "TUM_depth.png", tmp.path / "depth" / "1.0.png");
    fs::copy_file(tum / "TUM_color.png", tmp.path / "rgb" / "1.0.png");
    fs::copy_file(tum / "TUM_depth.png", tmp.path / "frame-000000.depth.png");
    writeText(tmp.path / "depth.txt", "1.0 depth/1.0.png\n");
    writeText(tmp.path / "rgb.txt", "1.0 rgb/1.0.png\n");
    writeText(tmp.path / "groundtruth.txt", "1.0 0 0 0 0 0 0 1\n");

    EXPECT_EQ(openSequence(tmp.path)->format(), "7scenes");
    SequenceOptions opts;
    opts.format = "tum";
    const auto seq = openSequence(tmp.path, opts);
    EXPECT_EQ(seq->format(), "tum");
    ASSERT_EQ(seq->size(), 1u);
    EXPECT_EQ(seq->read(0).color.cols, 640);
}

TEST(SequenceFormat, ExplicitFormatWhoseFilesAreMissingIsInputError)
{
    VDBPAINT_REQUIRE_DATA("7scenes-redkitchen");
    SequenceOptions opts;
    opts.format = "redwood";
    const std::string msg = messageOf<InputError>([&] { openSequence(sharedData() / "7scenes-redkitchen", opts); });
    EXPECT_PRED2(contains, msg, "trajectory.log");
}

TEST(SequenceFormat, NonPositiveDepthScaleIsInputError)
{
    VDBPAINT_REQUIRE_DATA("formats");
    SequenceOptions opts;
    opts.depthScale = 0.0;
    const std::string msg = messageOf<InputError>([&] { openSequence(sharedData() / "formats", opts); });
    EXPECT_PRED2(contains, msg, "--depth-scale");
}
