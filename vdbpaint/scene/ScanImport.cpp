#include "vdbpaint/scene/ScanImport.h"

#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/MemoryBudget.h"
#include "vdbpaint/scene/LabelVotes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nanoflann.hpp>
#include <openvdb/tools/Composite.h>
#include <openvdb/tree/LeafManager.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace vdbpaint {

namespace internal {

namespace {

bool usable(const Eigen::Vector3f& n) { return n.allFinite() && n.squaredNorm() > 1e-20f; }

/// The vertices as nanoflann's dataset.
struct PointCloud {
    const std::vector<Eigen::Vector3f>& points;
    size_t kdtree_get_point_count() const { return points.size(); }
    float kdtree_get_pt(size_t i, size_t dim) const { return points[i][Eigen::Index(dim)]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointCloud>, PointCloud, 3, uint32_t>;

/// The direction of least spread of @a p's @a k nearest vertices, facing @a viewpoint; the
/// direction to the viewpoint where the neighbours span no plane (coincident or collinear).
Eigen::Vector3f pcaNormal(const KdTree& tree, const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& p,
                          const Eigen::Vector3f& viewpoint, std::vector<uint32_t>& idx, std::vector<float>& d2)
{
    const size_t found = tree.knnSearch(p.data(), idx.size(), idx.data(), d2.data());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t m = 0; m < found; ++m) mean += points[idx[m]].cast<double>();
    mean /= double(std::max<size_t>(found, 1));
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t m = 0; m < found; ++m) {
        const Eigen::Vector3d d = points[idx[m]].cast<double>() - mean;
        cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Eigen::Vector3d lambda = eig.eigenvalues(); // ascending
    Eigen::Vector3f n = eig.eigenvectors().col(0).cast<float>();
    if (found < 3 || !(lambda[1] > 1e-12 * lambda[2]) || !usable(n)) n = viewpoint - p;
    if (!usable(n)) n = Eigen::Vector3f::UnitZ();
    n.normalize();
    return n.dot(viewpoint - p) < 0 ? -n : n;
}

/// More samples than this would need more memory than a workstation has (about 100 bytes each).
constexpr int64_t kMaxSamples = 50'000'000;

/// Pieces of at most @a spacing that @a length splits into (capped past kMaxSamples).
int64_t pieces(double length, double spacing)
{
    return std::max<int64_t>(1, int64_t(std::min(std::ceil(length / spacing), double(kMaxSamples) + 1)));
}

/// How a triangle is cut into rows parallel to its longest edge (a, b), c opposite.
struct TriangleRows {
    int a = 0, b = 1, c = 2;
    double base = 0;    ///< length of edge ab
    int64_t rows = 0;   ///< rows at t = r / rows (t = 0 is edge ab, t = 1 corner c); 0 if degenerate
};

TriangleRows triangleRows(const std::array<Eigen::Vector3d, 3>& v, double spacing)
{
    TriangleRows t;
    for (int e = 0; e < 3; ++e) {
        const double len = (v[(e + 1) % 3] - v[e]).norm();
        if (len > t.base) {
            t.base = len;
            t.a = e;
        }
    }
    t.b = (t.a + 1) % 3;
    t.c = (t.a + 2) % 3;
    const double twiceArea = (v[t.b] - v[t.a]).cross(v[t.c] - v[t.a]).norm();
    if (twiceArea > 0 && t.base > 0) t.rows = pieces(twiceArea / t.base, spacing);
    return t;
}

/// Points strictly inside the triangle (its edges are sampled once each, apart from it).
int64_t interiorPointCount(const TriangleRows& t, double spacing)
{
    int64_t n = 0;
    for (int64_t r = 1; r < t.rows && n <= kMaxSamples; ++r)
        n += pieces(t.base * (1.0 - double(r) / double(t.rows)), spacing) - 1;
    return n;
}

/// Calls @a emit with the barycentric weights (in corner order 0, 1, 2) of each interior point.
template <class Emit>
void forEachInteriorPoint(const TriangleRows& t, double spacing, Emit&& emit)
{
    std::array<double, 3> w{};
    for (int64_t r = 1; r < t.rows; ++r) {
        const double along = double(r) / double(t.rows);
        const int64_t k = pieces(t.base * (1.0 - along), spacing);
        for (int64_t q = 1; q < k; ++q) {
            const double u = double(q) / double(k);
            w[size_t(t.a)] = (1.0 - along) * (1.0 - u);
            w[size_t(t.b)] = (1.0 - along) * u;
            w[size_t(t.c)] = along;
            emit(w);
        }
    }
}

} // namespace

std::vector<Eigen::Vector3f> vertexNormals(const ScanData& scan, const Eigen::Vector3f& viewpoint, int neighbours)
{
    const std::vector<Eigen::Vector3f>& points = scan.points;
    const size_t n = points.size();
    std::vector<Eigen::Vector3f> normals(n, Eigen::Vector3f::Zero());
    std::vector<uint8_t> done(n, 0);
    size_t fromFile = 0, fromFaces = 0;
    for (size_t i = 0; i < scan.normals.size(); ++i)
        if (usable(scan.normals[i])) {
            normals[i] = scan.normals[i].normalized();
            done[i] = 1;
            ++fromFile;
        }
    if (!scan.triangles.empty() && fromFile < n) {
        // The cross product's length is twice the area: larger faces count more.
        std::vector<Eigen::Vector3f> sum(n, Eigen::Vector3f::Zero());
        for (const Eigen::Vector3i& t : scan.triangles) {
            const Eigen::Vector3f& a = points[size_t(t[0])];
            const Eigen::Vector3f c = (points[size_t(t[1])] - a).cross(points[size_t(t[2])] - a);
            for (int k = 0; k < 3; ++k) sum[size_t(t[k])] += c;
        }
        for (size_t i = 0; i < n; ++i)
            if (!done[i] && usable(sum[i])) {
                normals[i] = sum[i].normalized();
                done[i] = 1;
                ++fromFaces;
            }
    }
    std::vector<uint32_t> todo;
    for (size_t i = 0; i < n; ++i)
        if (!done[i]) todo.push_back(uint32_t(i));
    if (!todo.empty()) {
        const PointCloud cloud{points};
        const KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
        const size_t k = std::min<size_t>(size_t(std::max(neighbours, 1)), n);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, todo.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
            std::vector<uint32_t> idx(k);
            std::vector<float> d2(k);
            for (size_t j = range.begin(); j < range.end(); ++j)
                normals[todo[j]] = pcaNormal(tree, points, points[todo[j]], viewpoint, idx, d2);
        });
    }
    spdlog::info("normals: {} from the file, {} from faces, {} estimated{}", fromFile, fromFaces, todo.size(),
                 todo.empty() ? std::string()
                              : fmt::format(" from {} neighbours, facing ({:.2f}, {:.2f}, {:.2f})", neighbours, viewpoint.x(),
                                            viewpoint.y(), viewpoint.z()));
    return normals;
}

