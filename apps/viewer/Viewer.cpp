#include "viewer/Viewer.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Palette.h"
#include "vdbpaint/export/DccExport.h"
#include "vdbpaint/fusion/SequenceFusion.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkImageMapper.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPNGWriter.h>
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
#include <thread>
#include <unistd.h>

namespace vdbpaint::viewer {

namespace {

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

/// Mean-field time per rendered frame: labels visibly spread while painting stays fluid.
constexpr double kStepBudgetMs = 12.0;
/// While the camera moves the surface is ray-cast at a coarser resolution sized to this.
constexpr double kMovingFrameMs = 25.0;
/// The full resolution returns once the camera has been still this long.
constexpr double kSettleMs = 150.0;
constexpr double kMessageSeconds = 6.0;

const char* displayName(DisplayMode m)
{
    switch (m) {
    case DisplayMode::Colour: return "colour";
    case DisplayMode::Labels: return "labels";
    case DisplayMode::Blend: return "labels over colour";
    }
    return "?";
}

const char* kHelp =
    "Mouse\n"
    "  left drag         paint the current class (lasso tool: enclose)\n"
    "  right drag        erase user labels\n"
    "  middle drag       rotate (shift: pan); ctrl+left drag also rotates\n"
    "  wheel             brush radius (ctrl: zoom)\n"
    "Keys\n"
    "  1-9  + -          choose a class (shift+1-9: hide/show it)\n"
    "  [ ]               brush radius\n"
    "  a  t  p           annotate, train, predict\n"
    "  c                 colour / labels / labels over colour\n"
    "  h                 hide/show the current class\n"
    "  l                 lasso (enclose) tool on/off\n"
    "  ctrl+n            new class (type its name, Return)\n"
    "  ctrl+z  ctrl+y    undo, redo\n"
    "  ctrl+s  ctrl+e    save, export for Houdini/Blender\n"
    "  space  n  f       play/pause, step a frame, follow the sensor\n"
    "  r  z  x           reset camera, zoom in, zoom out\n"
    "  ?                 this help;  q / Esc  quit";

} // namespace

/// Mouse and keys to the Viewer; camera motion stays with the trackball style.
class BrushStyle : public vtkInteractorStyleTrackballCamera {
public:
    static BrushStyle* New();
    vtkTypeMacro(BrushStyle, vtkInteractorStyleTrackballCamera);
    Viewer* viewer = nullptr;

