#include "AnalyticFrames.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/fusion/SequenceFusion.h"
#include "vdbpaint/fusion/TsdfIntegrator.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Four views of a plane; frame 1 has no depth at all, frame 2 only beyond any fusion range.
class PlaneSequence : public SequenceReader {
public:
    std::string format() const override { return "test"; }
    size_t size() const override { return 4; }
    std::string frameName(size_t index) const override { return "plane-" + std::to_string(index) + ".png"; }
    RgbdFrame read(size_t index) const override
    {
        RgbdFrame f = renderFrame(testCamera(80, 60), lookAt({0.01 * double(index), 0, 0}, {0, 0, 1}, {0, -1, 0}),
                                  planeHit({0, 0, 1}, 1.0));
        f.name = frameName(index);
        if (index == 1) f.depth.setTo(0.0f);
        if (index == 2) f.depth.setTo(1000.0f);
        return f;
    }
};

} // namespace

TEST(SequenceFusion, FramesThatFuseNothingAreNamedCountedAndStrictErrors)
{
    const PlaneSequence sequence;
    Scene scene(0.02, 0.08);
    TsdfIntegrator integrator(scene, FusionParams{});
    const SequenceFusionReport report = fuseSequence(sequence, FrameRange{}, integrator, false);
    EXPECT_EQ(report.fused, 2u);
    EXPECT_EQ(report.withoutDepth, 2u);
    ASSERT_EQ(report.skipped.size(), 2u);
    EXPECT_NE(report.skipped[0].find("plane-1.png: no valid depth"), std::string::npos) << report.skipped[0];
    EXPECT_NE(report.skipped[1].find("plane-2.png: no valid depth"), std::string::npos) << report.skipped[1];
    EXPECT_GT(scene.activeVoxelCount(), 0u);

    Scene strictScene(0.02, 0.08);
    TsdfIntegrator strictIntegrator(strictScene, FusionParams{});
    try {
        fuseSequence(sequence, FrameRange{}, strictIntegrator, true);
        FAIL() << "--strict fused past a frame without depth";
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("plane-1.png"), std::string::npos) << e.what();
    }
}