std::vector<SurfaceSample> surfaceSamples(const ScanData& scan, const std::vector<Eigen::Vector3f>& normals, double spacing)
{
    const std::vector<Eigen::Vector3f>& points = scan.points;
    const bool colors = !scan.colors.empty(), labels = !scan.labels.empty(), instances = !scan.instances.empty();
    const auto corners = [&](const Eigen::Vector3i& t) {
        return std::array<Eigen::Vector3d, 3>{points[size_t(t[0])].cast<double>(), points[size_t(t[1])].cast<double>(),
                                               points[size_t(t[2])].cast<double>()};
    };
    // Each edge once (shared edges would otherwise be sampled by both their triangles), as
    // (smaller index << 32 | larger index).
    std::vector<uint64_t> edges;
    edges.reserve(3 * scan.triangles.size());
    for (const Eigen::Vector3i& t : scan.triangles)
        for (int k = 0; k < 3; ++k) {
            const uint32_t i = uint32_t(t[k]), j = uint32_t(t[(k + 1) % 3]);
            if (i != j) edges.push_back(uint64_t(std::min(i, j)) << 32 | std::max(i, j));
        }
    tbb::parallel_sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    const auto edgeEnds = [](uint64_t e) { return std::pair<size_t, size_t>(size_t(e >> 32), size_t(e & 0xFFFFFFFFu)); };

    // Counted first (serially, to bound the work of a damaged mesh) so that every triangle and
    // edge gets a fixed place for its samples, then filled in parallel.
    const size_t nt = scan.triangles.size();
    std::vector<int64_t> offset(nt + edges.size() + 1, 0);
    offset[0] = int64_t(points.size());
    for (size_t k = 0; k < nt + edges.size(); ++k) {
        if (k < nt) offset[k + 1] = offset[k] + interiorPointCount(triangleRows(corners(scan.triangles[k]), spacing), spacing);
        else {
            const auto [i, j] = edgeEnds(edges[k - nt]);
            offset[k + 1] = offset[k] + pieces((points[i] - points[j]).cast<double>().norm(), spacing) - 1;
        }
        if (offset[k + 1] - offset[0] > kMaxSamples)
            throw InputError(fmt::format("the mesh needs more than {} surface samples at {} m spacing; use larger voxels",
                                         kMaxSamples, spacing));
    }
    std::vector<SurfaceSample> samples(size_t(offset.back()));
    // Colour, label and instance at barycentric weights w of corners c: the mix of the colours,
    // the label and instance of the nearest corner (the first of equals).
    const auto attributes = [&](SurfaceSample& s, const double* w, const size_t* c, int n) {
        s.color.setZero();
        int nearest = 0;
        for (int k = 0; k < n; ++k) {
            if (colors) s.color += float(w[k]) * scan.colors[c[k]];
            if (w[k] > w[nearest]) nearest = k;
        }
        if (labels) s.label = scan.labels[c[nearest]];
        if (instances) s.instance = scan.instances[c[nearest]];
    };
    for (size_t i = 0; i < points.size(); ++i) {
        const double one = 1.0;
        samples[i].position = points[i];
        samples[i].normal = normals[i];
        attributes(samples[i], &one, &i, 1);
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nt + edges.size(), 64), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t k = range.begin(); k < range.end(); ++k) {
            size_t out = size_t(offset[k]);
            if (k < nt) {
                const Eigen::Vector3i& t = scan.triangles[k];
                const std::array<Eigen::Vector3d, 3> v = corners(t);
                const size_t c[3] = {size_t(t[0]), size_t(t[1]), size_t(t[2])};
                Eigen::Vector3f n = (v[1] - v[0]).cross(v[2] - v[0]).normalized().cast<float>();
                // Agree with the corners, whose normals may come from the file.
                if (n.dot(normals[c[0]] + normals[c[1]] + normals[c[2]]) < 0) n = -n;
                forEachInteriorPoint(triangleRows(v, spacing), spacing, [&](const std::array<double, 3>& w) {
                    SurfaceSample& s = samples[out++];
                    s.position = (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]).cast<float>();
                    s.normal = n;
                    attributes(s, w.data(), c, 3);
                });
                continue;
            }
            // An edge: its ends' normals interpolated (the faces on either side meet there).
            const auto [i, j] = edgeEnds(edges[k - nt]);
            const size_t c[2] = {i, j};
            const int64_t parts = pieces((points[i] - points[j]).cast<double>().norm(), spacing);
            for (int64_t q = 1; q < parts; ++q) {
                const double w[2] = {1.0 - double(q) / double(parts), double(q) / double(parts)};
                SurfaceSample& s = samples[out++];
                s.position = (w[0] * points[i].cast<double>() + w[1] * points[j].cast<double>()).cast<float>();
                const Eigen::Vector3f n = float(w[0]) * normals[i] + float(w[1]) * normals[j];
                s.normal = usable(n) ? n.normalized() : normals[i];
                attributes(s, w, c, 2);
            }
        }
    });
    return samples;
}