    void OnLeftButtonDown() override
    {
        if (Interactor->GetControlKey()) return startCamera(false);
        const int* p = Interactor->GetEventPosition();
        viewer->beginDrag(p[0], p[1], false);
    }
    void OnLeftButtonUp() override { finish(); }
    void OnRightButtonDown() override
    {
        const int* p = Interactor->GetEventPosition();
        viewer->beginDrag(p[0], p[1], true);
    }
    void OnRightButtonUp() override { finish(); }
    void OnMiddleButtonDown() override { startCamera(Interactor->GetShiftKey()); }
    void OnMiddleButtonUp() override { finish(); }
    void OnMouseMove() override
    {
        const int* p = Interactor->GetEventPosition();
        if (viewer->dragging()) viewer->dragTo(p[0], p[1]);
        else if (State == VTKIS_ROTATE || State == VTKIS_PAN) Superclass::OnMouseMove();
        else viewer->hover(p[0], p[1]);
    }
    void OnMouseWheelForward() override { wheel(1); }
    void OnMouseWheelBackward() override { wheel(-1); }
    void OnKeyPress() override
    {
        const char* sym = Interactor->GetKeySym();
        viewer->keyPress(sym ? sym : "", Interactor->GetKeyCode(), Interactor->GetControlKey(), Interactor->GetShiftKey());
    }
    // The default key bindings (wireframe, stereo, exit on 'e', ...) do not apply here.
    void OnChar() override {}
    void OnKeyRelease() override {}

private:
    void startCamera(bool pan)
    {
        const int* p = Interactor->GetEventPosition();
        FindPokedRenderer(p[0], p[1]);
        if (!CurrentRenderer) return;
        GrabFocus(EventCallbackCommand);
        pan ? StartPan() : StartRotate();
    }
    void finish()
    {
        if (viewer->dragging()) viewer->endDrag();
        if (State == VTKIS_ROTATE) EndRotate();
        if (State == VTKIS_PAN) EndPan();
        if (Interactor) ReleaseFocus();
    }
    void wheel(int steps)
    {
        if (Interactor->GetControlKey()) {
            FindPokedRenderer(Interactor->GetEventPosition()[0], Interactor->GetEventPosition()[1]);
            if (CurrentRenderer) steps > 0 ? Superclass::OnMouseWheelForward() : Superclass::OnMouseWheelBackward();
            return;
        }
        viewer->wheel(steps);
    }
};
vtkStandardNewMacro(BrushStyle);

Viewer::Viewer(const ViewerOptions& options) : mOptions(options), mSaveAtExit(!options.save.empty())
{
    buildScene();
    buildWindow();
    resetCamera();
    if (mLastInput) {
        updateInset();
        updateFrustum();
    }
    mLastAutosave = mLastFrame = mMessageTime = Clock::now();
}

Viewer::~Viewer()
{
    if (mPendingView.valid()) mPendingView.wait(); // it reads the scene
}

void Viewer::buildScene()
{
    const auto start = Clock::now();
    if (!mOptions.sequence.empty()) {
        mSequence = openSequence(mOptions.sequence, mOptions.sequenceOptions);
        mFrames = parseFrameRange(mOptions.frames).indices(mSequence->size());
        if (mFrames.empty()) throw InputError(fmt::format("{}: --frames selects no frame", mOptions.sequence.string()));
        const double trunc = mOptions.truncation > 0 ? mOptions.truncation : 4.0 * mOptions.voxel;
        Scene scene(mOptions.voxel, trunc);
        if (!mOptions.classes.empty()) scene.classes = ClassTable::read(mOptions.classes);
        mSession = std::make_unique<PaintSession>(std::move(scene), mOptions.session);
        mIntegrator = std::make_unique<TsdfIntegrator>(mSession->scene(), mOptions.fusion);
        if (mOptions.save.empty()) mOptions.save = mOptions.sequence.filename().string() + ".vdb";
    }
    else {
        Scene scene = Scene::load(mOptions.scene);
        if (!mOptions.classes.empty()) scene.classes = ClassTable::read(mOptions.classes);
        mSession = std::make_unique<PaintSession>(std::move(scene), mOptions.session);
        if (mOptions.save.empty()) mOptions.save = mOptions.scene;
        spdlog::info("{}: {} band voxels, opened in {:.1f} s", mOptions.scene.string(), mSession->solver().bandVoxelCount(),
                     msSince(start) * 1e-3);
    }
    Scene& scene = mSession->scene();
    if (scene.classes.size() < 2) scene.classes.add("object"); // something to paint until Ctrl+N adds more
    mClass = scene.classes.classes()[1].id;
    // An autosave newer than the file means the last session ended without saving.
    const std::filesystem::path autosave = std::filesystem::path(mOptions.save).replace_extension(".autosave.vdb");
    std::error_code ec;
    if (std::filesystem::exists(autosave, ec) &&
        (!std::filesystem::exists(mOptions.save, ec) ||
         std::filesystem::last_write_time(autosave, ec) > std::filesystem::last_write_time(mOptions.save, ec))) {
        spdlog::warn("{} is newer than {}: an earlier session ended unsaved; open it to recover its strokes", autosave.string(),
                     mOptions.save.string());
        message(fmt::format("autosave {} is newer than {}: open it to recover", autosave.filename().string(),
                            mOptions.save.filename().string()));
    }
    updateBounds();
    if (mSequence) stepSequence();
}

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

    mImage = vtkSmartPointer<vtkImageData>::New();
    mImage->SetDimensions(mOptions.width, mOptions.height, 1);
    mImage->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    vtkNew<vtkImageMapper> imageMapper;
    imageMapper->SetInputData(mImage);
    imageMapper->SetColorWindow(255);
    imageMapper->SetColorLevel(127.5);
    mImageActor = vtkSmartPointer<vtkActor2D>::New();
    mImageActor->SetMapper(imageMapper);
    mBackground->AddActor2D(mImageActor);

    mInsetImage = vtkSmartPointer<vtkImageData>::New();
    vtkNew<vtkImageMapper> insetMapper;
    insetMapper->SetInputData(mInsetImage);
    insetMapper->SetColorWindow(255);
    insetMapper->SetColorLevel(127.5);
    mInsetActor = vtkSmartPointer<vtkActor2D>::New();
    mInsetActor->SetMapper(insetMapper);
    mInsetActor->VisibilityOff();
    mOverlay->AddActor2D(mInsetActor);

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
    lineActor(mFrustum, mFrustumActor, 1.0, 0.85, 0.1);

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

