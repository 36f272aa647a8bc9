#include "LabelFixtures.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/label/Enclose.h"
#include "vdbpaint/label/Labeling.h"

#include <gtest/gtest.h>

using namespace vdbpaint;
using namespace vdbpaint::test;

namespace {

/// A blue plane with a red 12 x 12 voxel square centred at (-10, 5).
Scene planeWithSquare()
{
    return colouredPlane([](int x, int y) {
        const bool square = x >= -16 && x < -4 && y >= -1 && y < 11;
        return square ? openvdb::Vec3f(0.85f, 0.15f, 0.1f) : openvdb::Vec3f(0.1f, 0.2f, 0.8f);
    });
}

/// A camera 0.5 m above the plane looking straight down, 200 x 200 pixels, f = 200.
Stroke encloseAround(double x0, double y0, double x1, double y1, int classId)
{
    Stroke s;
    s.kind = Stroke::Kind::Enclose;
    s.classId = classId;
    s.line = 7;
    s.intrinsics.fx = s.intrinsics.fy = 200;
    s.intrinsics.cx = s.intrinsics.cy = 99.5;
    s.intrinsics.width = s.intrinsics.height = 200;
    s.cameraToWorld = lookAt(Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitY());
    // World points -> pixels with the same camera.
    const Pose toCamera = s.cameraToWorld.inverse();
    for (const auto& w : {Eigen::Vector3d(x0, y0, 0), Eigen::Vector3d(x1, y0, 0), Eigen::Vector3d(x1, y1, 0), Eigen::Vector3d(x0, y1, 0)}) {
        const Eigen::Vector3d c = toCamera * w;
        s.polygon.emplace_back(200 * c.x() / c.z() + 99.5, 200 * c.y() / c.z() + 99.5);
    }
    return s;
}

} // namespace

TEST(Enclose, LabelsTheEnclosedObjectAndNotItsSurroundings)
{
    Scene scene = planeWithSquare();
    MeanFieldParams params;
    params.thetaBackground = 5.5; // a lone gesture: stop at the colour edge
    MeanFieldSolver solver(scene, params);
    // A rough polygon, a few centimetres larger than the 12 cm square on every side.
    applyStroke(scene, solver, encloseAround(-0.2, -0.04, 0.0, 0.14, 3));
    solveToConvergence(solver, 300);
    solver.writeLabels();
    int inside = 0, insideTotal = 0, outsideWrong = 0;
    for (int x = -kPlaneHalfWidth; x < kPlaneHalfWidth; ++x)
        for (int y = -kPlaneHalfWidth; y < kPlaneHalfWidth; ++y) {
            const bool square = x >= -16 && x < -4 && y >= -1 && y < 11;
            const int label = surfaceLabel(scene, x, y);
            if (square) {
                ++insideTotal;
                inside += label == 3;
            } else {
                outsideWrong += label == 3;
            }
        }
    EXPECT_GT(double(inside) / insideTotal, 0.95);
    EXPECT_LT(outsideWrong, 20);
}

TEST(Enclose, APolygonOffTheSurfaceIsAnErrorNamingTheLine)
{
    Scene scene = planeWithSquare();
    Stroke s = encloseAround(-0.2, -0.04, 0.0, 0.14, 3);
    for (auto& p : s.polygon) p += Eigen::Vector2d(1000, 1000);
    s.source = "room.strokes";
    try {
        encloseUnary(scene, s);
        FAIL() << "expected an error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("room.strokes:7: enclose stroke"), std::string::npos) << e.what();
    }
}