namespace {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using ColorLeaf = openvdb::Vec3fTree::LeafNodeType;
constexpr int kLeafDim = int(FloatLeaf::DIM);
constexpr int kLeafLog2 = int(FloatLeaf::LOG2DIM);
constexpr int kKeyBits = 21;                            ///< bits of a leaf index an axis in a key
constexpr int kMaxLeafIndex = (1 << (kKeyBits - 1)) - 8; ///< keeps neighbours of every leaf in range

/// A leaf (its index = origin / 8) packed into one sortable key.
uint64_t leafKey(const openvdb::Coord& leaf)
{
    const auto f = [](int v) { return uint64_t(uint32_t(v + (1 << (kKeyBits - 1)))) & ((uint64_t(1) << kKeyBits) - 1); };
    return (f(leaf.x()) << (2 * kKeyBits)) | (f(leaf.y()) << kKeyBits) | f(leaf.z());
}
openvdb::Coord leafOfKey(uint64_t key)
{
    const auto g = [](uint64_t v) { return int(v & ((uint64_t(1) << kKeyBits) - 1)) - (1 << (kKeyBits - 1)); };
    return openvdb::Coord(g(key >> (2 * kKeyBits)), g(key >> kKeyBits), g(key));
}

/// A sample as the leaf tasks read it: index-space position relative to its leaf's origin (small,
/// so float keeps it exact to well below a voxel anywhere in the grid).
struct Splat {
    Eigen::Vector3f local;
    Eigen::Vector3f normal;
    Eigen::Vector3f color;
    std::array<int8_t, 3> lo, hi; ///< the bounding box of its patch, relative to its leaf's origin
};

/// A splat with its patch's bounding box: a cylinder of @a radius and half-length @a trunc about n.
Splat makeSplat(const Eigen::Vector3f& local, const Eigen::Vector3f& n, const Eigen::Vector3f& color, float trunc, float radius)
{
    Splat s{local, n, color, {}, {}};
    for (int k = 0; k < 3; ++k) {
        const float e = trunc * std::abs(n[k]) + radius * std::sqrt(std::max(0.0f, 1.0f - n[k] * n[k]));
        s.lo[size_t(k)] = int8_t(std::ceil(local[k] - e));
        s.hi[size_t(k)] = int8_t(std::floor(local[k] + e));
    }
    return s;
}

struct SourceLeaf {
    uint64_t key;
    uint32_t begin, end; ///< its splats
};

struct LeafResult {
    std::unique_ptr<FloatLeaf> sdf, weight;
    std::unique_ptr<ColorLeaf> color;
};

/// Per-voxel sums of one leaf: weights, weighted distances (voxels), weighted colours.
struct LeafSums {
    static constexpr int kVoxels = kLeafDim * kLeafDim * kLeafDim;
    std::array<double, kVoxels> w, d;
    std::array<double, 3 * kVoxels> c;
    void clear()
    {
        w.fill(0.0);
        d.fill(0.0);
        c.fill(0.0);
    }
};

/// Adds the observations of splat @a s to the sums of the leaf @a shift voxels before the splat's
/// own. Returns whether any voxel of the leaf got one.
///
/// The patch is the cylinder |n.d| <= trunc, |d - (n.d) n| <= radius (d = voxel - p). Its voxels
/// are visited in runs along the axis m of the largest normal component. On the run at offsets
/// (du, dv) on the other axes, with a = n_u du + n_v dv, a voxel at offset dm lies at a + n_m dm
/// along the normal and at t^2 = (1 - n_m^2) dm^2 - 2 a n_m dm + du^2 + dv^2 - a^2 across it, so
/// the run's voxels in the patch form one interval of dm.
bool splatInto(const Splat& s, const openvdb::Coord& shift, float trunc, float radius, bool withColor, LeafSums& sums)
{
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        lo[k] = std::max(0, s.lo[size_t(k)] + shift[k]);
        hi[k] = std::min(kLeafDim - 1, s.hi[size_t(k)] + shift[k]);
        if (lo[k] > hi[k]) return false;
    }
    const Eigen::Vector3f p = s.local + Eigen::Vector3f(float(shift.x()), float(shift.y()), float(shift.z()));
    const Eigen::Vector3f& n = s.normal;
    // The Gaussian weight is separable, exp(-|d|^2 h) = product of exp(-d_k^2 h); along an axis
    // each factor is the previous one times exp(-(2 d_k + 1) h), and that ratio shrinks by exp(-2 h).
    const float h = float(0.5 / (kSigmaVoxels * kSigmaVoxels)), shrink = std::exp(-2.0f * h);
    float g[3][kLeafDim];
    for (int k = 0; k < 3; ++k) {
        const float d = float(lo[k]) - p[k];
        float factor = std::exp(-d * d * h), ratio = std::exp(-(2.0f * d + 1.0f) * h);
        for (int i = lo[k]; i <= hi[k]; ++i, factor *= ratio, ratio *= shrink) g[k][i] = factor;
    }
    int m = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(n[k]) > std::abs(n[m])) m = k;
    const int u = (m + 1) % 3, v = (m + 2) % 3;
    constexpr int kStride[3] = {kLeafDim * kLeafDim, kLeafDim, 1};
    const float nm = n[m], invNm = 1.0f / nm; // |nm| >= 1/sqrt(3)
    const float A = 1.0f - nm * nm, radius2 = radius * radius;
    bool any = false;
    for (int iu = lo[u]; iu <= hi[u]; ++iu)
        for (int iv = lo[v]; iv <= hi[v]; ++iv) {
            const float du = float(iu) - p[u], dv = float(iv) - p[v];
            const float a = n[u] * du + n[v] * dv;
            float from = (-trunc - a) * invNm, to = (trunc - a) * invNm;
            if (from > to) std::swap(from, to);
            if (p[m] + to < float(lo[m]) || p[m] + from > float(hi[m])) continue; // the band misses this leaf
            // Across the normal: A dm^2 + B dm + C <= 0.
            const float B = -2.0f * a * nm, C = du * du + dv * dv - a * a - radius2;
            if (A > 1e-6f) {
                const float disc = B * B - 4.0f * A * C;
                if (disc < 0) continue;
                const float q = -0.5f * (B + std::copysign(std::sqrt(disc), B)); // the stable pair of roots
                const float r1 = q / A, r2 = q != 0 ? C / q : 0.0f;
                from = std::max(from, std::min(r1, r2));
                to = std::min(to, std::max(r1, r2));
            }
            else if (B > 1e-6f) to = std::min(to, -C / B); // n along axis m: nearly linear
            else if (B < -1e-6f) from = std::max(from, -C / B);
            else if (C > 0) continue;
            const int m0 = std::max(lo[m], int(std::ceil(p[m] + from))), m1 = std::min(hi[m], int(std::floor(p[m] + to)));
            const float guv = g[u][iu] * g[v][iv];
            const int base = iu * kStride[u] + iv * kStride[v];
            for (int im = m0; im <= m1; ++im) {
                const double w = guv * g[m][im];
                const size_t i = size_t(base + im * kStride[m]);
                sums.w[i] += w;
                sums.d[i] += w * (a + nm * (float(im) - p[m]));
                if (withColor)
                    for (int c = 0; c < 3; ++c) sums.c[3 * i + size_t(c)] += w * s.color[c];
                any = true;
            }
        }
    return any;
}