    mStatus = vtkSmartPointer<vtkTextActor>::New();
    mStatus->GetTextProperty()->SetFontSize(15);
    mStatus->GetTextProperty()->SetFontFamilyToCourier();
    mStatus->GetTextProperty()->ShadowOn();
    mStatus->GetTextProperty()->SetVerticalJustificationToTop();
    mOverlay->AddActor2D(mStatus);
    mHelp = vtkSmartPointer<vtkTextActor>::New();
    mHelp->SetInput(kHelp);
    mHelp->GetTextProperty()->SetFontSize(15);
    mHelp->GetTextProperty()->SetFontFamilyToCourier();
    mHelp->GetTextProperty()->SetBackgroundColor(0, 0, 0);
    mHelp->GetTextProperty()->SetBackgroundOpacity(0.75);
    mHelp->GetTextProperty()->SetVerticalJustificationToCentered();
    mHelp->VisibilityOff();
    mOverlay->AddActor2D(mHelp);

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

double ViewerStats::median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// --- camera -------------------------------------------------------------------------------------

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
    if (mSequence && mFollow && mLastInput) {
        setCameraPose(mLastInput->cameraToWorld, 2.0 * std::atan(0.5 * mLastInput->intrinsics.height / mLastInput->intrinsics.fy) * 180.0 / M_PI);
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

// --- drawing ------------------------------------------------------------------------------------

RayCastOptions Viewer::rayRange(const Pose& pose) const
{
    // Rays end behind the farthest corner of the scene: beyond it there is nothing to hit.
    RayCastOptions range;
    range.minDepth = 0.02;
    range.maxDepth = 0.1;
    for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d p((corner & 4) ? mBoundsMax.x() : mBoundsMin.x(), (corner & 2) ? mBoundsMax.y() : mBoundsMin.y(),
                                (corner & 1) ? mBoundsMax.z() : mBoundsMin.z());
        range.maxDepth = std::max(range.maxDepth, (pose.inverse() * p).z() + 0.1);
    }
    return range;
}

void Viewer::refreshView(int scale)
{
    const auto start = Clock::now();
    const Pose pose = viewPose();
    mView = std::make_unique<SurfaceView>(mSession->scene(), viewIntrinsics(), pose, scale, rayRange(pose));
    const double ms = msSince(start);
    const double rays = double(mView->camera().width) * mView->camera().height / double(scale * scale);
    mNsPerRay = 1e6 * ms / std::max(1.0, rays);
    if (scale == 1) mStats.raycastMs.push_back(ms);
    mViewStale = false;
    mImageStale = true;
}

void Viewer::takePendingView(bool wait)
{
    if (!mPendingView.valid() || (!wait && mPendingView.wait_for(std::chrono::seconds(0)) != std::future_status::ready)) return;
    std::unique_ptr<SurfaceView> view = mPendingView.get();
    // A view of an earlier camera is dropped.
    if (!view->cameraToWorld().isApprox(viewPose(), 1e-7) || view->camera().width != viewIntrinsics().width) return;
    view->relink(mSession->scene());
    mView = std::move(view);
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
        // Coarser while moving, sized from the measured cost of a ray.
        const double fullMs = double(k.width) * k.height * mNsPerRay * 1e-6;
        const int scale = moved && mView ? std::clamp(int(std::ceil(std::sqrt(fullMs / kMovingFrameMs))), 1, 8) : 1;
        refreshView(scale);
    }
    else if (mView->scale() > 1 && msSince(mLastCameraChange) > kSettleMs) {
        takePendingView(false);
        if (mView->scale() > 1 && !mPendingView.valid()) {
            const Pose p = viewPose();
            const auto start = Clock::now();
            mPendingView = std::async(std::launch::async, [this, k, p, range = rayRange(p), start] {
                auto view = std::make_unique<SurfaceView>(mSession->scene(), k, p, 1, range, false);
                const double ms = msSince(start);
                mNsPerRay = 1e6 * ms / std::max(1.0, double(k.width) * k.height);
                return view;
            });
        }
    }
    if (mImageStale) updateImage();
    mOverlay->GetActiveCamera()->SetClippingRange(0.02, 200.0);
    const int* s = mWindow->GetSize();
    mStatus->SetPosition(10, s[1] - 10);
    mHelp->SetPosition(s[0] / 2 - 260, s[1] / 2);
    for (size_t i = 0; i < mLegend.size(); ++i) mLegend[i]->SetPosition(s[0] - 220, s[1] - 30 - 20 * int(i));
}

void Viewer::updateImage()
{
    const cv::Mat rgb = mView->compose(mSession->scene(), mDisplay, mHidden);
    int dims[3];
    mImage->GetDimensions(dims);
    auto* out = static_cast<uint8_t*>(mImage->GetScalarPointer());
    const int w = std::min(dims[0], rgb.cols), h = std::min(dims[1], rgb.rows);
    // VTK images start at the bottom row.
    for (int v = 0; v < h; ++v) std::memcpy(out + size_t(dims[1] - 1 - v) * dims[0] * 3, rgb.ptr<uint8_t>(v), size_t(w) * 3);
    mImage->Modified();
    mImageStale = false;
}

