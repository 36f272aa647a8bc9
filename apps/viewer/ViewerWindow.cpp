// The viewer's window, camera and drawing: the ray-cast surface as the background image, and the
// brush ring, lasso, sensor frustum, inset, legend and status lines drawn over it.
#include "viewer/BrushStyle.h"
#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Palette.h"
#include "vdbpaint/render/ImageOutput.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkImageMapper.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace vdbpaint::viewer {

namespace {

/// The full resolution (and mean-field) return once the camera has been still this long.
constexpr double kSettleMs = 150.0;
constexpr double kMessageSeconds = 6.0;
/// The sensor frustum: tracked (or the sequence's pose), and lost (at the last good pose).
constexpr double kFrustumColour[3] = {1.0, 0.85, 0.1};
constexpr double kLostFrustumColour[3] = {1.0, 0.1, 0.1};

const char* displayName(DisplayMode m)
{
    switch (m) {
    case DisplayMode::Colour: return "colour";
    case DisplayMode::Labels: return "labels";
    case DisplayMode::Blend: return "labels over colour";
    case DisplayMode::Segments: return "segments";
    case DisplayMode::Provenance: return "provenance";
    }
    return "?";
}

/// An RGB image as a VTK image (which starts at the bottom row).
void copyToVtkImage(const cv::Mat& rgb, vtkImageData* image)
{
    int dims[3];
    image->GetDimensions(dims);
    auto* out = static_cast<uint8_t*>(image->GetScalarPointer());
    const int w = std::min(dims[0], rgb.cols), h = std::min(dims[1], rgb.rows);
    for (int v = 0; v < h; ++v) std::memcpy(out + size_t(dims[1] - 1 - v) * dims[0] * 3, rgb.ptr<uint8_t>(v), size_t(w) * 3);
    image->Modified();
}

vtkSmartPointer<vtkActor2D> imageActor(vtkImageData* image)
{
    vtkNew<vtkImageMapper> mapper;
    mapper->SetInputData(image);
    mapper->SetColorWindow(255);
    mapper->SetColorLevel(127.5);
    auto actor = vtkSmartPointer<vtkActor2D>::New();
    actor->SetMapper(mapper);
    return actor;
}

vtkSmartPointer<vtkTextActor> textActor()
{
    auto actor = vtkSmartPointer<vtkTextActor>::New();
    actor->GetTextProperty()->SetFontSize(15);
    actor->GetTextProperty()->SetFontFamilyToCourier();
    return actor;
}

/// Sets the text of @a actor only when it changed: VTK re-rasterises text on every change.
void setText(vtkTextActor* actor, const std::string& text)
{
    if (const char* now = actor->GetInput(); !now || text != now) actor->SetInput(text.c_str());
}

/// Appends to @a points and @a lines a closed ring of @a radius around @a centre, in the plane of
/// normal @a n (unit), lifted @a lift along it so that it shows over the surface.
void appendRing(vtkPoints* points, vtkCellArray* lines, const Eigen::Vector3d& centre, const Eigen::Vector3d& n, double radius, double lift)
{
    constexpr int kSegments = 64;
    const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
    const vtkIdType first = points->GetNumberOfPoints();
    for (int i = 0; i < kSegments; ++i) {
        const double t = 2.0 * M_PI * i / kSegments;
        const Eigen::Vector3d p = centre + radius * (std::cos(t) * a + std::sin(t) * b) + lift * n;
        points->InsertNextPoint(p.data());
    }
    lines->InsertNextCell(kSegments + 1);
    for (int i = 0; i <= kSegments; ++i) lines->InsertCellPoint(first + i % kSegments);
}

} // namespace

// --- the window ---------------------------------------------------------------------------------