/// A sample reaches sqrt(trunc^2 + radius^2) voxels (@a trunc, @a radius in voxels) from a
/// position up to half a voxel outside its leaf: that many leaves (rings) around it may get
/// observations.
int reachRings(float trunc, float radius)
{
    return int(std::ceil((std::sqrt(trunc * trunc + radius * radius) + 0.5f) / float(kLeafDim)));
}

/// The sorted, distinct keys of the leaves within @a rings of the leaves @a keys.
std::vector<uint64_t> dilateLeafKeys(const std::vector<uint64_t>& keys, int rings)
{
    std::vector<uint64_t> targets;
    targets.reserve(keys.size() * size_t((2 * rings + 1) * (2 * rings + 1) * (2 * rings + 1)));
    for (const uint64_t key : keys) {
        const openvdb::Coord l = leafOfKey(key);
        for (int dx = -rings; dx <= rings; ++dx)
            for (int dy = -rings; dy <= rings; ++dy)
                for (int dz = -rings; dz <= rings; ++dz) targets.push_back(leafKey(l.offsetBy(dx, dy, dz)));
    }
    tbb::parallel_sort(targets.begin(), targets.end());
    targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
    return targets;
}

/// Refuses, before the normals and the splatting, a scan whose band would not fit in memory:
/// every leaf within reach of a vertex may get an sdf, weight and colour leaf (points spread
/// over a kilometre at millimetre voxels would need terabytes).
void checkImportMemory(const ScanData& scan, const ImportParams& params)
{
    const double inv = 1.0 / params.voxelSize;
    std::vector<uint64_t> keys(scan.points.size());
    for (size_t i = 0; i < keys.size(); ++i) {
        const Eigen::Vector3d q = scan.points[i].cast<double>() * inv;
        keys[i] = leafKey(openvdb::Coord(int(std::floor(q.x() + 0.5)) >> kLeafLog2, int(std::floor(q.y() + 0.5)) >> kLeafLog2,
                                         int(std::floor(q.z() + 0.5)) >> kLeafLog2));
    }
    tbb::parallel_sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    const int rings = reachRings(float(params.truncation * inv), float(kSupportVoxels));
    const double ringLeaves = std::pow(2.0 * rings + 1.0, 3.0);
    const std::string advice = "use larger voxels (--voxel) or crop the scan";
    const std::string what = fmt::format("importing at {} m voxels ({} leaves of 8^3 voxels hold points)", params.voxelSize, keys.size());
    requireMemory(double(keys.size()) * ringLeaves * 8.0, what, advice);
    const size_t leaves = dilateLeafKeys(keys, rings).size();
    constexpr double kBytesPerLeaf = 512.0 * (4 + 4 + 12) + 3 * 200.0 + sizeof(LeafResult);
    requireMemory(double(leaves) * kBytesPerLeaf, fmt::format("importing at {} m voxels ({} leaves)", params.voxelSize, leaves), advice);
}