void Viewer::updateBrushRing(const std::optional<Eigen::Vector3d>& at)
{
    if (!at) {
        mRingActor->VisibilityOff();
        return;
    }
    const Scene& scene = mSession->scene();
    // Normal from the signed-distance gradient at the nearest voxel.
    const openvdb::Coord c = openvdb::Coord::round(scene.transform()->worldToIndex(openvdb::Vec3d(at->x(), at->y(), at->z())));
    const openvdb::FloatGrid::ConstAccessor acc = scene.sdf->getConstAccessor();
    const auto s = [&](int dx, int dy, int dz) { return acc.getValue(c.offsetBy(dx, dy, dz)); };
    Eigen::Vector3d n(s(1, 0, 0) - s(-1, 0, 0), s(0, 1, 0) - s(0, -1, 0), s(0, 0, 1) - s(0, 0, -1));
    if (n.squaredNorm() < 1e-12) n = -viewPose().linear().col(2);
    n.normalize();
    const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
    vtkNew<vtkPoints> points;
    vtkNew<vtkCellArray> lines;
    constexpr int kSegments = 64;
    for (int i = 0; i < kSegments; ++i) {
        const double t = 2.0 * M_PI * i / kSegments;
        const Eigen::Vector3d p = *at + mBrushRadius * (std::cos(t) * a + std::sin(t) * b) + 0.5 * scene.voxelSize() * n;
        points->InsertNextPoint(p.data());
    }
    lines->InsertNextCell(kSegments + 1);
    for (int i = 0; i <= kSegments; ++i) lines->InsertCellPoint(i % kSegments);
    mRing->SetPoints(points);
    mRing->SetLines(lines);
    mRing->Modified();
    const ClassInfo* info = scene.classes.find(mClass);
    const std::array<uint8_t, 3> col = info ? info->color : defaultClassColor(mClass);
    if (mDrag.erase) mRingActor->GetProperty()->SetColor(1, 1, 1);
    else mRingActor->GetProperty()->SetColor(col[0] / 255.0, col[1] / 255.0, col[2] / 255.0);
    mRingActor->VisibilityOn();
}

void Viewer::updateFrustum()
{
    if (!mLastInput || mFollow) {
        mFrustumActor->VisibilityOff();
        return;
    }
    const Intrinsics& k = mLastInput->intrinsics;
    const Pose& pose = mLastInput->cameraToWorld;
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
    mFrustumActor->VisibilityOn();
}

