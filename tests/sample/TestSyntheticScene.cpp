// The synthetic sample: analytic ray casts, the noise model, the written sequence and the CLI.
#include "../TestData.h"

#include "vdbpaint/core/Camera.h"
#include "vdbpaint/core/Error.h"
#include "vdbpaint/sample/SensorNoise.h"
#include "vdbpaint/sample/SyntheticScene.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using vdbpaint::InputError;
using vdbpaint::Pose;
using namespace vdbpaint::sample;

namespace {

std::string readText(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// A minimal scene: classes 0..2 and the given primitives (JSON objects, comma separated).
std::string sceneJson(const std::string& primitives)
{
    return R"({"classes": [{"id": 0, "name": "background", "color": [0, 0, 0]},
                           {"id": 1, "name": "wall", "color": [255, 0, 0]},
                           {"id": 2, "name": "ball", "color": [0, 255, 0]}],
               "primitives": [)" +
           primitives + "]}";
}

/// A camera at the origin looking along world +z (identity camera-to-world).
const Pose kIdentity = Pose::Identity();

/// The message of the InputError @a f throws, or "" when it throws none.
template <class F>
std::string inputErrorOf(F f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

/// Options for a small sequence: @a frames frames of @a width x @a height, noise seed @a seed.
SampleOptions smallSample(int frames, int width, int height, uint64_t seed)
{
    SampleOptions opts;
    opts.frames = frames;
    opts.width = width;
    opts.height = height;
    opts.seed = seed;
    return opts;
}

} // namespace

TEST(SyntheticScene, RayDownOntoTheFloorHitsZeroWithFloorClassAndUpNormal)
{
    const auto scene = SyntheticScene::builtin();
    // Between the table and the walls, clear of chairs, crate and ball.
    const auto hit = scene.intersect({1.5, -1.5, 2.0}, {0.0, 0.0, -1.0});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->point.z(), 0.0, 1e-9);
    EXPECT_NEAR(hit->distance, 2.0, 1e-9);
    EXPECT_EQ(hit->classId, 1); // floor
    EXPECT_EQ(hit->instanceId, 1);
    EXPECT_NEAR((hit->normal - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
    ASSERT_NE(scene.classes().find(1), nullptr);
    EXPECT_EQ(scene.classes().find(1)->name, "floor");
}

TEST(SyntheticScene, RayIntoSphereHitsAtCentreDistanceMinusRadius)
{
    const auto scene = SyntheticScene::fromJson(
        sceneJson(R"({"type": "sphere", "center": [1, 2, 3], "radius": 0.5, "class": 2, "instance": 7, "color": [10, 20, 30]})"),
        "test");
    const Eigen::Vector3d origin(4, 6, 3), dir = (Eigen::Vector3d(1, 2, 3) - origin).normalized(); // 5 m away
    const auto hit = scene.intersect(origin, dir);
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->distance, 4.5, 1e-9);
    EXPECT_EQ(hit->classId, 2);
    EXPECT_EQ(hit->instanceId, 7);
    EXPECT_NEAR(hit->normal.dot(-dir), 1.0, 1e-9);
    EXPECT_FALSE(scene.intersect(origin, -dir)); // away from the sphere: nothing
    // From inside, the far side is seen, with the normal facing the ray origin.
    const auto inside = scene.intersect({1, 2, 3}, {1, 0, 0});
    ASSERT_TRUE(inside);
    EXPECT_NEAR(inside->distance, 0.5, 1e-9);
    EXPECT_NEAR(inside->normal.x(), -1.0, 1e-9);
}

TEST(SyntheticScene, CylinderAndBoxHitsMatchTheirGeometry)
{
    const auto scene = SyntheticScene::fromJson(
        sceneJson(R"({"type": "cylinder", "center": [0, 0], "radius": 0.1, "zmin": 0, "zmax": 1, "class": 2, "instance": 1, "color": [1, 2, 3]},
                     {"type": "box", "min": [2, -1, 0], "max": [3, 1, 1], "class": 1, "instance": 2, "color": [1, 2, 3]})"),
        "test");
    const auto side = scene.intersect({-1, 0, 0.5}, {1, 0, 0});
    ASSERT_TRUE(side);
    EXPECT_NEAR(side->distance, 0.9, 1e-9);
    EXPECT_EQ(side->instanceId, 1);
    const auto cap = scene.intersect({0.05, 0, 3}, {0, 0, -1});
    ASSERT_TRUE(cap);
    EXPECT_NEAR(cap->point.z(), 1.0, 1e-9);
    EXPECT_NEAR(cap->normal.z(), 1.0, 1e-12);
    // Passing beside the cylinder reaches the box face at x = 2.
    const auto box = scene.intersect({0, 0.5, 0.5}, {1, 0, 0});
    ASSERT_TRUE(box);
    EXPECT_NEAR(box->distance, 2.0, 1e-9);
    EXPECT_EQ(box->classId, 1);
    EXPECT_NEAR(box->normal.x(), -1.0, 1e-12);
}

TEST(SyntheticScene, FrontoParallelWallDepthIsExactWithoutNoiseAndKinectLikeWithIt)
{
    const double wallDistance = 2.0;
    const auto scene = SyntheticScene::fromJson(
        sceneJson(R"({"type": "box", "min": [-20, -20, 2], "max": [20, 20, 2.1], "class": 1, "instance": 1, "color": [200, 200, 200]})"),
        "test");
    const auto k = sampleIntrinsics(160, 120);
    std::mt19937_64 rng(5);
    const auto exact = scene.render(k, kIdentity, false, rng);
    double maxError = 0;
    for (int v = 0; v < exact.depth.rows; ++v)
        for (int u = 0; u < exact.depth.cols; ++u)
            maxError = std::max(maxError, std::abs(exact.depth.at<float>(v, u) - wallDistance));
    EXPECT_LT(maxError, 1e-6);
    EXPECT_EQ(cv::countNonZero(exact.label == 1), 160 * 120);

    const auto noisy = scene.render(k, kIdentity, true, rng);
    double sum = 0, sumSq = 0;
    int valid = 0;
    for (int v = 0; v < noisy.depth.rows; ++v)
        for (int u = 0; u < noisy.depth.cols; ++u) {
            const float z = noisy.depth.at<float>(v, u);
            if (z <= 0) continue;
            const double e = z - wallDistance;
            sum += e;
            sumSq += e * e;
            ++valid;
        }
    ASSERT_GT(valid, 160 * 120 * 9 / 10); // no edges, no grazing angles: nearly nothing drops
    const double mean = sum / valid, sd = std::sqrt(sumSq / valid - mean * mean);
    const double sigma = kinectAxialSigma(wallDistance);
    EXPECT_GT(sd, sigma / 2);
    EXPECT_LT(sd, sigma * 2);
    EXPECT_LT(std::abs(mean), sigma / 4);
    // Quantised to millimetres.
    const float z = noisy.depth.at<float>(60, 80);
    EXPECT_NEAR(z * 1000.0, std::round(z * 1000.0), 1e-3);
}

TEST(SyntheticScene, LabelsShowTheSurfaceClassAndZeroWhereRaysEscape)
{
    // The ball straight ahead, nothing else: the centre pixel sees it, the corners see nothing.
    const auto scene = SyntheticScene::fromJson(
        sceneJson(R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "class": 2, "instance": 4, "color": [10, 200, 30], "texture": {"type": "plain"}})"),
        "test");
    std::mt19937_64 rng(1);
    const auto f = scene.render(sampleIntrinsics(160, 120), kIdentity, true, rng);
    EXPECT_EQ(f.label.at<uint16_t>(60, 80), 2);
    EXPECT_EQ(f.instance.at<uint16_t>(60, 80), 4);
    EXPECT_NEAR(f.cleanDepth.at<float>(60, 80), 2.5, 1e-6);
    EXPECT_EQ(f.label.at<uint16_t>(0, 0), 0);
    EXPECT_EQ(f.instance.at<uint16_t>(119, 159), 0);
    EXPECT_EQ(f.depth.at<float>(0, 0), 0.0f);
    EXPECT_EQ(f.cleanDepth.at<float>(0, 0), 0.0f);
    // Facing the light less than the top, the ball's front is still clearly green.
    const cv::Vec3b rgb = f.color.at<cv::Vec3b>(60, 80);
    EXPECT_GT(rgb[1], 100);
    EXPECT_LT(rgb[0], 40);