void Viewer::buildWindow()
{
    mWindow = vtkSmartPointer<vtkRenderWindow>::New();
    mWindow->SetSize(mOptions.width, mOptions.height);
    mWindow->SetMultiSamples(0); // llvmpipe: multisampling costs more than it shows on a ray-cast image
    mWindow->SetWindowName("vdbpaint-viewer");
    mWindow->SetNumberOfLayers(2);
    if (mOptions.offscreen) mWindow->SetOffScreenRendering(1);

    mBackground = vtkSmartPointer<vtkRenderer>::New();
    mBackground->SetLayer(0);
    mBackground->InteractiveOff();
    mBackground->SetBackground(40 / 255.0, 40 / 255.0, 48 / 255.0);
    mOverlay = vtkSmartPointer<vtkRenderer>::New();
    mOverlay->SetLayer(1);
    mWindow->AddRenderer(mBackground);
    mWindow->AddRenderer(mOverlay);
    buildImageLayers();
    buildLineActors();
    if (mReplay) buildTimeline();
    buildText();
    connectInteractor();
}

void Viewer::buildImageLayers()
{
    mImage = vtkSmartPointer<vtkImageData>::New();
    mImage->SetDimensions(mOptions.width, mOptions.height, 1);
    mImage->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    mImageActor = imageActor(mImage);
    mBackground->AddActor2D(mImageActor);
    mInsetImage = vtkSmartPointer<vtkImageData>::New();
    mInsetActor = imageActor(mInsetImage);
    mInsetActor->VisibilityOff();
    mOverlay->AddActor2D(mInsetActor);
}

void Viewer::buildLineActors()
{
    const auto lineActor = [&](vtkSmartPointer<vtkPolyData>& data, vtkSmartPointer<vtkActor>& actor, double r, double g, double b) {
        data = vtkSmartPointer<vtkPolyData>::New();
        vtkNew<vtkPolyDataMapper> mapper;
        mapper->SetInputData(data);
        actor = vtkSmartPointer<vtkActor>::New();
        actor->SetMapper(mapper);
        actor->GetProperty()->SetColor(r, g, b);
        actor->GetProperty()->SetLineWidth(2.0);
        actor->GetProperty()->LightingOff();
        actor->VisibilityOff();
        mOverlay->AddActor(actor);
    };
    lineActor(mRing, mRingActor, 1, 1, 1);
    lineActor(mFrustum, mFrustumActor, kFrustumColour[0], kFrustumColour[1], kFrustumColour[2]);
    lineActor(mSpots, mSpotsActor, 1.0, 0.85, 0.1);
    lineActor(mCurrentSpot, mCurrentSpotActor, 1.0, 0.2, 1.0);

    // The lasso being drawn, in display pixels.
    mLasso = vtkSmartPointer<vtkPolyData>::New();
    vtkNew<vtkPolyDataMapper2D> lassoMapper;
    lassoMapper->SetInputData(mLasso);
    mLassoActor = vtkSmartPointer<vtkActor2D>::New();
    mLassoActor->SetMapper(lassoMapper);
    mLassoActor->GetProperty()->SetColor(1.0, 0.85, 0.1);
    mLassoActor->GetProperty()->SetLineWidth(2.0);
    mLassoActor->VisibilityOff();
    mOverlay->AddActor2D(mLassoActor);
}

void Viewer::buildText()
{
    mStatus = textActor();
    mStatus->GetTextProperty()->ShadowOn();
    mStatus->GetTextProperty()->SetVerticalJustificationToTop();
    mOverlay->AddActor2D(mStatus);
    mHelp = textActor();
    mHelp->SetInput(helpText(keyMap()).c_str());
    mHelp->GetTextProperty()->SetBackgroundColor(0, 0, 0);
    mHelp->GetTextProperty()->SetBackgroundOpacity(0.75);
    mHelp->GetTextProperty()->SetVerticalJustificationToCentered();
    mHelp->VisibilityOff();
    mOverlay->AddActor2D(mHelp);
}

