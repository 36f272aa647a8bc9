#include "vdbpaint/core/PoseFile.h"

#include <fmt/format.h>

namespace vdbpaint {

std::string poseFileText(const Pose& cameraToWorld)
{
    const Eigen::Matrix4d m = cameraToWorld.matrix();
    std::string text;
    for (int r = 0; r < 4; ++r)
        text += fmt::format("{:.9e} {:.9e} {:.9e} {:.9e}\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
    return text;
}

} // namespace vdbpaint