    // The built-in room seen from above the table: table top at the centre pixel.
    const auto room = SyntheticScene::builtin();
    Pose down = Pose::Identity();
    down.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(); // +z_cam = -z_world
    down.translation() = Eigen::Vector3d(0, 0, 2.0);
    const auto top = room.render(sampleIntrinsics(160, 120), down, false, rng);
    EXPECT_EQ(top.label.at<uint16_t>(60, 80), 3); // table
    EXPECT_NEAR(top.depth.at<float>(60, 80), 2.0 - 0.76, 1e-6);
}

TEST(SyntheticScene, CameraPathSeesEveryClassWithinKinectRange)
{
    const auto room = SyntheticScene::builtin();
    const auto k = sampleIntrinsics(80, 60);
    const auto poses = room.cameraPath(24);
    ASSERT_EQ(poses.size(), 24u);
    std::set<int> seen;
    std::mt19937_64 rng(1);
    for (const Pose& pose : poses) {
        const auto f = room.render(k, pose, false, rng);
        int valid = 0, inRange = 0;
        for (int v = 0; v < f.label.rows; ++v)
            for (int u = 0; u < f.label.cols; ++u) {
                seen.insert(f.label.at<uint16_t>(v, u));
                const float z = f.depth.at<float>(v, u);
                valid += z > 0;
                inRange += z >= 0.5f && z <= 4.5f;
            }
        EXPECT_GT(valid, k.width * k.height * 7 / 10); // views through the open side see sky
        EXPECT_GT(inRange, valid * 9 / 10);
        // Rigid and looking down at the scene (camera +z has a negative world z).
        EXPECT_NEAR((pose.linear() * pose.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
        EXPECT_LT(pose.linear().col(2).z(), 0.0);
    }
    for (const vdbpaint::ClassInfo& c : room.classes().classes())
        if (c.id != 0) {
            EXPECT_TRUE(seen.count(c.id)) << "class " << c.name << " never seen";
        }
}

TEST(SyntheticScene, BuiltinRoomAndClassTableAreTheShippedFiles)
{
    // The configure step embeds samples/room.json byte for byte.
    EXPECT_EQ(readText(vdbpaint::test::sourceDir() / "samples" / "room.json"), builtinRoomJson());
    EXPECT_EQ(readText(vdbpaint::test::sourceDir() / "samples" / "classes.txt"),
              SyntheticScene::builtin().classes().toText());
}

TEST(SyntheticScene, BadDescriptionsNameTheFileAndPrimitive)
{
    EXPECT_NE(inputErrorOf([] { SyntheticScene::fromJson("{\"classes\": [", "bad.json"); }).find("bad.json: invalid JSON"),
              std::string::npos);
    // Found by FuzzSceneJson: a number too large for a double escaped as nlohmann's out_of_range.
    EXPECT_NE(inputErrorOf([] { SyntheticScene::fromJson("{\"x\": 7E777777}", "big.json"); }).find("big.json: invalid JSON"),
              std::string::npos);
    const std::string ok = R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "class": 2, "instance": 4, "color": [1, 2, 3]})";
    const std::string unknown =
        inputErrorOf([&] { SyntheticScene::fromJson(sceneJson(ok + ", " + ok + R"(, {"type": "cone"})"), "room2.json"); });
    EXPECT_NE(unknown.find("room2.json: primitive 2 (cone): unknown primitive type"), std::string::npos) << unknown;
    const std::string missing = inputErrorOf([] {
        SyntheticScene::fromJson(sceneJson(R"({"type": "box", "min": [0, 0, 0], "class": 1, "instance": 1, "color": [1, 2, 3]})"), "x.json");
    });
    EXPECT_NE(missing.find("x.json: primitive 0 (box): missing field 'max'"), std::string::npos) << missing;
    const std::string badClass = inputErrorOf([] {
        SyntheticScene::fromJson(
            sceneJson(R"({"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "class": 9, "instance": 1, "color": [1, 2, 3]})"), "y.json");
    });
    EXPECT_NE(badClass.find("y.json: primitive 0 (sphere): class 9"), std::string::npos) << badClass;
    // The classes form a ClassTable: ids 0..255, unique single-word names.
    const auto classesError = [](const std::string& classes) {
        return inputErrorOf([&] {
            SyntheticScene::fromJson(R"({"classes": [{"id": 0, "name": "background", "color": [0, 0, 0]}, )" + classes +
                                         R"(], "primitives": [{"type": "sphere", "center": [0, 0, 3], "radius": 0.5, "class": 1, "instance": 1, "color": [1, 2, 3]}]})",
                                     "c.json");
        });
    };
    const std::string bigId = classesError(R"({"id": 256, "name": "wall", "color": [1, 2, 3]})");
    EXPECT_NE(bigId.find("c.json: class 1: 'id' must be an integer in 0..255"), std::string::npos) << bigId;
    const std::string twice = classesError(R"({"id": 2, "name": "wall", "color": [1, 2, 3]}, {"id": 1, "name": "wall", "color": [1, 2, 3]})");
    EXPECT_NE(twice.find("c.json: class 1: class name 'wall' is already used by id 1"), std::string::npos) << twice;
    EXPECT_NE(inputErrorOf([] { SyntheticScene::load("/nonexistent/scene.json"); }).find("/nonexistent/scene.json"),
              std::string::npos);
}