void Viewer::connectInteractor()
{
    mInteractor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
    mInteractor->SetRenderWindow(mWindow);
    vtkNew<BrushStyle> style;
    style->viewer = this;
    mInteractor->SetInteractorStyle(style);
    vtkNew<vtkCallbackCommand> before;
    before->SetClientData(this);
    before->SetCallback([](vtkObject*, unsigned long, void* self, void*) { static_cast<Viewer*>(self)->beforeRender(); });
    mWindow->AddObserver(vtkCommand::StartEvent, before);
    vtkNew<vtkCallbackCommand> quit;
    quit->SetClientData(this);
    quit->SetCallback([](vtkObject*, unsigned long, void* self, void*) { static_cast<Viewer*>(self)->requestQuit(); });
    mInteractor->AddObserver(vtkCommand::ExitEvent, quit);
    vtkNew<vtkCallbackCommand> timer;
    timer->SetClientData(this);
    timer->SetCallback([](vtkObject*, unsigned long, void* self, void*) { static_cast<Viewer*>(self)->frame(); });
    mInteractor->AddObserver(vtkCommand::TimerEvent, timer);
}

// --- the camera ---------------------------------------------------------------------------------

Intrinsics Viewer::viewIntrinsics() const
{
    const int* size = mWindow->GetSize();
    Intrinsics k;
    k.width = std::max(1, size[0]);
    k.height = std::max(1, size[1]);
    const double angle = mOverlay->GetActiveCamera()->GetViewAngle() * M_PI / 180.0;
    k.fy = k.fx = 0.5 * k.height / std::tan(0.5 * angle);
    k.cx = 0.5 * k.width - 0.5;
    k.cy = 0.5 * k.height - 0.5;
    return k;
}

Pose Viewer::viewPose() const
{
    vtkCamera* cam = mOverlay->GetActiveCamera();
    Eigen::Vector3d p, f, up;
    cam->GetPosition(p.data());
    cam->GetFocalPoint(f.data());
    cam->GetViewUp(up.data());
    const Eigen::Vector3d z = (f - p).normalized();
    const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized();
    Pose pose = Pose::Identity();
    pose.linear().col(0) = y.cross(z);
    pose.linear().col(1) = y;
    pose.linear().col(2) = z;
    pose.translation() = p;
    return pose;
}

void Viewer::setCameraPose(const Pose& cameraToWorld, double verticalFovDegrees)
{
    vtkCamera* cam = mOverlay->GetActiveCamera();
    const Eigen::Vector3d p = cameraToWorld.translation(), z = cameraToWorld.linear().col(2), y = cameraToWorld.linear().col(1);
    const double distance = std::max(0.5, cam->GetDistance());
    cam->SetPosition(p.data());
    const Eigen::Vector3d f = p + distance * z;
    cam->SetFocalPoint(f.data());
    const Eigen::Vector3d up = -y;
    cam->SetViewUp(up.data());
    cam->SetViewAngle(verticalFovDegrees);
    mViewStale = true;
}

bool Viewer::cameraSettled() const { return millisecondsSince(mLastCameraChange) > kSettleMs; }

void Viewer::updateBounds()
{
    const Scene& scene = mSession->scene();
    const openvdb::CoordBBox box = scene.sdf->evalActiveVoxelBoundingBox();
    if (box.empty()) return;
    const openvdb::Vec3d lo = scene.transform()->indexToWorld(box.min()), hi = scene.transform()->indexToWorld(box.max());
    mBoundsMin = Eigen::Vector3d(lo.x(), lo.y(), lo.z());
    mBoundsMax = Eigen::Vector3d(hi.x(), hi.y(), hi.z());
}