/// Step 3 of the header: fills @a scene's sdf, weight and (with @a withColor) colour trees.
void splatSamples(const std::vector<SurfaceSample>& samples, bool withColor, Scene& scene)
{
    const double inv = 1.0 / scene.voxelSize();
    const float trunc = float(scene.truncation() * inv);   // voxels
    const float radius = float(kSupportVoxels);            // voxels
    const openvdb::Vec3d o = scene.indexOrigin();
    const Eigen::Vector3d origin(o.x(), o.y(), o.z());

    // Bucket by leaf; (key, index) pairs are unique, so the order is the same for any thread count.
    std::vector<std::pair<uint64_t, uint32_t>> order(samples.size());
    std::vector<Splat> splats(samples.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 4096), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const Eigen::Vector3d q = (samples[i].position.cast<double>() - origin) * inv;
            const openvdb::Coord leaf(int(std::floor(q.x() + 0.5)) >> kLeafLog2, int(std::floor(q.y() + 0.5)) >> kLeafLog2,
                                      int(std::floor(q.z() + 0.5)) >> kLeafLog2);
            order[i] = {leafKey(leaf), uint32_t(i)};
            splats[i].local = (q - Eigen::Vector3d(leaf.x(), leaf.y(), leaf.z()) * kLeafDim).cast<float>();
        }
    });
    tbb::parallel_sort(order.begin(), order.end());
    {
        std::vector<Splat> sorted(samples.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, order.size(), 4096), [&](const tbb::blocked_range<size_t>& range) {
            for (size_t j = range.begin(); j < range.end(); ++j) {
                const SurfaceSample& s = samples[order[j].second];
                sorted[j] = makeSplat(splats[order[j].second].local, s.normal, s.color, trunc, radius);
            }
        });
        splats.swap(sorted);
    }
    std::vector<SourceLeaf> sources;
    for (size_t j = 0; j < order.size(); ++j) {
        if (sources.empty() || sources.back().key != order[j].first)
            sources.push_back({order[j].first, uint32_t(j), uint32_t(j)});
        sources.back().end = uint32_t(j + 1);
    }
    order = {};

    const int rings = reachRings(trunc, radius);
    std::vector<uint64_t> sourceKeys(sources.size());
    for (size_t i = 0; i < sources.size(); ++i) sourceKeys[i] = sources[i].key;
    const std::vector<uint64_t> targets = dilateLeafKeys(sourceKeys, rings);

    std::vector<LeafResult> results(targets.size());
    const float background = float(scene.truncation());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, targets.size(), 8), [&](const tbb::blocked_range<size_t>& range) {
        auto sums = std::make_unique<LeafSums>();
        for (size_t ti = range.begin(); ti < range.end(); ++ti) {
            const openvdb::Coord leaf = leafOfKey(targets[ti]);
            sums->clear();
            bool any = false;
            for (int dx = -rings; dx <= rings; ++dx)
                for (int dy = -rings; dy <= rings; ++dy)
                    for (int dz = -rings; dz <= rings; ++dz) {
                        const uint64_t key = leafKey(leaf.offsetBy(dx, dy, dz));
                        const auto src = std::lower_bound(sources.begin(), sources.end(), key,
                                                          [](const SourceLeaf& s, uint64_t k) { return s.key < k; });
                        if (src == sources.end() || src->key != key) continue;
                        const openvdb::Coord shift(dx * kLeafDim, dy * kLeafDim, dz * kLeafDim);
                        for (uint32_t j = src->begin; j < src->end; ++j)
                            any |= splatInto(splats[j], shift, trunc, radius, withColor, *sums);
                    }
            if (!any) continue;
            const openvdb::Coord origin(leaf.x() * kLeafDim, leaf.y() * kLeafDim, leaf.z() * kLeafDim);
            LeafResult& r = results[ti];
            r.sdf = std::make_unique<FloatLeaf>(origin, background, false);
            r.weight = std::make_unique<FloatLeaf>(origin, 0.0f, false);
            if (withColor) r.color = std::make_unique<ColorLeaf>(origin, openvdb::Vec3f(0.0f), false);
            for (int i = 0; i < LeafSums::kVoxels; ++i) {
                const double w = sums->w[size_t(i)];
                if (!(w > 0)) continue;
                const double sd = std::clamp(sums->d[size_t(i)] / w, -double(trunc), double(trunc)) * scene.voxelSize();
                r.sdf->setValueOn(openvdb::Index(i), float(sd));
                r.weight->setValueOn(openvdb::Index(i), float(w));
                if (withColor) {
                    const double* c = &sums->c[3 * size_t(i)];
                    r.color->setValueOn(openvdb::Index(i), openvdb::Vec3f(float(c[0] / w), float(c[1] / w), float(c[2] / w)));
                }
            }
        }
    });
    for (LeafResult& r : results) {
        if (!r.sdf) continue;
        scene.sdf->tree().addLeaf(r.sdf.release());
        scene.weight->tree().addLeaf(r.weight.release());
        if (r.color) scene.color->tree().addLeaf(r.color.release());
    }
}