TEST(SampleSequence, SameSeedGivesIdenticalFilesAndAnotherSeedDiffers)
{
    vdbpaint::test::TempDir tmp;
    const auto room = SyntheticScene::builtin();
    SampleOptions opts = smallSample(2, 80, 60, 42);
    writeSampleSequence(room, tmp.path / "a", opts);
    writeSampleSequence(room, tmp.path / "b", opts);
    opts.seed = 43;
    writeSampleSequence(room, tmp.path / "c", opts);
    for (const char* name : {"frame-000000.depth.png", "frame-000001.depth.png", "frame-000001.color.png",
                             "frame-000001.label.png", "frame-000001.pose.txt", "camera-intrinsics.txt", "classes.txt"}) {
        EXPECT_EQ(readText(tmp.path / "a" / name), readText(tmp.path / "b" / name)) << name;
        EXPECT_FALSE(readText(tmp.path / "a" / name).empty()) << name;
    }
    EXPECT_NE(readText(tmp.path / "a" / "frame-000001.depth.png"), readText(tmp.path / "c" / "frame-000001.depth.png"));
    // Noise changes measurements, never the ground truth.
    EXPECT_EQ(readText(tmp.path / "a" / "frame-000001.label.png"), readText(tmp.path / "c" / "frame-000001.label.png"));

    // A shorter run into the same folder leaves no stale frames.
    opts.frames = 1;
    writeSampleSequence(room, tmp.path / "a", opts);
    EXPECT_FALSE(fs::exists(tmp.path / "a" / "frame-000001.depth.png"));
    EXPECT_TRUE(fs::exists(tmp.path / "a" / "frame-000000.depth.png"));
}