void Viewer::resetCamera()
{
    const Scene& scene = mSession->scene();
    const RgbdFrame* input = mSequence ? mSequence->lastInput() : nullptr;
    if (input && mFollow) {
        setCameraPose(input->cameraToWorld, 2.0 * std::atan(0.5 * input->intrinsics.height / input->intrinsics.fy) * 180.0 / M_PI);
        return;
    }
    if (scene.sdf->empty()) return;
    const Eigen::Vector3d centre = 0.5 * (mBoundsMin + mBoundsMax);
    const double radius = 0.5 * (mBoundsMax - mBoundsMin).norm();
    // Up: z for scans (ScanNet, most meshes), -y for camera-centred sequences (7-Scenes, TUM).
    const Eigen::Vector3d up = mSequence ? Eigen::Vector3d(0, -1, 0) : Eigen::Vector3d(0, 0, 1);
    Eigen::Vector3d side = up.unitOrthogonal();
    if (!mSequence) side = Eigen::Vector3d(0, -1, 0);
    // From above and in front, 55 degrees down, far enough for the bounding sphere to fit.
    const double elevation = 55.0 * M_PI / 180.0, fov = mOptions.verticalFovDegrees * M_PI / 180.0;
    const double distance = radius / std::sin(0.5 * fov) * 0.8;
    const Eigen::Vector3d eye = centre + distance * (std::cos(elevation) * side + std::sin(elevation) * up);
    vtkCamera* cam = mOverlay->GetActiveCamera();
    cam->SetPosition(eye.data());
    cam->SetFocalPoint(centre.data());
    cam->SetViewUp(up.data());
    cam->SetViewAngle(mOptions.verticalFovDegrees);
    mViewStale = true;
}

void Viewer::lookAtSurface(const Eigen::Vector3d& spot)
{
    vtkCamera* cam = mOverlay->GetActiveCamera();
    const Eigen::Vector3d n = surfaceNormal(spot);
    // Close enough to paint there, far enough to see around it.
    const double distance = std::clamp(cam->GetDistance(), 0.4, 1.5);
    const Eigen::Vector3d eye = spot + distance * n;
    // Up as resetCamera's; a surface facing it (a floor) keeps the camera's current up.
    Eigen::Vector3d up = mSequence ? Eigen::Vector3d(0, -1, 0) : Eigen::Vector3d(0, 0, 1);
    if (std::abs(up.dot(n)) > 0.9) cam->GetViewUp(up.data());
    if (std::abs(up.normalized().dot(n)) > 0.9) up = n.unitOrthogonal();
    cam->SetPosition(eye.data());
    cam->SetFocalPoint(spot.data());
    cam->SetViewUp(up.data());
    cam->OrthogonalizeViewUp();
    mViewStale = true;
}

Eigen::Vector2d Viewer::imagePixel(int x, int y) const
{
    return Eigen::Vector2d(x, mWindow->GetSize()[1] - 1 - y);
}

std::pair<int, int> Viewer::displayPixel(const Eigen::Vector2d& p) const
{
    return {int(std::lround(p.x())), mWindow->GetSize()[1] - 1 - int(std::lround(p.y()))};
}

// --- the surface --------------------------------------------------------------------------------

DepthRange Viewer::depthRange(const Pose& pose) const
{
    // Up to the farthest corner of the scene: beyond it there is nothing to see.
    DepthRange range{0.02, 0.1};
    for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d p((corner & 4) ? mBoundsMax.x() : mBoundsMin.x(), (corner & 2) ? mBoundsMax.y() : mBoundsMin.y(),
                                (corner & 1) ? mBoundsMax.z() : mBoundsMin.z());
        range.max = std::max(range.max, (pose.inverse() * p).z() + 0.1);
    }
    return range;
}

std::unique_ptr<SurfaceView> Viewer::splattedView(const Intrinsics& k, const Pose& pose)
{
    const Scene& scene = mSession->scene();
    if (mSequence) mSurface.extract(scene, k, pose, depthRange(pose));
    else if (!mSurfaceExtracted) {
        mSurface.extractAll(scene);
        mSurfaceExtracted = true;
    }
    mSplat.render(mSurface.points(), k, pose, scene.voxelSize());
    return std::make_unique<SurfaceView>(scene, k, pose, mSplat.renderedView(mSurface.points()));
}

