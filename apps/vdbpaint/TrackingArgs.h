#pragma once
// Camera tracking options, shared by fuse and vdbpaint-viewer --sequence: --track (automatic for
// a sequence without poses), --track-width, --track-iterations, --tracker, --track-photometric, --strict and
// --poses-out (the fused frames' poses, tracked or the sequence's own).
#include "vdbpaint/io/SequenceReader.h"
#include "vdbpaint/track/FrameTracker.h"
#include "vdbpaint/track/Trajectory.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <string>
#include <vector>

namespace vdbpaint::cli {

struct TrackingArgs {
    bool track = false;
    bool strict = false;
    int width = TrackingParams{}.maxTrackedWidth;
    std::vector<int> iterations = TrackingParams{}.iterations;
    std::string tracker = "vdbpaint";
    double photometricWeight = TrackingParams{}.photometricWeight;
    std::string photometricReference = "frame";
    std::string posesOut;

    /// @a strictEffect: what follows the first frame --strict stops at; @a posesOutWhen: when the
    /// command writes --poses-out.
    void add(CLI::App& cmd, const std::string& strictEffect, const std::string& posesOutWhen)
    {
        cmd.add_flag("--strict", strict,
                     "Stop at the first damaged frame, frame without valid depth (--track) or lost frame (" + strictEffect + ")");
        cmd.add_flag("--track", track,
                     "Track the camera against the model being fused (frame-to-model ICP) instead of using the "
                     "sequence's poses; automatic for a sequence without poses. The first frame starts the model at "
                     "its pose (the identity without poses); lost frames are skipped and counted");
        cmd.add_option("--track-width", width,
                       "Track frames wider than this at half resolution, halved until they are not (0: full "
                       "resolution, slower)")
            ->check(CLI::Range(0, 100000))
            ->capture_default_str();
        cmd.add_option("--track-iterations", iterations, "ICP steps per pyramid level, finest first (1 to 4 levels), e.g. 4,5,10")
            ->delimiter(',')
            ->capture_default_str();
        cmd.add_option("--tracker", tracker,
                       "Alignment: vdbpaint (our point-to-plane ICP), opencv (OpenCV contrib's "
                       "cv::rgbd::ICPOdometry on the same depth images) or opencv-rgbd (its RgbdICPOdometry: ICP "
                       "plus intensity against the last tracked frame), the last two for comparison")
            ->check(CLI::IsMember({"vdbpaint", "opencv", "opencv-rgbd"}))
            ->capture_default_str();
        cmd.add_option("--track-photometric", photometricWeight,
                       "Weight of our ICP's photometric term: squared intensity differences (0 to 1) to the last "
                       "tracked frame against squared point-to-plane distances (metres); 0: depth only")
            ->check(CLI::NonNegativeNumber)
            ->capture_default_str();
        cmd.add_option("--track-photometric-reference", photometricReference,
                       "What the photometric term compares a frame's intensity with: frame (the last tracked frame) "
                       "or model (the fused colour of the model view)")
            ->check(CLI::IsMember({"frame", "model"}))
            ->capture_default_str();
        cmd.add_option("--poses-out", posesOut,
                       "Write the camera-to-world pose of each fused frame (tracked, or the sequence's own)" + posesOutWhen +
                           " in TUM format: 't tx ty tz qx qy qz qw', t the timestamp (TUM) or the frame index; or, "
                           "given a folder (DIR/), one 7-Scenes frame-NNNNNN.pose.txt per frame (NNNNNN the frame index)");
    }

    /// The tracker's parameters; @a minDepth and @a maxDepth are fusion's depth range, metres.
    TrackingParams params(double minDepth, double maxDepth) const
    {
        TrackingParams p;
        p.minDepth = minDepth;
        p.maxDepth = maxDepth;
        p.maxTrackedWidth = width;
        p.iterations = iterations;
        p.method = tracker == "opencv"        ? TrackingMethod::OpenCv
                   : tracker == "opencv-rgbd" ? TrackingMethod::OpenCvRgbd
                                              : TrackingMethod::PointToPlane;
        p.photometricWeight = photometricWeight;
        p.photometricReference = photometricReference == "model" ? PhotometricReference::Model : PhotometricReference::LastFrame;
        return p;
    }
};

/// Whether to track the camera in @a sequence (read from @a dir): with --track (@a track), or,
/// saying so in a line, when the sequence has no poses.
inline bool tracksCamera(bool track, const SequenceReader& sequence, const std::string& dir)
{
    if (track) return true;
    if (sequence.hasPoses()) return false;
    spdlog::info("{}: the sequence has no camera poses: tracking the camera (--track)", dir);
    return true;
}

/// --poses-out DIR/ (or an existing folder): the 7-Scenes per-frame layout instead of a TUM file.
inline bool posesOutIsFolder(const std::string& posesOut)
{
    return !posesOut.empty() && (posesOut.back() == '/' || std::filesystem::is_directory(posesOut));
}

/// Writes @a trajectory to @a posesOut (--poses-out), if given. @throw InputError naming the file that failed.
inline void writePoses(const std::string& posesOut, const Trajectory& trajectory)
{
    if (posesOutIsFolder(posesOut)) {
        writeSevenScenesPoses(posesOut, trajectory);
        spdlog::info("{}: {} camera-to-world poses (7-Scenes frame-NNNNNN.pose.txt)", posesOut, trajectory.size());
    } else if (!posesOut.empty()) {
        writeTumTrajectory(posesOut, trajectory);
        spdlog::info("{}: {} camera-to-world poses (TUM format)", posesOut, trajectory.size());
    }
}

} // namespace vdbpaint::cli