TEST(SampleSequence, WrittenFilesDecodeToTheRenderedFrame)
{
    vdbpaint::test::TempDir tmp;
    const auto room = SyntheticScene::builtin();
    const SampleOptions opts = smallSample(3, 64, 48, 7);
    writeSampleSequence(room, tmp.path, opts);

    const Pose pose = room.cameraPath(3)[2];
    const auto expected = renderSampleFrame(room, opts, 2);

    const cv::Mat depth = cv::imread((tmp.path / "frame-000002.depth.png").string(), cv::IMREAD_ANYDEPTH);
    ASSERT_EQ(depth.type(), CV_16UC1);
    cv::Mat expectedMm;
    expected.depth.convertTo(expectedMm, CV_16U, 1000.0);
    EXPECT_EQ(cv::countNonZero(depth != expectedMm), 0);
    const cv::Mat label = cv::imread((tmp.path / "frame-000002.label.png").string(), cv::IMREAD_ANYDEPTH);
    EXPECT_EQ(cv::countNonZero(label != expected.label), 0);
    const cv::Mat bgr = cv::imread((tmp.path / "frame-000002.color.png").string(), cv::IMREAD_COLOR);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    EXPECT_EQ(bgr.at<cv::Vec3b>(24, 32)[0], expected.color.at<cv::Vec3b>(24, 32)[2]); // BGR on disk

    const Pose read = vdbpaint::readPoseFile(tmp.path / "frame-000002.pose.txt");
    EXPECT_LT((read.matrix() - pose.matrix()).cwiseAbs().maxCoeff(), 1e-8);
    std::istringstream k(readText(tmp.path / "camera-intrinsics.txt"));
    double K[9];
    for (double& x : K) ASSERT_TRUE(k >> x);
    EXPECT_DOUBLE_EQ(K[0], 64 * 585.0 / 640.0);
    EXPECT_DOUBLE_EQ(K[2], 32.0);
    EXPECT_DOUBLE_EQ(K[5], 24.0);
}