void Viewer::refreshView()
{
    const auto start = Clock::now();
    mView = splattedView(viewIntrinsics(), viewPose());
    mStats.fullViewMs.push_back(millisecondsSince(start));
    mViewStale = false;
    mImageStale = true;
}

void Viewer::beforeRender()
{
    const int* size = mWindow->GetSize();
    int dims[3];
    mImage->GetDimensions(dims);
    if (dims[0] != size[0] || dims[1] != size[1]) {
        mImage->SetDimensions(size[0], size[1], 1);
        mImage->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
        mViewStale = true;
    }
    const Intrinsics k = viewIntrinsics();
    const Pose pose = viewPose();
    // VTK recomputes the camera in floating point between renders: compare with a tolerance.
    const bool moved = !mView || !mView->cameraToWorld().isApprox(pose, 1e-7) || std::abs(mView->camera().fy - k.fy) > 1e-6 * k.fy ||
                       mView->camera().width != k.width || mView->camera().height != k.height;
    if (moved || mViewStale) {
        if (moved) mLastCameraChange = Clock::now();
        refreshView();
    }
    if (mImageStale) updateImage();
    if (mReplay) updateTimeline();
    mOverlay->GetActiveCamera()->SetClippingRange(0.02, 200.0);
    mStatus->SetPosition(10, size[1] - 10);
    mHelp->SetPosition(size[0] / 2 - 260, size[1] / 2);
    for (size_t i = 0; i < mLegend.size(); ++i) mLegend[i]->SetPosition(size[0] - 220, size[1] - 30 - 20 * int(i));
}

void Viewer::updateImage()
{
    copyToVtkImage(mView->compose(mSession->scene(), mDisplay, mHidden), mImage);
    mImageStale = false;
}

// --- the overlay --------------------------------------------------------------------------------

Eigen::Vector3d Viewer::surfaceNormal(const Eigen::Vector3d& at) const
{
    const Scene& scene = mSession->scene();
    const openvdb::Coord c = openvdb::Coord::round(scene.transform()->worldToIndex(openvdb::Vec3d(at.x(), at.y(), at.z())));
    const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
    const auto s = [&](int dx, int dy, int dz) { return acc.getValue(c.offsetBy(dx, dy, dz)); };
    const Eigen::Vector3d n(s(1, 0, 0) - s(-1, 0, 0), s(0, 1, 0) - s(0, -1, 0), s(0, 0, 1) - s(0, 0, -1));
    return n.squaredNorm() < 1e-12 ? Eigen::Vector3d(-viewPose().linear().col(2)) : n.normalized();
}

void Viewer::updateBrushRing(const std::optional<Eigen::Vector3d>& at)
{
    if (!at) {
        mRingActor->VisibilityOff();
        return;
    }
    const Scene& scene = mSession->scene();
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> lines;
    appendRing(points, lines, *at, surfaceNormal(*at), mBrushRadius, 0.5 * scene.voxelSize());
    mRing->SetPoints(points);
    mRing->SetLines(lines);
    mRing->Modified();
    const ClassInfo* info = scene.classes.find(mClass);
    const std::array<uint8_t, 3> col = info ? info->color : defaultClassColor(mClass);
    if (mDrag.erase) mRingActor->GetProperty()->SetColor(1, 1, 1);
    else mRingActor->GetProperty()->SetColor(col[0] / 255.0, col[1] / 255.0, col[2] / 255.0);
    mRingActor->VisibilityOn();
}