void Viewer::updateInset()
{
    if (!mLastInput) return;
    cv::Mat source = mLastInput->color;
    if (source.empty()) {
        cv::Mat d8;
        mLastInput->depth.convertTo(d8, CV_8U, 255.0 / 4.0);
        cv::cvtColor(d8, source, cv::COLOR_GRAY2RGB);
    }
    const int w = 200, h = std::max(1, source.rows * w / std::max(1, source.cols));
    cv::Mat small;
    cv::resize(source, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    mInsetImage->SetDimensions(w, h, 1);
    mInsetImage->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    auto* out = static_cast<uint8_t*>(mInsetImage->GetScalarPointer());
    for (int v = 0; v < h; ++v) std::memcpy(out + size_t(h - 1 - v) * w * 3, small.ptr<uint8_t>(v), size_t(w) * 3);
    mInsetImage->Modified();
    mInsetActor->SetPosition(mWindow->GetSize()[0] - w - 10, 10);
    mInsetActor->VisibilityOn();
}

void Viewer::updateText()
{
    // Text is re-rasterised whenever it changes (several ms a frame on llvmpipe): the figures are
    // refreshed 4 times a second, anything the user did at once.
    if (!mTextDirty && msSince(mFpsShown) < 250.0) return;
    mTextDirty = false;
    const Scene& scene = mSession->scene();
    const ClassInfo* current = scene.classes.find(mClass);
    std::string status = fmt::format("{} | class {} {} | brush {:.1f} cm | {}{}", modeName(mSession->mode()), mClass,
                                     current ? current->name : "?", 100.0 * mBrushRadius, displayName(mDisplay),
                                     mLassoTool ? " | lasso tool" : "");
    mFpsShown = Clock::now();
    const double frameMs = ViewerStats::median(std::vector<double>(mRecentFrameMs.begin(), mRecentFrameMs.end()));
    status += fmt::format("\n{:.0f} fps | mean-field {} steps, {:.1f} ms/step | {} voxels", frameMs > 0 ? 1e3 / frameMs : 0.0,
                          mLastTick.steps, mLastTick.msPerStep, scene.activeVoxelCount());
    if (mSession->trainingUpdates() || mSession->mode() != SessionMode::Annotate)
        status += fmt::format("\nforest: {} updates, {} samples | predictions applied: {}", mSession->trainingUpdates(),
                              mSession->trainingSamples(), mSession->predictionsApplied());
    if (mSequence)
        status += fmt::format("\nframe {}/{} {} (space, n, f: follow {})", mNextFrame, mFrames.size(), mPlaying ? "playing" : "paused",
                              mFollow ? "on" : "off");
    status += mSession->unsaved() ? "\n* unsaved strokes (ctrl+s saves)" : "\nsaved";
    if (mTyping) status += fmt::format("\nnew class name: {}_  (Return adds, Esc cancels)", *mTyping);
    else if (mQuitAsked) status += "\nUnsaved strokes: y saves and quits, n quits without saving, Esc keeps working";
    else if (!mMessage.empty() && msSince(mMessageTime) < 1e3 * kMessageSeconds) status += "\n" + mMessage;
    status += "\n? for help";
    const auto setText = [](vtkTextActor* actor, const std::string& text) {
        if (const char* now = actor->GetInput(); !now || text != now) actor->SetInput(text.c_str());
    };
    setText(mStatus, status);

    // The legend: the classes the number keys reach, and the current one.
    std::vector<const ClassInfo*> shown;
    for (const ClassInfo& c : scene.classes.classes())
        if (c.id != 0 && (shown.size() < 9 || c.id == mClass)) shown.push_back(&c);
    while (mLegend.size() < shown.size()) {
        auto t = vtkSmartPointer<vtkTextActor>::New();
        t->GetTextProperty()->SetFontSize(15);
        t->GetTextProperty()->SetFontFamilyToCourier();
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
        const ClassInfo& c = *shown[i];
        const std::string key = i < 9 ? std::to_string(i + 1) : " ";
        const std::string text = fmt::format("{}{} {:<14}{}", c.id == mClass ? ">" : " ", key, c.name, mHidden[size_t(c.id)] ? " (hidden)" : "");
        if (const char* now = mLegend[i]->GetInput(); now && text == now) continue;
        setText(mLegend[i], text);
        mLegend[i]->GetTextProperty()->SetColor(c.color[0] / 255.0, c.color[1] / 255.0, c.color[2] / 255.0);
        mLegend[i]->GetTextProperty()->SetBold(c.id == mClass);
        mLegend[i]->VisibilityOn();
    }
    mHelp->SetVisibility(mShowHelp);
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
    mRecentFrameMs.push_back(dt);
    if (mRecentFrameMs.size() > 30) mRecentFrameMs.pop_front();
    if (mStrokeTime && mLastTick.changedLabels > 0) {
        mStats.latencyMs.push_back(std::chrono::duration<double, std::milli>(now - *mStrokeTime).count());
        mStrokeTime.reset();
    }
}

// --- input --------------------------------------------------------------------------------------

Eigen::Vector2d Viewer::imagePixel(int x, int y) const
{
    return Eigen::Vector2d(x, mWindow->GetSize()[1] - 1 - y);
}

std::pair<int, int> Viewer::displayPixel(const Eigen::Vector2d& p) const
{
    return {int(std::lround(p.x())), mWindow->GetSize()[1] - 1 - int(std::lround(p.y()))};
}

void Viewer::beginDrag(int x, int y, bool erase)
{
    mDrag = Drag{};
    mDrag.active = true;
    mDrag.erase = erase;
    mDrag.lasso = mLassoTool && !erase;
    // Picking and visibility need the full-resolution view of the current camera.
    beforeRender();
    takePendingView(true);
    if (mView->scale() > 1) refreshView(1);
    if (mDrag.lasso) {
        mDrag.polygon.push_back(imagePixel(x, y));
        updateLasso();
    }
    else paintSegment(x, y);
}

void Viewer::dragTo(int x, int y)
{
    if (mDrag.lasso) {
        mDrag.polygon.push_back(imagePixel(x, y));
        updateLasso();
    }
    else paintSegment(x, y);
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

void Viewer::paintSegment(int x, int y)
{
    const Eigen::Vector2d px = imagePixel(x, y);
    const std::optional<Eigen::Vector3d> hit = mView->pick(px.x(), px.y());
    updateBrushRing(hit);
    if (!hit) {
        mDrag.last.reset(); // a drag that leaves the surface starts a new segment where it returns
        return;
    }
    Stroke stroke;
    stroke.kind = mDrag.erase ? Stroke::Kind::Erase : Stroke::Kind::Paint;
    stroke.classId = mClass;
    stroke.radius = mBrushRadius;
    if (mDrag.last) stroke.points.push_back(*mDrag.last);
    stroke.points.push_back(*hit);
    mDrag.last = hit;
    try {
        if (mSession->applyStroke(stroke, mView->visibleVoxels(mSession->scene()), mDrag.recorded)) {
            mDrag.recorded = true;
            if (!mStrokeTime) mStrokeTime = Clock::now();
        }
    }
    catch (const InputError& e) {
        message(e.what());
    }
}

void Viewer::endDrag()
{
    if (mDrag.lasso && mDrag.polygon.size() >= 3) {
        Stroke stroke;
        stroke.kind = Stroke::Kind::Enclose;
        stroke.classId = mClass;
        stroke.cameraToWorld = viewPose();
        stroke.intrinsics = viewIntrinsics();
        stroke.polygon = mDrag.polygon;
        try {
            mSession->applyStroke(stroke);
            mStrokeTime = Clock::now();
            message(fmt::format("enclosed: class {} from the colours inside the lasso", mClass));
        }
        catch (const InputError& e) {
            message(e.what());
        }
    }
    mDrag = Drag{};
    mLassoActor->VisibilityOff();
}

void Viewer::hover(int x, int y)
{
    if (!mView) return;
    const Eigen::Vector2d px = imagePixel(x, y);
    updateBrushRing(mView->pick(px.x(), px.y()));
    mWindow->Render();
}

void Viewer::wheel(int steps)
{
    mBrushRadius = std::clamp(mBrushRadius * std::pow(1.15, steps), 0.5 * mSession->scene().voxelSize(), 2.0);
    message(fmt::format("brush radius {:.1f} cm", 100.0 * mBrushRadius));
}

void Viewer::selectClass(int id)
{
    if (!mSession->scene().classes.contains(id) || id == 0) {
        message(fmt::format("class {} is not in the class table", id));
        return;
    }
    mClass = id;
}

void Viewer::keyPress(const std::string& keysym, char character, bool ctrl, bool shift)
{
    mTextDirty = true;
    if (mTyping) {
        if (keysym == "Return" || keysym == "KP_Enter") {
            try {
                selectClass(mSession->addClass(*mTyping));
                message(fmt::format("new class {} '{}'", mClass, *mTyping));
            }
            catch (const InputError& e) {
                message(e.what());
            }
            mTyping.reset();
        }
        else if (keysym == "Escape") mTyping.reset();
        else if (keysym == "BackSpace") {
            if (!mTyping->empty()) mTyping->pop_back();
        }
        else if (std::isalnum(static_cast<unsigned char>(character)) || character == '_' || character == '-')
            mTyping->push_back(character);
        return;
    }
    if (mQuitAsked) {
        if (keysym == "y") {
            save(false);
            mQuit = true;
        }
        else if (keysym == "n") mQuit = true;
        else if (keysym == "Escape") mQuitAsked = false;
        if (mQuit && mInteractor) mInteractor->TerminateApp();
        return;
    }
    const std::vector<ClassInfo>& classes = mSession->scene().classes.classes();
    const auto position = [&] {
        for (size_t i = 0; i < classes.size(); ++i)
            if (classes[i].id == mClass) return i;
        return size_t(1);
    };
    // Digits: shift gives "exclam", "at", ... on most layouts, so the key code is read too.
    static const std::string kShiftedDigits = "!@#$%^&*(";
    int digit = -1;
    if (keysym.size() == 1 && keysym[0] >= '1' && keysym[0] <= '9') digit = keysym[0] - '0';
    else if (const size_t d = kShiftedDigits.find(character); character && d != std::string::npos) {
        digit = int(d) + 1;
        shift = true;
    }
    if (ctrl) {
        if (keysym == "z") message(mSession->undo() ? "undone" : "nothing to undo");
        else if (keysym == "y") message(mSession->redo() ? "redone" : "nothing to redo");
        else if (keysym == "s") save(false);
        else if (keysym == "e") exportDcc();
        else if (keysym == "n") mTyping = std::string();
        return;
    }
    if (digit > 0) {
        if (size_t(digit) < classes.size()) {
            if (shift) mHidden.flip(size_t(classes[size_t(digit)].id));
            else selectClass(classes[size_t(digit)].id);
            mImageStale = true;
        }
    }
    else if (keysym == "plus" || keysym == "equal" || keysym == "KP_Add") selectClass(classes[std::min(position() + 1, classes.size() - 1)].id);
    else if (keysym == "minus" || keysym == "KP_Subtract") selectClass(classes[std::max<size_t>(1, position() - 1)].id);
    else if (keysym == "bracketleft") wheel(-1);
    else if (keysym == "bracketright") wheel(1);
    else if (keysym == "a" || keysym == "t" || keysym == "p")
        message(mSession->setMode(keysym == "a" ? SessionMode::Annotate : keysym == "t" ? SessionMode::Train : SessionMode::Predict));
    else if (keysym == "c") {
        mDisplay = mDisplay == DisplayMode::Colour ? DisplayMode::Labels : mDisplay == DisplayMode::Labels ? DisplayMode::Blend : DisplayMode::Colour;
        mImageStale = true;
    }
    else if (keysym == "h") {
        mHidden.flip(size_t(mClass));
        mImageStale = true;
    }
    else if (keysym == "l") {
        mLassoTool = !mLassoTool;
        message(mLassoTool ? "lasso tool: drag around an object to enclose it" : "brush tool");
    }
    else if (keysym == "space") {
        if (mSequence) mPlaying = !mPlaying;
    }
    else if (keysym == "n") {
        if (mSequence) stepSequence();
    }
    else if (keysym == "f") {
        mFollow = !mFollow;
        updateFrustum();
    }
    else if (keysym == "r") resetCamera();
    else if (keysym == "z" || keysym == "x") {
        mOverlay->GetActiveCamera()->Dolly(keysym == "z" ? 1.25 : 0.8);
        mViewStale = true;
    }
    else if (keysym == "question" || keysym == "F1") mShowHelp = !mShowHelp;
    else if (keysym == "q" || keysym == "Escape") requestQuit();
}

void Viewer::requestQuit()
{
    if (mSession->unsaved()) mQuitAsked = true;
    else {
        mQuit = true;
        if (mInteractor) mInteractor->TerminateApp();
    }
}

// --- work ---------------------------------------------------------------------------------------

void Viewer::stepSequence()
{
    if (mNextFrame >= mFrames.size()) {
        mPlaying = false;
        message("end of the sequence");
        return;
    }
    const size_t index = mFrames[mNextFrame++];
    if (mPendingView.valid()) mPendingView.wait(); // it reads the grids fusion writes
    try {
        RgbdFrame input = mSequence->read(index);
        mSession->pauseWorkers();
        mIntegrator->integrate(input);
        mIntegrator->flush(); // the view and the painting read weights and colours
        mSession->resumeWorkers(true);
        updateBounds();
        mLastInput = std::move(input);
        if (mFollow && mWindow) resetCamera();
        if (mWindow) {
            updateInset();
            updateFrustum();
        }
        mViewStale = true;
    }
    catch (const FrameError& e) {
        mSession->resumeWorkers(false);
        spdlog::warn("skipped: {}", e.what());
        message(fmt::format("skipped {}", e.what()));
    }
}

void Viewer::message(const std::string& text)
{
    mMessage = text;
    mMessageTime = Clock::now();
    mTextDirty = true;
    spdlog::info("{}", text);
}

void Viewer::save(bool autosave)
{
    const std::filesystem::path target =
        autosave ? std::filesystem::path(mOptions.save).replace_extension(".autosave.vdb") : mOptions.save;
    try {
        mSession->save(target, autosave);
        if (!autosave) {
            std::error_code ec;
            std::filesystem::remove(std::filesystem::path(mOptions.save).replace_extension(".autosave.vdb"), ec);
        }
        message(fmt::format("{} {}", autosave ? "autosaved" : "saved", target.string()));
    }
    catch (const std::exception& e) {
        message(fmt::format("could not save: {}", e.what()));
    }
    mLastAutosave = Clock::now();
}

void Viewer::exportDcc()
{
    const std::filesystem::path target = std::filesystem::path(mOptions.save).replace_extension(".dcc.vdb");
    try {
        const auto grids = exportDccVdb(mSession->scene(), target);
        message(fmt::format("exported {} ({} grids) for Houdini/Blender", target.string(), grids.size()));
    }
    catch (const std::exception& e) {
        message(fmt::format("could not export: {}", e.what()));
    }
}

void Viewer::screenshot(const std::filesystem::path& file)
{
    render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(mWindow);
    grab->ReadFrontBufferOff();
    grab->Update();
    // Written beside the target and renamed, so an interrupted run leaves an older file intact.
    const std::filesystem::path tmp = file.string() + ".tmp-" + std::to_string(::getpid()) + ".png";
    vtkNew<vtkPNGWriter> writer;
    writer->SetFileName(tmp.string().c_str());
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
    std::error_code ec;
    if (!std::filesystem::exists(tmp, ec) || std::filesystem::file_size(tmp, ec) == 0)
        throw InputError(fmt::format("{}: could not write the screenshot", file.string()));
    std::filesystem::rename(tmp, file, ec);
    if (ec) throw InputError(fmt::format("{}: {}", file.string(), ec.message()));
    message(fmt::format("screenshot {}", file.string()));
}

void Viewer::frame()
{
    if (mQuit) return;
    if (mPlaying) stepSequence();
    // While the camera moves, rendering has the machine; while the user paints, mean-field works
    // around the brush.
    if (msSince(mLastCameraChange) > kSettleMs) mLastTick = mSession->tick(kStepBudgetMs, mDrag.active ? mDrag.last : std::nullopt);
    else mLastTick = TickReport{};
    if (!mLastTick.message.empty()) message(mLastTick.message);
    if (mLastTick.topologyChanged && mView) mView->relink(mSession->scene());
    if (mLastTick.qChanged) mImageStale = true;
    if (mOptions.autosaveMinutes > 0 && mSession->unsaved() && msSince(mLastAutosave) > 6e4 * mOptions.autosaveMinutes) save(true);
    // An idle window is not redrawn: llvmpipe would spend a core on it.
    const bool refining = mPendingView.valid() || (mView && mView->scale() > 1);
    if (mImageStale || mViewStale || mTextDirty || mLastTick.steps > 0 || refining || mPlaying || mDrag.active) render();
}

int Viewer::runInteractive()
{
    mInteractor->Initialize();
    mInteractor->CreateRepeatingTimer(10);
    render();
    mInteractor->Start();
    return 0;
}

void Viewer::runEvent(const ScriptEvent& e)
{
    using Kind = ScriptEvent::Kind;
    const auto drag = [&](bool right) {
        const auto [x0, y0] = displayPixel(e.pixels.front());
        mInteractor->SetEventInformation(x0, y0, 0, 0);
        mInteractor->InvokeEvent(vtkCommand::MouseMoveEvent);
        mInteractor->InvokeEvent(right ? vtkCommand::RightButtonPressEvent : vtkCommand::LeftButtonPressEvent);
        frame();
        for (size_t i = 1; i < e.pixels.size(); ++i) {
            const auto [x, y] = displayPixel(e.pixels[i]);
            mInteractor->SetEventInformation(x, y, 0, 0);
            mInteractor->InvokeEvent(vtkCommand::MouseMoveEvent);
            frame();
        }
        mInteractor->InvokeEvent(right ? vtkCommand::RightButtonReleaseEvent : vtkCommand::LeftButtonReleaseEvent);
        frame();
    };
    switch (e.kind) {
    case Kind::Class:
        if (!mSession->scene().classes.contains(e.classId)) throw InputError(fmt::format("line {}: class {} is not in the class table", e.line, e.classId));
        selectClass(e.classId);
        break;
    case Kind::Paint: drag(false); break;
    case Kind::Erase: drag(true); break;
    case Kind::Lasso: {
        const bool tool = mLassoTool;
        mLassoTool = true;
        drag(false);
        mLassoTool = tool;
        break;
    }
    case Kind::Key: {
        std::string name = e.text;
        bool ctrl = false, shift = false;
        for (size_t plus; (plus = name.find('+')) != std::string::npos && plus + 1 < name.size();) {
            const std::string mod = name.substr(0, plus);
            if (mod == "ctrl") ctrl = true;
            else if (mod == "shift") shift = true;
            else throw InputError(fmt::format("line {}: unknown modifier '{}' (ctrl, shift)", e.line, mod));
            name = name.substr(plus + 1);
        }
        const char code = name.size() == 1 ? name[0] : name == "space" ? ' ' : 0;
        mInteractor->SetKeyEventInformation(ctrl, shift, code, 1, name.c_str());
        mInteractor->InvokeEvent(vtkCommand::KeyPressEvent);
        frame();
        break;
    }
    case Kind::Type:
        for (const char c : e.text) {
            const std::string sym(1, c);
            mInteractor->SetKeyEventInformation(0, 0, c, 1, sym.c_str());
            mInteractor->InvokeEvent(vtkCommand::KeyPressEvent);
        }
        frame();
        break;
    case Kind::Mode: message(mSession->setMode(parseMode(e.text))); break;
    case Kind::Radius: mBrushRadius = e.value; break;
    case Kind::Wait: {
        const auto start = Clock::now();
        while (msSince(start) < e.value) {
            frame();
            if (!mLastTick.qChanged) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        break;
    }
    case Kind::Screenshot: screenshot(e.file); break;
    case Kind::Camera: setCameraPose(readPoseFile(e.file), mOptions.verticalFovDegrees); break;
    }
}

int Viewer::runScript(const std::vector<ScriptEvent>& events)
{
    mInteractor->Initialize();
    render();
    for (const ScriptEvent& e : events) {
        runEvent(e);
        if (mQuit) return 0; // the user quit (q, then y or n at the unsaved-strokes prompt)
    }
    if (mSaveAtExit) save(false);
    return 0;
}

} // namespace vdbpaint::viewer