TEST(SampleCommand, WritesASequence)
{
    vdbpaint::test::TempDir tmp;
    const fs::path out = tmp.path / "seq";
    ASSERT_EQ(vdbpaint::test::run(vdbpaint::test::cliPath() + " sample -o " + out.string() +
                                  " --frames 3 --size 160x120 --seed 3 > " + (tmp.path / "log.txt").string() + " 2>&1"),
              0)
        << readText(tmp.path / "log.txt");
    for (const char* suffix : {"color.png", "depth.png", "pose.txt", "label.png", "instance.png"})
        for (int i = 0; i < 3; ++i) {
            char name[64];
            std::snprintf(name, sizeof name, "frame-%06d.%s", i, suffix);
            EXPECT_TRUE(fs::exists(out / name)) << name;
        }
    EXPECT_FALSE(fs::exists(out / "frame-000003.depth.png"));
    EXPECT_TRUE(fs::exists(out / "camera-intrinsics.txt"));
    EXPECT_EQ(vdbpaint::ClassTable::read(out / "classes.txt").toText(), SyntheticScene::builtin().classes().toText());
    const cv::Mat depth = cv::imread((out / "frame-000000.depth.png").string(), cv::IMREAD_ANYDEPTH);
    EXPECT_EQ(depth.size(), cv::Size(160, 120));
    EXPECT_GT(cv::countNonZero(depth), 160 * 120 / 2);
    EXPECT_NE(readText(tmp.path / "log.txt").find("3 frames"), std::string::npos);
}

TEST(SampleCommand, BadSceneFileFailsNamingIt)
{
    vdbpaint::test::TempDir tmp;
    const fs::path scene = tmp.path / "broken-room.json";
    std::ofstream(scene) << "{\"classes\": [}";
    const fs::path log = tmp.path / "log.txt";
    const int rc = vdbpaint::test::run(vdbpaint::test::cliPath() + " sample -o " + (tmp.path / "seq").string() +
                                       " --scene " + scene.string() + " > " + log.string() + " 2>&1");
    EXPECT_EQ(rc, 1);
    EXPECT_NE(readText(log).find("broken-room.json"), std::string::npos) << readText(log);
    EXPECT_FALSE(fs::exists(tmp.path / "seq" / "frame-000000.depth.png"));

    EXPECT_NE(vdbpaint::test::run(vdbpaint::test::cliPath() + " sample -o " + (tmp.path / "seq").string() +
                                  " --size 160by120 > " + log.string() + " 2>&1"),
              0);
    EXPECT_NE(readText(log).find("--size"), std::string::npos) << readText(log);
}