void Viewer::updateSuggestionMarkers(std::optional<size_t> current)
{
    if (!mSpotsActor) return; // no window yet (a sequence's first frame)
    if (mSpotsActor->GetVisibility() || mCurrentSpotActor->GetVisibility()) mTextDirty = true; // a redraw without them
    mSpotsActor->VisibilityOff();
    mCurrentSpotActor->VisibilityOff();
    if (!current || !mSuggestions || mSuggestions->empty()) return;
    const double lift = 0.5 * mSession->scene().voxelSize();
    vtkNew<vtkPoints> points, currentPoints;
    vtkNew<vtkCellArray> lines, currentLines;
    for (size_t i = 0; i < mSuggestions->size(); ++i) {
        const openvdb::Vec3d& p = (*mSuggestions)[i].position;
        const Eigen::Vector3d at(p.x(), p.y(), p.z()), n = surfaceNormal(at);
        // The current spot: a ring of the brush's size inside a wider one; the others: a small ring.
        if (i == *current) {
            appendRing(currentPoints, currentLines, at, n, mBrushRadius, lift);
            appendRing(currentPoints, currentLines, at, n, 2.0 * mBrushRadius, lift);
        }
        else appendRing(points, lines, at, n, 0.5 * mBrushRadius, lift);
    }
    mSpots->SetPoints(points);
    mSpots->SetLines(lines);
    mSpots->Modified();
    mCurrentSpot->SetPoints(currentPoints);
    mCurrentSpot->SetLines(currentLines);
    mCurrentSpot->Modified();
    mSpotsActor->SetVisibility(points->GetNumberOfPoints() > 0);
    mCurrentSpotActor->SetVisibility(currentPoints->GetNumberOfPoints() > 0);
}

void Viewer::updateLasso()
{
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> line;
    line->InsertNextCell(vtkIdType(mDrag.polygon.size()) + 1);
    for (size_t i = 0; i <= mDrag.polygon.size(); ++i) {
        const auto [x, y] = displayPixel(mDrag.polygon[i % mDrag.polygon.size()]);
        line->InsertCellPoint(points->InsertNextPoint(x, y, 0));
    }
    mLasso->SetPoints(points);
    mLasso->SetLines(line);
    mLasso->Modified();
    mLassoActor->VisibilityOn();
}