/// Step 4 of the header: the majority id (> 0) of the samples nearest each voxel, or null when
/// @a present is false.
openvdb::Int32Grid::Ptr voteGrid(const std::vector<SurfaceSample>& samples, int32_t SurfaceSample::*id, bool present,
                                 const Scene& scene, const std::string& name)
{
    if (!present) return nullptr;
    std::vector<LabelVote> votes;
    const openvdb::math::Transform& xform = *scene.transform();
    for (const SurfaceSample& s : samples)
        if (s.*id > 0) {
            const openvdb::Vec3d p(s.position.x(), s.position.y(), s.position.z());
            votes.push_back({xform.worldToIndexCellCentered(p), s.*id});
        }
    return majorityVoteGrid(votes, scene.transform(), name);
}

void validate(const ScanData& scan, const ImportParams& p)
{
    if (!(p.voxelSize > 0 && std::isfinite(p.voxelSize)))
        throw InputError(fmt::format("voxel size {} m must be positive", p.voxelSize));
    const double voxels = p.truncation / p.voxelSize;
    if (!(voxels >= 1.0 - 1e-9 && voxels <= 12.0 + 1e-9))
        throw InputError(fmt::format("truncation {} m is {:.3g} voxels; it must be 1 to 12 voxels of {} m (the weights of "
                                     "farther voxels fall below float precision)",
                                     p.truncation, voxels, p.voxelSize));
    if (p.normalNeighbours < 3 || p.normalNeighbours > kMaxNormalNeighbours)
        throw InputError(fmt::format("normal neighbours ({}) must be 3 to {}", p.normalNeighbours, kMaxNormalNeighbours));
    if (p.viewpoint && !p.viewpoint->allFinite()) throw InputError("the viewpoint must be finite");
    const size_t n = scan.points.size();
    if (n == 0) throw InputError("the scan has no points");
    if (n > size_t(std::numeric_limits<int32_t>::max())) throw InputError(fmt::format("the scan has too many points ({})", n));
    const auto sameSize = [n](size_t size, const char* what) {
        if (size != 0 && size != n) throw InputError(fmt::format("the scan has {} points but {} {}", n, size, what));
    };
    sameSize(scan.normals.size(), "normals");
    sameSize(scan.colors.size(), "colours");
    sameSize(scan.labels.size(), "labels");
    sameSize(scan.instances.size(), "instances");
    for (size_t i = 0; i < n; ++i)
        if (!scan.points[i].allFinite()) throw InputError(fmt::format("point {} of the scan is not finite", i));
    for (size_t f = 0; f < scan.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k)
            if (scan.triangles[f][k] < 0 || size_t(scan.triangles[f][k]) >= n)
                throw InputError(
                    fmt::format("triangle {} refers to vertex {}; the scan has {} points", f, scan.triangles[f][k], n));
}

} // namespace

} // namespace internal

