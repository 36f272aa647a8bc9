// Blender 3.4 (Debian's package), headless, renders our DCC export coloured by label_color
// through samples/blender/labels.blend: the file Blender users open beside their own export.
#include "../CliRunner.h"
#include "../TestData.h"
#include "../scene/LevelSetFixtures.h"

#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/scene/LevelSetImport.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>

using namespace vdbpaint;
using namespace vdbpaint::test;
namespace fs = std::filesystem;

namespace {

const std::array<ClassInfo, 5> kSphereClasses = {{{1, "east", {220, 40, 40}},
                                                  {2, "north", {40, 200, 60}},
                                                  {3, "west", {40, 80, 220}},
                                                  {4, "south", {230, 200, 40}},
                                                  {5, "cap", {200, 60, 220}}}};

/// A 0.3 m sphere at the origin labelled by quadrant of longitude (east: -45 to 45 degrees, then
/// counter-clockwise), its top above z = 0.2 m the cap.
Scene quadrantSphere(const fs::path& dir)
{
    openvdb::io::File(dir / "sphere.vdb").write(movedColouredSphere({0, 0, 0}, {0, 0, 0}, "surface"));
    Scene scene = importLevelSet(dir / "sphere.vdb");
    for (const ClassInfo& info : kSphereClasses) scene.classes.insert(info, "test");
    scene.label = scene.createLabelGrid("label");
    for (auto it = scene.sdf->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d p = scene.sdf->indexToWorld(it.getCoord());
        const double quarter = std::floor(std::atan2(p.y(), p.x()) / (M_PI / 2) + 0.5);
        const int id = p.z() > 0.2 ? 5 : 1 + (static_cast<int>(quarter) + 4) % 4;
        scene.label->tree().setValueOn(it.getCoord(), id);
    }
    return scene;
}

/// The pixels of @a image (BGR) within 8 levels of @a rgb in every channel: the file's view
/// transform is Raw, so an opaque, emitting voxel shows its label_color unchanged.
int pixelsOfColour(const cv::Mat& image, const std::array<uint8_t, 3>& rgb)
{
    const cv::Vec3b bgr(rgb[2], rgb[1], rgb[0]);
    int count = 0;
    for (auto it = image.begin<cv::Vec3b>(); it != image.end<cv::Vec3b>(); ++it)
        count += std::abs((*it)[0] - bgr[0]) <= 8 && std::abs((*it)[1] - bgr[1]) <= 8 && std::abs((*it)[2] - bgr[2]) <= 8;
    return count;
}

} // namespace

TEST(BlenderRender, TheExportRendersInItsClassColours)
{
    VDBPAINT_REQUIRE_TOOL("blender", "blender");
    TempDir tmp;
    exportDccVdb(quadrantSphere(tmp.path), tmp.path / "labels.vdb");
    fs::copy_file(sourceDir() / "samples" / "blender" / "labels.blend", tmp.path / "labels.blend");
    // -o //render_# writes render_1.png beside the .blend; its volume reads //labels.vdb.
    const int rc = run("cd " + quote(tmp.path) + " && blender -b labels.blend -o //render_# -F PNG -x 1 -f 1" +
                       " >blender.log 2>&1");
    ASSERT_EQ(rc, 0) << readText(tmp.path / "blender.log");
    const cv::Mat image = cv::imread((tmp.path / "render_1.png").string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << readText(tmp.path / "blender.log");

    // The camera looks from the south-east, above: it sees the east, south and cap classes, each
    // over thousands of the 240x180 pixels, and the edges of north and west.
    int coloursSeen = 0;
    for (const ClassInfo& info : kSphereClasses) {
        const int pixels = pixelsOfColour(image, info.color);
        coloursSeen += pixels > 1000;
        RecordProperty(info.name, pixels);
    }
    EXPECT_GE(coloursSeen, 3) << "fewer than three class colours in " << (tmp.path / "render_1.png");
    if (const char* keep = std::getenv("VDBPAINT_KEEP_RENDER")) fs::copy_file(tmp.path / "render_1.png", keep, fs::copy_options::overwrite_existing);
}