void Viewer::updateFrustum()
{
    const RgbdFrame* input = mSequence ? mSequence->lastInput() : nullptr;
    if (!input || mFollow) {
        mFrustumActor->VisibilityOff();
        return;
    }
    const Intrinsics& k = input->intrinsics;
    const Pose& pose = input->cameraToWorld;
    const double d = 0.4;
    vtkNew<vtkPoints> points;
    const Eigen::Vector3d c = pose.translation();
    points->InsertNextPoint(c.data());
    for (const auto& [u, v] : {std::pair{0.0, 0.0}, {double(k.width), 0.0}, {double(k.width), double(k.height)}, {0.0, double(k.height)}}) {
        const Eigen::Vector3d p = pose * Eigen::Vector3d((u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d);
        points->InsertNextPoint(p.data());
    }
    vtkNew<vtkCellArray> lines;
    for (int i = 1; i <= 4; ++i) {
        const vtkIdType edge[2] = {0, i};
        lines->InsertNextCell(2, edge);
        const vtkIdType side[2] = {i, i % 4 + 1};
        lines->InsertNextCell(2, side);
    }
    mFrustum->SetPoints(points);
    mFrustum->SetLines(lines);
    mFrustum->Modified();
    const TrackedFrameFusion* tracking = mSequence->tracking();
    const bool lost = tracking && tracking->lastTracking() && tracking->lastTracking()->state == TrackingState::Lost;
    const double* colour = lost ? kLostFrustumColour : kFrustumColour;
    mFrustumActor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
    mFrustumActor->VisibilityOn();
}

void Viewer::updateInset()
{
    const RgbdFrame* input = mSequence ? mSequence->lastInput() : nullptr;
    if (!input) return;
    cv::Mat source = input->color;
    if (source.empty()) {
        cv::Mat d8;
        input->depth.convertTo(d8, CV_8U, 255.0 / 4.0);
        cv::cvtColor(d8, source, cv::COLOR_GRAY2RGB);
    }
    const int w = 200, h = std::max(1, source.rows * w / std::max(1, source.cols));
    cv::Mat small;
    cv::resize(source, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    mInsetImage->SetDimensions(w, h, 1);
    mInsetImage->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    copyToVtkImage(small, mInsetImage);
    mInsetActor->SetPosition(mWindow->GetSize()[0] - w - 10, 10);
    mInsetActor->VisibilityOn();
}

void Viewer::updateText()
{
    // Text is re-rasterised whenever it changes, which is slow on llvmpipe: the figures are
    // refreshed 4 times a second, anything the user did at once.
    if (!mTextDirty && millisecondsSince(mFpsShown) < 250.0) return;
    mTextDirty = false;
    mFpsShown = Clock::now();
    setText(mStatus, statusText());
    updateLegend();
    mHelp->SetVisibility(mShowHelp);
}

std::string Viewer::statusText() const
{
    std::string status = statusLines();
    if (mTyping) status += fmt::format("\nnew class name: {}_  (Return adds, Esc cancels)", *mTyping);
    else if (mQuitAsked) status += "\nUnsaved strokes: y saves and quits, n quits without saving, Esc keeps working";
    else if (!mMessage.empty() && millisecondsSince(mMessageTime) < 1e3 * kMessageSeconds) status += "\n" + mMessage;
    return status + "\n? for help";
}

std::string Viewer::statusLines() const
{
    const Scene& scene = mSession->scene();
    const ClassInfo* current = scene.classes.find(mClass);
    std::string status = fmt::format("{} | class {} {} | brush {:.1f} cm | {}{}{}", modeName(mSession->mode()), mClass,
                                     current ? current->name : "?", 100.0 * mBrushRadius, displayName(mDisplay),
                                     mLassoTool ? " | lasso tool" : "", mSnapBrush ? " | snap brush" : "");
    const double frameMs = ViewerStats::median(std::vector<double>(mRecentFrameMs.begin(), mRecentFrameMs.end()));
    status += fmt::format("\n{:.0f} fps | mean-field {} steps, {:.1f} ms/step | {} voxels", frameMs > 0 ? 1e3 / frameMs : 0.0,
                          mLastTick.steps, mLastTick.msPerStep, scene.activeVoxelCount());
    if (mDisplay == DisplayMode::Provenance) status += "\nprovenance: " + describeLabelSources(mSourceCounts);
    if (mSession->trainingUpdates() || mSession->mode() != SessionMode::Annotate)
        status += fmt::format("\nforest: {} updates, {} samples | predictions applied: {}", mSession->trainingUpdates(),
                              mSession->trainingSamples(), mSession->predictionsApplied());
    if (mSequence)
        status += fmt::format("\nframe {}/{} {} (space, n, f: follow {})\n{}", mSequence->framesPlayed(), mSequence->frameCount(),
                              mPlaying ? "playing" : "paused", mFollow ? "on" : "off", trackingStatus());
    if (mReplay) return status + "\n" + replayStatus() + "\nctrl+s saves the labels replayed so far";
    return status + (mSession->unsaved() ? "\n* unsaved strokes (ctrl+s saves)" : "\nsaved");
}

std::string Viewer::trackingStatus() const
{
    const TrackedFrameFusion* tracking = mSequence->tracking();
    if (!tracking) return "camera: the sequence's poses";
    std::string status = mSequence->reader().hasPoses() ? "tracking (--track): " : "tracking (no poses): ", reason;
    if (const std::optional<TrackingResult>& last = tracking->lastTracking()) {
        const bool lost = last->state == TrackingState::Lost;
        status += fmt::format("{} | {} inliers, residual {:.2f} mm", lost ? "LOST" : "tracked", last->inliers, 1000.0 * last->residual);
        if (lost) reason = "\nlost: " + last->reason;
    }
    else status += tracking->started() ? "the first frame started the model" : "waiting for a frame with depth";
    const TrackedFusionReport& report = tracking->report();
    return status + fmt::format(" | {} lost, {} without depth", report.lost, report.withoutDepth) + reason;
}

namespace {
struct LegendEntry {
    std::string text;
    std::array<uint8_t, 3> colour;
    bool bold = false;
};
} // namespace

/// The legend: the classes the number keys reach, and the current one; in the provenance view,
/// the four sources in their colours.
void Viewer::updateLegend()
{
    std::vector<LegendEntry> shown;
    if (mDisplay == DisplayMode::Provenance)
        for (const LabelSource s : {LabelSource::Painted, LabelSource::Propagated, LabelSource::Forest, LabelSource::None})
            shown.push_back({fmt::format("  {:<11}{:>9}", labelSourceName(s), mSourceCounts.of(s)), labelSourceColour(s)});
    else {
        size_t keys = 0;
        for (const ClassInfo& c : mSession->scene().classes.classes()) {
            if (c.id == 0 || (keys >= 9 && c.id != mClass)) continue;
            const std::string key = keys < 9 ? std::to_string(++keys) : " ";
            shown.push_back({fmt::format("{}{} {:<14}{}", c.id == mClass ? ">" : " ", key, c.name, mHidden[size_t(c.id)] ? " (hidden)" : ""),
                             c.color, c.id == mClass});
        }
    }
    while (mLegend.size() < shown.size()) {
        auto t = textActor();
        t->GetTextProperty()->SetBackgroundColor(0.1, 0.1, 0.1);
        t->GetTextProperty()->SetBackgroundOpacity(0.6);
        mOverlay->AddActor2D(t);
        mLegend.push_back(t);
    }
    for (size_t i = 0; i < mLegend.size(); ++i) {
        if (i >= shown.size()) {
            mLegend[i]->VisibilityOff();
            continue;
        }
        const LegendEntry& e = shown[i];
        if (const char* now = mLegend[i]->GetInput(); now && e.text == now && mLegend[i]->GetVisibility()) continue;
        setText(mLegend[i], e.text);
        mLegend[i]->GetTextProperty()->SetColor(e.colour[0] / 255.0, e.colour[1] / 255.0, e.colour[2] / 255.0);
        mLegend[i]->GetTextProperty()->SetBold(e.bold);
        mLegend[i]->VisibilityOn();
    }
}

void Viewer::render()
{
    updateText();
    mWindow->Render();
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double, std::milli>(now - mLastFrame).count();
    mLastFrame = now;
    mStats.frameMs.push_back(dt);
    if (mDrag.active && !mDrag.lasso) mStats.paintFrameMs.push_back(dt);
    if (mPlaying) mStats.playFrameMs.push_back(dt);
    mRecentFrameMs.push_back(dt);
    if (mRecentFrameMs.size() > 30) mRecentFrameMs.pop_front();
    if (mStrokeTime && mLastTick.changedLabels > 0) {
        mStats.latencyMs.push_back(std::chrono::duration<double, std::milli>(now - *mStrokeTime).count());
        mStrokeTime.reset();
    }
}

void Viewer::screenshot(const std::filesystem::path& file)
{
    mTextDirty = true; // the status as it is now
    render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(mWindow);
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkImageData* image = grab->GetOutput();
    int dims[3];
    image->GetDimensions(dims);
    if (image->GetNumberOfScalarComponents() != 3 || image->GetScalarType() != VTK_UNSIGNED_CHAR)
        throw InputError(fmt::format("{}: could not read the window back", file.string()));
    // VTK images start at the bottom row.
    const cv::Mat bottomUp(dims[1], dims[0], CV_8UC3, image->GetScalarPointer());
    cv::Mat rgb;
    cv::flip(bottomUp, rgb, 0);
    writeImage(file, rgb);
    // For scripts to check (the message below them is in the log already).
    spdlog::info("{} shows the status lines:\n{}", file.string(), statusLines());
    message(fmt::format("screenshot {}", file.string()));
}

} // namespace vdbpaint::viewer
