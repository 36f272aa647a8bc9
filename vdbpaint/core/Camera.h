#pragma once
/// @file Camera.h
/// @brief Pinhole intrinsics and camera poses.
///
/// Conventions: image x to the right, y down, camera looks along +z (OpenCV / 7-Scenes / TUM).
/// Poses are camera-to-world rigid transforms in metres.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>

namespace vdbpaint {

/// Pinhole camera intrinsics in pixels, plus the image size.
struct Intrinsics {
    double fx = 0.0, fy = 0.0; ///< focal lengths, pixels
    double cx = 0.0, cy = 0.0; ///< principal point, pixels (centre of the top-left pixel = 0,0)
    int width = 0, height = 0; ///< image size, pixels

    bool valid() const { return fx > 0 && fy > 0 && width > 0 && height > 0; }
};

/// Camera-to-world transform, metres.
using Pose = Eigen::Isometry3d;

/// Parses "fx,fy,cx,cy" (pixels). The image size is left at 0 (taken from the images).
/// @throw InputError naming @a what when the text is not four positive numbers.
Intrinsics parseIntrinsics(const std::string& text, const std::string& what = "--intrinsics");

/// Named intrinsics presets: "primesense" (525,525,319.5,239.5, 640x480), "kinect" (7-Scenes,
/// 585,585,320,240, 640x480). @throw InputError for an unknown name, listing the known ones.
Intrinsics cameraPreset(const std::string& name);

/// Reads a 4x4 row-major matrix (whitespace separated, 16 numbers) from a text file.
/// @throw InputError naming the file when it cannot be read, holds too few numbers, is not
/// finite or is not a rigid transform (rotation not orthonormal within 1e-3).
Pose readPoseFile(const std::filesystem::path& file);

/// Camera-to-world pose at @a eye looking at @a target, with the image's y axis pointing along
/// -@a up as far as possible (x right, y down, z forward). Falls back to world y when the view is
/// parallel to @a up.
Pose lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

/// Checks that a matrix is finite and rigid; @throw InputError with @a what in the message if not.
Pose toRigidPose(const Eigen::Matrix4d& m, const std::string& what);

} // namespace vdbpaint