namespace internal {

namespace {

/// @a scene's voxel size, truncation and transform, with no voxels and no other grids.
Scene emptyLike(const Scene& scene)
{
    Scene blank = scene; // shares the transform
    blank.sdf = scene.sdf->copyWithNewTree();
    blank.weight = scene.weight->copyWithNewTree();
    blank.color = scene.color->copyWithNewTree();
    blank.label = blank.userLabel = blank.gtLabel = blank.gtInstance = blank.forestLabel = blank.segment = blank.labelSource = nullptr;
    blank.labelQ = nullptr;
    return blank;
}

/// Steps 1-4 of the header into @a scene, which is empty and sets the voxels.
void splatScan(const ScanData& scan, const ImportParams& params, Scene& scene)
{
    validate(scan, params);
    const openvdb::Vec3d o = scene.indexOrigin();
    const Eigen::Vector3f origin(float(o.x()), float(o.y()), float(o.z()));
    Eigen::Vector3f lo = scan.points[0], hi = scan.points[0];
    for (const Eigen::Vector3f& p : scan.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double reach = std::max((lo - origin).cwiseAbs().maxCoeff(), (hi - origin).cwiseAbs().maxCoeff());
    const double limit = double(kMaxLeafIndex) * kLeafDim * params.voxelSize;
    if (reach > limit)
        throw InputError(fmt::format("the scan reaches {:.1f} m from the grid's origin; at {} m voxels the grid ends at {:.1f} m",
                                     reach, params.voxelSize, limit));
    checkImportMemory(scan, params);
    const Eigen::Vector3f viewpoint = params.viewpoint ? params.viewpoint->cast<float>() : Eigen::Vector3f(0.5f * (lo + hi));

    const std::vector<Eigen::Vector3f> normals = vertexNormals(scan, viewpoint, params.normalNeighbours);
    const std::vector<SurfaceSample> samples = surfaceSamples(scan, normals, 0.5 * params.voxelSize);
    if (!scan.triangles.empty())
        spdlog::info("{} triangles sampled with {} points at most {} m apart", scan.triangles.size(),
                     samples.size() - scan.points.size(), 0.5 * params.voxelSize);
    splatSamples(samples, !scan.colors.empty(), scene);
    scene.gtLabel = voteGrid(samples, &SurfaceSample::label, !scan.labels.empty(), scene, "gt_label");
    scene.gtInstance = voteGrid(samples, &SurfaceSample::instance, !scan.instances.empty(), scene, "gt_instance");
}

/// Each voxel of @a from's sdf merged into @a into: sdf and colour their weight-weighted means,
/// weights summed. Topology first (serially), then leaf by leaf in parallel: each task writes
/// only the leaves at its own @a from leaf's origin.
void mergeObservations(Scene& into, const Scene& from)
{
    into.sdf->tree().topologyUnion(from.sdf->tree());
    into.weight->tree().topologyUnion(from.weight->tree());
    into.color->tree().topologyUnion(from.color->tree());
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(from.sdf->tree());
    leaves.foreach([&](const openvdb::FloatTree::LeafNodeType& sdfB, size_t) {
        const openvdb::Coord origin = sdfB.origin();
        const auto* weightB = from.weight->tree().probeConstLeaf(origin);
        const auto* colorB = from.color->tree().probeConstLeaf(origin);
        auto* sdfA = into.sdf->tree().probeLeaf(origin);
        auto* weightA = into.weight->tree().probeLeaf(origin);
        auto* colorA = into.color->tree().probeLeaf(origin);
        for (auto it = sdfB.cbeginValueOn(); it; ++it) {
            const openvdb::Index i = it.pos();
            const float wa = weightA->getValue(i), wb = weightB->getValue(i), w = wa + wb;
            sdfA->setValueOn(i, (wa * sdfA->getValue(i) + wb * *it) / w);
            weightA->setValueOn(i, w);
            if (!colorB || !colorB->isValueOn(i)) continue;
            const float wc = colorA->isValueOn(i) ? wa : 0.0f;
            colorA->setValueOn(i, (wc * colorA->getValue(i) + wb * colorB->getValue(i)) / (wc + wb));
        }
    });
}

/// @a into's ground-truth grid with @a from's values where it has none.
openvdb::Int32Grid::Ptr mergedGroundTruth(const openvdb::Int32Grid::Ptr& into, const openvdb::Int32Grid::Ptr& from)
{
    if (!from) return into;
    if (!into) return from;
    openvdb::Int32Grid::Ptr merged = from->deepCopy();
    openvdb::tools::compReplace(*merged, *into); // into's active values win
    merged->setName(into->getName());
    return merged;
}

} // namespace

} // namespace internal

Scene importScan(const ScanData& scan, const ImportParams& params)
{
    Scene scene(params.voxelSize, params.truncation);
    internal::splatScan(scan, params, scene);
    return scene;
}

void importScanInto(const ScanData& scan, ImportParams params, Scene& scene)
{
    using namespace internal;
    params.voxelSize = scene.voxelSize();
    params.truncation = scene.truncation();
    Scene staged = emptyLike(scene);
    splatScan(scan, params, staged);
    mergeObservations(scene, staged);
    scene.gtLabel = mergedGroundTruth(scene.gtLabel, staged.gtLabel);
    scene.gtInstance = mergedGroundTruth(scene.gtInstance, staged.gtInstance);
}

} // namespace vdbpaint
