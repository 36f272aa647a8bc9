/// @file WriteSeeds.cpp
/// @brief `vdbpaint-fuzz-seeds DIR`: writes the binary seed inputs into DIR/<target>/ with the
/// library's own writers, so the seeds follow the formats as they change and the repository
/// holds no binary files: scenes (blosc, zip), a forest payload, binary PLYs and
/// depth, label and colour images.

#include "vdbpaint/core/Error.h"
#include "vdbpaint/io/DepthImage.h"
#include "vdbpaint/io/PlyFile.h"
#include "vdbpaint/learn/ForestFile.h"
#include "vdbpaint/scene/ClassDistribution.h"
#include "vdbpaint/scene/Scene.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

using namespace vdbpaint;
namespace fs = std::filesystem;

namespace {

std::string readAll(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A scene of a few voxels with every grid a vdbpaint scene may hold, in two compressions.
void writeScenes(const fs::path& dir)
{
    Scene scene(0.05, 0.2);
    std::istringstream classes("1 wall\n2 floor 10 20 30\n");
    scene.classes = ClassTable::parse(classes, "seed classes");
    scene.label = scene.createLabelGrid("label");
    scene.userLabel = scene.createLabelGrid("user_label");
    scene.labelQ = openvdb::Int64Grid::create(0);
    scene.labelQ->setName("label_q");
    scene.labelQ->setTransform(scene.transform());
    for (int i = 0; i < 3; ++i) {
        const openvdb::Coord c(i, 0, i - 1);
        scene.sdf->tree().setValue(c, 0.05f * float(i - 1));
        scene.weight->tree().setValue(c, 2.0f);
        scene.color->tree().setValue(c, openvdb::Vec3f(0.2f, 0.4f, 0.6f));
        scene.label->tree().setValue(c, 1 + i % 2);
        scene.labelQ->tree().setValue(c, ClassDistribution::certain(1 + i % 2));
    }
    scene.userLabel->tree().setValue(openvdb::Coord(0, 0, -1), 1);
    scene.save(dir / "scene-blosc.vdb");
    openvdb::MetaMap::Ptr meta;
    const openvdb::GridPtrVecPtr grids = readVdb(dir / "scene-blosc.vdb", &meta);
    // No uncompressed seed: its 2.6 MB would set libFuzzer's input size limit, and every input
    // would cost that much to write and read.
    for (const char* compression : {"zip"})
        writeVdbAtomically(dir / (std::string("scene-") + compression + ".vdb"), *grids, *meta, compression);
}

/// A small trained forest, without the checksum FuzzForestFile appends itself.
void writeForest(const fs::path& dir)
{
    ForestParams params;
    params.trees = 2;
    params.maxDepth = 3;
    params.reservoirSize = 8;
    params.candidateSplits = 8;
    params.minSamplesToSplit = 4;
    StreamingForest forest(FeatureSchema{4, 2, 1}, params);
    SampleBatch batch;
    batch.dimension = 4;
    for (int i = 0; i < 48; ++i) {
        const float x[4] = {float(i % 3), float(i % 5) * 0.5f, i % 7 ? 1.0f : std::numeric_limits<float>::quiet_NaN(),
                            float(i) / 48.0f};
        batch.push(x, uint8_t(i % 3));
    }
    forest.update(batch);
    const fs::path file = dir / "forest.tmp";
    saveForest(forest, file);
    const std::string bytes = readAll(file);
    fs::remove(file);
    std::ofstream(dir / "forest.payload", std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() - 8));
}

/// A coloured, labelled square mesh as writePly writes it (binary little-endian), and the same
/// vertices as a big-endian point cloud with double coordinates.
void writePlys(const fs::path& dir)
{
    TriangleMesh mesh;
    mesh.points = {{0, 0, 0}, {0.1f, 0, 0}, {0.1f, 0.1f, 0}, {0, 0.1f, 0.05f}};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    mesh.colors = {{{255, 0, 0}}, {{0, 255, 0}}, {{0, 0, 255}}, {{9, 9, 9}}};
    mesh.labels = {1, 1, 2, 0};
    writePly(dir / "mesh-le.ply", mesh, "seed");

    std::string big = "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
                      "property double z\nproperty int label\nend_header\n";
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
            const double v = mesh.points[i][k];
            char b[8];
            std::memcpy(b, &v, 8);
            std::reverse(b, b + 8);
            big.append(b, 8);
        }
        const int32_t label = mesh.labels[i];
        char b[4];
        std::memcpy(b, &label, 4);
        std::reverse(b, b + 4);
        big.append(b, 4);
    }
    std::ofstream(dir / "points-be.ply", std::ios::binary) << big;
}

void writeImages(const fs::path& depthDir, const fs::path& colorDir)
{
    cv::Mat depth16(3, 4, CV_16UC1, cv::Scalar(1500));
    depth16.at<uint16_t>(0, 0) = 0;
    depth16.at<uint16_t>(1, 2) = 65535;
    cv::imwrite((depthDir / "depth.png").string(), depth16);
    cv::imwrite((depthDir / "label8.png").string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(3)));
    cv::Mat metres(3, 4, CV_32FC1, cv::Scalar(1.25f));
    metres.at<float>(2, 3) = std::numeric_limits<float>::infinity();
    writeDepthExr(depthDir / "depth.exr", metres);

    cv::Mat color(6, 8, CV_8UC3);
    cv::randu(color, 0, 255);
    for (const char* name : {"color.png", "color.jpg", "color.ppm", "color.bmp"})
        cv::imwrite((colorDir / name).string(), color);
    cv::imwrite((colorDir / "grey16.png").string(), depth16);
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 2) {
        std::cerr << "usage: vdbpaint-fuzz-seeds DIR\n";
        return 2;
    }
    const fs::path root = argv[1];
    try {
        for (const char* target : {"FuzzSceneLoad", "FuzzForestFile", "FuzzPlyFile", "FuzzDepthImage", "FuzzColorImage"})
            fs::create_directories(root / target);
        writeScenes(root / "FuzzSceneLoad");
        writeForest(root / "FuzzForestFile");
        writePlys(root / "FuzzPlyFile");
        writeImages(root / "FuzzDepthImage", root / "FuzzColorImage");
    } catch (const std::exception& e) {
        std::cerr << "vdbpaint-fuzz-seeds: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
