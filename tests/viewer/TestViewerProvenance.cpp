// The viewer's provenance view under Xvfb: `display provenance` (and the key o) colours the
// surface by what set each label, with the counts on the status line, and a volume the viewer
// saves has the label_source grid.
#include "ViewerRunner.h"

#include "vdbpaint/render/ImageOutput.h"
#include "vdbpaint/scene/LabelSource.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <regex>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// Pixels of @a image (BGR, as OpenCV reads it) in @a source's colour, shaded: the same hue at
/// any brightness (each channel the colour's times one factor, within rounding). Rows from 100
/// down: above them, the status lines and the legend (in the sources' colours) cover the view.
size_t pixelsOf(const cv::Mat& image, LabelSource source)
{
    const std::array<uint8_t, 3> c = labelSourceColour(source);
    size_t n = 0;
    for (int v = 100; v < image.rows; ++v)
        for (int u = 0; u < image.cols; ++u) {
            const cv::Vec3b p = image.at<cv::Vec3b>(v, u); // B G R
            const double s = p[2] / double(std::max<uint8_t>(c[0], 1));
            if (p[2] < 30) continue;
            n += std::abs(p[1] - c[1] * s) <= 2.0 && std::abs(p[0] - c[2] * s) <= 2.0 && std::abs(p[2] - c[0] * s) <= 2.0;
        }
    return n;
}

} // namespace

TEST(ViewerProvenance, ShowsWhatSetEachLabelAndASaveWritesIt)
{
    TempDir dir;
    const CliResult r = runOnSlab(dir.path,
                                  "radius 0.03\nclass 1\npaint 60 100 80 110\nclass 2\npaint 240 120 250 130\nwait 1500\n"
                                  "display provenance\nscreenshot provenance.png\nkey o\nscreenshot off.png\n",
                                  "--save painted.vdb");
    ASSERT_EQ(r.rc, 0) << r.out;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.out, m, std::regex("provenance: painted (\\d+), propagated (\\d+), forest (\\d+), none (\\d+)")))
        << r.out;
    const unsigned long paintedShown = std::stoul(m[1]), propagatedShown = std::stoul(m[2]);
    EXPECT_GT(paintedShown, 0u);
    EXPECT_GT(propagatedShown, 0u);
    EXPECT_EQ(m[3], "0") << "nothing predicted";
    EXPECT_NE(r.out.find("| provenance"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("| labels over colour"), std::string::npos) << "o turns the view off again:\n" << r.out;

    const cv::Mat shown = cv::imread((dir.path / "provenance.png").string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(shown.empty());
    EXPECT_GT(pixelsOf(shown, LabelSource::Painted), 100u);
    EXPECT_GT(pixelsOf(shown, LabelSource::Propagated), 100u);
    EXPECT_EQ(pixelsOf(shown, LabelSource::Forest), 0u);
    const cv::Mat off = cv::imread((dir.path / "off.png").string(), cv::IMREAD_COLOR);
    EXPECT_LT(pixelsOf(off, LabelSource::Painted), 20u) << "the labels over colour, not the sources";

    const Scene saved = Scene::load(dir.path / "painted.vdb");
    ASSERT_TRUE(saved.labelSource && saved.label && saved.userLabel);
    const LabelSourceCounts n = countLabelSources(*saved.labelSource);
    size_t paintedVoxels = 0;
    const auto user = saved.userLabel->getConstAccessor();
    for (auto it = saved.label->cbeginValueOn(); it; ++it) paintedVoxels += *it != 0 && user.getValue(it.getCoord()) == *it;
    EXPECT_EQ(n.of(LabelSource::Painted), paintedVoxels);
    EXPECT_GT(n.of(LabelSource::Propagated), 0u);
    EXPECT_EQ(n.of(LabelSource::Forest), 0u);
}

TEST(ViewerProvenance, AnUnknownDisplayIsAnErrorNamingTheScriptLine)
{
    TempDir dir;
    const CliResult r = runOnSlab(dir.path, "display sideways\n");
    EXPECT_EQ(r.rc, 1) << r.out;
    EXPECT_NE(r.out.find("events.txt:2: unknown display 'sideways'"), std::string::npos) << r.out;
}
