#include "fields/sdf_grid.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <cmath>
#include <limits>

#include <openvdb/openvdb.h>
#include <openvdb/io/Stream.h>
#include <openvdb/math/Proximity.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/util/NullInterrupter.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/hash.hpp"
#include "core/parallel.hpp"
#include "fields/sdf_grid_impl.hpp"

namespace vgrade::fields {

namespace {

void ensure_openvdb_initialized() {
  static const bool done = [] {
    openvdb::initialize();
    return true;
  }();
  (void)done;
}

// Every face's vertex indices in range (a grid's nearest triangles index them directly).
std::shared_ptr<SdfGrid::Impl> make_impl(openvdb::FloatGrid::Ptr grid, const std::string& name,
                                         double h, double exterior_mm, double interior_mm,
                                         openvdb::Int32Grid::Ptr nearest = nullptr,
                                         const TriangleMesh* mesh = nullptr) {
  auto impl = std::make_shared<SdfGrid::Impl>();
  impl->grid = std::move(grid);
  impl->name = name;
  impl->voxel_mm = h;
  impl->exterior_band_mm = exterior_mm;
  impl->interior_band_mm = interior_mm;
  impl->active_voxels = impl->grid->activeVoxelCount();
  impl->memory_bytes = impl->grid->memUsage();
  if (nearest && mesh) {  // the mesh's faces are checked (check_faces)
    impl->nearest = std::move(nearest);
    impl->triangles.reserve(mesh->faces.size());
    const double s = 1.0 / h;
    for (const auto& f : mesh->faces) {
      std::array<openvdb::Vec3d, 3> t;
      for (int k = 0; k < 3; ++k) {
        const Vec3 v = mesh->vertices[f[static_cast<std::size_t>(k)]];
        t[static_cast<std::size_t>(k)] = openvdb::Vec3d(v.x * s, v.y * s, v.z * s);
      }
      impl->triangles.push_back(t);
    }
    // Per vertex its triangles (3 entries per triangle in all, whatever the valences).
    impl->corners = mesh->faces;
    impl->mesh_fingerprint = mesh_fingerprint(*mesh, kFnv1a64Offset);
    auto& start = impl->vertex_start;
    start.assign(mesh->vertices.size() + 1, 0);
    for (const auto& f : mesh->faces)
      for (auto v : f) ++start[v + 1];
    for (std::size_t v = 0; v < mesh->vertices.size(); ++v) start[v + 1] += start[v];
    impl->vertex_triangles.resize(3 * mesh->faces.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < mesh->faces.size(); ++t)
      for (auto v : mesh->faces[t]) impl->vertex_triangles[fill[v]++] = static_cast<std::uint32_t>(t);
    impl->memory_bytes += impl->nearest->memUsage() +
                          impl->triangles.size() * (sizeof(impl->triangles.front()) +
                                                    sizeof(impl->corners.front()) + 12) +
                          impl->vertex_start.size() * 4;
  }
  const openvdb::CoordBBox ab = impl->grid->evalActiveVoxelBoundingBox();
  if (!ab.empty()) {
    impl->active_bbox.extend({ab.min().x() * h, ab.min().y() * h, ab.min().z() * h});
    impl->active_bbox.extend({ab.max().x() * h, ab.max().y() * h, ab.max().z() * h});
  }
  return impl;
}

// Forwards OpenVDB's progress into the ProgressFn; once cancelled, stays cancelled.
class ProgressInterrupter : public openvdb::util::NullInterrupter {
 public:
  ProgressInterrupter(const ProgressFn& fn, std::string stage) : fn_(fn), stage_(std::move(stage)) {}
  bool wasInterrupted(int percent = -1) override {
    if (cancelled_.load(std::memory_order_relaxed)) return true;
    if (!fn_) return false;
    const double f = percent < 0 ? -1.0 : percent / 100.0;
    if (!fn_(stage_, f < 0 ? 0.0 : f)) cancelled_.store(true);
    return cancelled_.load();
  }
  bool cancelled() const { return cancelled_.load(); }

 private:
  const ProgressFn& fn_;
  std::string stage_;
  std::atomic<bool> cancelled_{false};
};

// Edge function of P against the directed edge A→B, computed from a canonical endpoint order so
// that the two triangles sharing an edge get exactly opposite values (consistent ray counts).
double edge_function(const std::array<double, 2>& a, const std::array<double, 2>& b,
                     const std::array<double, 2>& p) {
  const bool swap = (b[0] < a[0]) || (b[0] == a[0] && b[1] < a[1]);
  const auto& s = swap ? b : a;
  const auto& t = swap ? a : b;
  const double e = (t[0] - s[0]) * (p[1] - s[1]) - (t[1] - s[1]) * (p[0] - s[0]);
  return swap ? -e : e;
}

// Top-left tie rule for counter-clockwise triangles: a point on an edge belongs to exactly one
// of the two triangles sharing it.
bool owns_edge(const std::array<double, 2>& a, const std::array<double, 2>& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  return dy < 0 || (dy == 0 && dx < 0);
}

// Hits of axis-parallel rays (one per voxel column) with the mesh, in index space.
struct ColumnHits {
  int axis = 0;            // ray direction
  int b_axis = 1, c_axis = 2;
  int b0 = 0, c0 = 0, nb = 0, nc = 0;
  std::vector<std::vector<float>> hits;  // sorted ray parameters (index coordinate along axis)

  const std::vector<float>* column(int b, int c) const {
    const int ib = b - b0, ic = c - c0;
    if (ib < 0 || ic < 0 || ib >= nb || ic >= nc) return nullptr;
    return &hits[static_cast<std::size_t>(ic) * nb + ib];
  }
};

ColumnHits rasterize_rays(const std::vector<openvdb::Vec3d>& pts_index,
                          const std::vector<openvdb::Vec3I>& tris, int axis,
                          const openvdb::CoordBBox& range) {
  ColumnHits h;
  h.axis = axis;
  h.b_axis = (axis + 1) % 3;
  h.c_axis = (axis + 2) % 3;
  h.b0 = range.min()[h.b_axis];
  h.c0 = range.min()[h.c_axis];
  h.nb = range.max()[h.b_axis] - h.b0 + 1;
  h.nc = range.max()[h.c_axis] - h.c0 + 1;
  h.hits.assign(static_cast<std::size_t>(h.nb) * h.nc, {});
  for (const auto& t : tris) {
    std::array<std::array<double, 2>, 3> q;
    std::array<double, 3> a;
    for (int v = 0; v < 3; ++v) {
      const auto& p = pts_index[t[v]];
      q[v] = {p[h.b_axis], p[h.c_axis]};
      a[v] = p[axis];
    }
    double area2 = edge_function(q[0], q[1], q[2]);
    if (area2 == 0.0) continue;  // edge-on: its neighbours own the crossing
    if (area2 < 0) {
      std::swap(q[1], q[2]);
      std::swap(a[1], a[2]);
      area2 = -area2;
    }
    const int bmin = static_cast<int>(std::ceil(std::min({q[0][0], q[1][0], q[2][0]})));
    const int bmax = static_cast<int>(std::floor(std::max({q[0][0], q[1][0], q[2][0]})));
    const int cmin = static_cast<int>(std::ceil(std::min({q[0][1], q[1][1], q[2][1]})));
    const int cmax = static_cast<int>(std::floor(std::max({q[0][1], q[1][1], q[2][1]})));
    for (int c = std::max(cmin, h.c0); c <= std::min(cmax, h.c0 + h.nc - 1); ++c)
      for (int b = std::max(bmin, h.b0); b <= std::min(bmax, h.b0 + h.nb - 1); ++b) {
        const std::array<double, 2> p{double(b), double(c)};
        const double w0 = edge_function(q[1], q[2], p);
        const double w1 = edge_function(q[2], q[0], p);
        const double w2 = edge_function(q[0], q[1], p);
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        if (w0 == 0 && !owns_edge(q[1], q[2])) continue;
        if (w1 == 0 && !owns_edge(q[2], q[0])) continue;
        if (w2 == 0 && !owns_edge(q[0], q[1])) continue;
        const double s = w0 + w1 + w2;
        const double t_hit = (w0 * a[0] + w1 * a[1] + w2 * a[2]) / s;
        h.hits[static_cast<std::size_t>(c - h.c0) * h.nb + (b - h.b0)].push_back(
            static_cast<float>(t_hit));
      }
  }
  for (auto& col : h.hits) std::sort(col.begin(), col.end());
  return h;
}

// Number of the six half-rays from voxel `ijk` (index space) with odd crossing parity.
int inside_votes(const std::array<ColumnHits, 3>& rays, const openvdb::Coord& ijk) {
  int votes = 0;
  for (const auto& r : rays) {
    const auto* col = r.column(ijk[r.b_axis], ijk[r.c_axis]);
    if (!col) continue;
    const float t = static_cast<float>(ijk[r.axis]);
    const auto below = std::lower_bound(col->begin(), col->end(), t) - col->begin();
    const auto above = static_cast<std::ptrdiff_t>(col->size()) - below;
    votes += static_cast<int>(below & 1) + static_cast<int>(above & 1);
  }
  return votes;
}

}  // namespace

MeshTopologyReport analyze_topology(const TriangleMesh& mesh) {
  MeshTopologyReport r;
  r.triangles = mesh.faces.size();
  // One entry per directed edge: undirected key and direction bit; sorting groups an edge's uses.
  std::vector<std::uint64_t> edges;
  edges.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
      ++r.degenerate_faces;
      continue;
    }
    const Vec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    if (length(cross(b - a, c - a)) == 0.0) ++r.degenerate_faces;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t u = f[e], v = f[(e + 1) % 3];
      const std::uint64_t lo = std::min(u, v), hi = std::max(u, v);
      edges.push_back((lo << 33) | (hi << 1) | (u < v ? 1u : 0u));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    std::size_t forward = 0;
    while (j < edges.size() && (edges[j] >> 1) == (edges[i] >> 1)) forward += edges[j++] & 1u;
    const std::size_t uses = j - i;
    if (uses == 1) ++r.boundary_edges;
    else if (uses > 2) ++r.non_manifold_edges;
    else if (forward != 1) ++r.inconsistent_edges;
    i = j;
  }
  return r;
}

double surface_area_mm2(const TriangleMesh& mesh) {
  double a = 0.0;
  for (const auto& f : mesh.faces) {
    const Vec3 p = mesh.vertices[f[0]], q = mesh.vertices[f[1]], s = mesh.vertices[f[2]];
    a += 0.5 * length(cross(q - p, s - p));
  }
  return a;
}

// ---------------------------------------------------------------------------------------------

SdfGrid::SdfGrid(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

const SdfGrid::Impl& SdfGrid::impl() const {
  if (!impl_) throw InternalError("SdfGrid: empty handle");
  return *impl_;
}
const std::string& SdfGrid::name() const { return impl().name; }
double SdfGrid::voxel_mm() const { return impl().voxel_mm; }
double SdfGrid::exterior_band_mm() const { return impl().exterior_band_mm; }
double SdfGrid::interior_band_mm() const { return impl().interior_band_mm; }
BBox3 SdfGrid::active_bbox() const { return impl().active_bbox; }
std::uint64_t SdfGrid::active_voxels() const { return impl().active_voxels; }
std::uint64_t SdfGrid::memory_bytes() const { return impl().memory_bytes; }

double SdfGrid::sample(Vec3 p) const {
  Accessor a(*this);
  return a.sample(p);
}

void SdfGrid::sample(std::span<const Vec3> pts, std::span<double> out) const {
  if (out.size() != pts.size()) throw InternalError("SdfGrid::sample: size mismatch");
  for_each_range(pts.size(), [&](std::size_t b, std::size_t e) {
    Accessor a(*this);
    a.sample(pts.subspan(b, e - b), out.subspan(b, e - b));
  }, auto_policy(pts.size(), 4096), 4096);
}

bool SdfGrid::has_nearest_triangles() const { return impl().nearest != nullptr; }

double SdfGrid::sample_uncached(Vec3 p) const {
  const Impl& im = impl();
  openvdb::FloatGrid::ConstAccessor acc = im.grid->getConstAccessor();
  const openvdb::Vec3d ijk = im.grid->transform().worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  return openvdb::tools::BoxSampler::sample(acc, ijk);
}

struct SdfGrid::Accessor::State {
  explicit State(const Impl& im)
      : reader(im.grid->tree()), inv_voxel(1.0 / im.voxel_mm), voxel(im.voxel_mm), impl(&im) {
    if (im.nearest) nearest.emplace(im.nearest->tree());
  }
  CachedTrilinear reader;
  double inv_voxel;
  double voxel;
  const Impl* impl;
  std::optional<openvdb::Int32Grid::ConstAccessor> nearest;
};

SdfGrid::Accessor::Accessor(const SdfGrid& grid) : state_(std::make_unique<State>(grid.impl())) {}
SdfGrid::Accessor::~Accessor() = default;
SdfGrid::Accessor::Accessor(Accessor&&) noexcept = default;
SdfGrid::Accessor& SdfGrid::Accessor::operator=(Accessor&&) noexcept = default;

double SdfGrid::Accessor::sample(Vec3 p) {
  const double s = state_->inv_voxel;
  return state_->reader.sample(p.x * s, p.y * s, p.z * s);
}

void SdfGrid::Accessor::sample(std::span<const Vec3> pts, std::span<double> out) {
  const double s = state_->inv_voxel;
  const std::size_t n = std::min(pts.size(), out.size());
  for (std::size_t i = 0; i < n; ++i)
    out[i] = state_->reader.sample(pts[i].x * s, pts[i].y * s, pts[i].z * s);
}

double SdfGrid::Accessor::distance(Vec3 p) {
  State& st = *state_;
  const double s = st.inv_voxel;
  const openvdb::Vec3d q(p.x * s, p.y * s, p.z * s);
  const double phi = st.reader.sample(q[0], q[1], q[2]);
  if (!st.nearest) return phi;
  const Impl& im = *st.impl;
  // The nearest triangles of the 8 voxel centres around q: usually q's own nearest is one of
  // them or around one of them (the walk below). The result is never below the true distance,
  // and at most the distance to a corner's nearest triangle, d(corner) + |q − corner|.
  const openvdb::Coord c0 = openvdb::Coord::floor(q);
  std::array<openvdb::Int32, 8> ids{};
  std::size_t n = 0;
  const auto count = static_cast<openvdb::Int32>(im.triangles.size());
  for (int k = 0; k < 8; ++k) {
    const openvdb::Coord c = c0.offsetBy(k >> 2, (k >> 1) & 1, k & 1);
    openvdb::Int32 id = 0;
    if (!st.nearest->probeValue(c, id) || id < 0 || id >= count) return phi;
    if (std::find(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(n), id) ==
        ids.begin() + static_cast<std::ptrdiff_t>(n))
      ids[n++] = id;
  }
  // The best triangle so far (ties to the lower index), and whether q's nearest point on it
  // lies inside it, off its edges.
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t best_id = 0;
  bool interior = false;
  const auto consider = [&](std::uint32_t id) {
    const auto& t = im.triangles[id];
    openvdb::Vec3d uvw;
    const openvdb::Vec3d cp = openvdb::math::closestPointOnTriangleToPoint(t[0], t[1], t[2], q, uvw);
    const double d2 = (cp - q).lengthSqr();
    if (d2 < best || (d2 == best && id < best_id)) {
      best = d2;
      best_id = id;
      interior = uvw[0] > 1e-9 && uvw[1] > 1e-9 && uvw[2] > 1e-9;
    }
  };
  for (std::size_t k = 0; k < n; ++k) consider(static_cast<std::uint32_t>(ids[k]));
  if (!std::isfinite(best)) return phi;  // degenerate candidates only
  // Walk to a nearer triangle around the best one's corners while there is one (the voxel
  // centres' nearest triangles can miss q's own by a few triangles on a fine mesh).
  for (int step = 0; step < 16 && !interior; ++step) {
    const std::uint32_t from = best_id;
    for (const std::uint32_t v : im.corners[from])
      for (std::uint32_t k = im.vertex_start[v]; k < im.vertex_start[v + 1]; ++k)
        if (im.vertex_triangles[k] != from) consider(im.vertex_triangles[k]);
    if (best_id == from) break;
  }
  const double d = std::sqrt(best) * st.voxel;
  return phi < 0.0 ? -std::min(d, im.interior_band_mm) : std::min(d, im.exterior_band_mm);
}

void SdfGrid::Accessor::distance(std::span<const Vec3> pts, std::span<double> out) {
  const std::size_t n = std::min(pts.size(), out.size());
  if (!state_->nearest) return sample(pts.first(n), out.first(n));
  for (std::size_t i = 0; i < n; ++i) out[i] = distance(pts[i]);
}

Vec3 SdfGrid::Accessor::gradient(Vec3 p) {
  const double h = 0.5 * state_->voxel;
  const double inv = 1.0 / (2.0 * h);
  return {(sample({p.x + h, p.y, p.z}) - sample({p.x - h, p.y, p.z})) * inv,
          (sample({p.x, p.y + h, p.z}) - sample({p.x, p.y - h, p.z})) * inv,
          (sample({p.x, p.y, p.z + h}) - sample({p.x, p.y, p.z - h})) * inv};
}

// ---------------------------------------------------------------------------------------------

SdfGrid build_sdf(const TriangleMesh& mesh, const SdfSettings& settings, const std::string& name,
                  SdfBuildReport* report_out, const ProgressFn& progress,
                  const VoxelBudget& budget) {
  const auto t0 = std::chrono::steady_clock::now();
  SdfBuildReport report;
  report.mesh = name;
  report.voxel_mm = settings.voxel_mm;
  if (!(settings.voxel_mm > 0.0) || !std::isfinite(settings.voxel_mm))
    throw InputError("", name, "voxel_mm must be a positive number (got " +
                                   std::to_string(settings.voxel_mm) + ")");
  if (!(settings.exterior_band_voxels >= 1.0) || !(settings.interior_band_voxels >= 1.0) ||
      !std::isfinite(settings.exterior_band_voxels) ||
      !std::isfinite(settings.interior_band_voxels))
    throw InputError("", name, "SDF band widths must be at least 1 voxel");
  if (mesh.empty()) throw InputError("", name, "mesh has no triangles; cannot build an SDF");
  check_faces(mesh, "", name);

  report.topology = analyze_topology(mesh);
  const bool closed = report.topology.closed();
  const double area = surface_area_mm2(mesh);
  const BBox3 box = mesh.bbox();
  const bool fill = settings.fill_interior && closed;
  if (settings.fill_interior && !closed)
    report.warnings.push_back("fill_interior ignored for open or broken mesh '" + name +
                              "': interior distances clamp at the band");
  const double ext_vox = settings.exterior_band_voxels;
  const double int_vox = closed ? settings.interior_band_voxels
                                : std::max(settings.exterior_band_voxels,
                                           settings.interior_band_voxels);
  const VoxelEstimate est = estimate_sdf_cost(area, box, settings.voxel_mm, closed ? ext_vox : int_vox,
                                              int_vox, fill);
  report.estimated_voxels = est.voxels;
  // Nearest triangles: an Int32 per voxel (OpenVDB's index grid, about as many voxels as the
  // band) and per triangle its corners in double precision, indices and vertex lists.
  const std::uint64_t bytes =
      settings.exact_distances ? 2 * est.bytes + 100 * static_cast<std::uint64_t>(mesh.faces.size())
                               : est.bytes;
  if (est.voxels > budget.max_voxels || bytes > budget.max_bytes) {
    const double fit = voxel_size_that_fits(area, box, closed ? ext_vox : int_vox, int_vox, fill,
                                            budget.max_voxels);
    throw InputError("", name,
                     "SDF of mesh '" + name + "' at voxel_mm " + std::to_string(settings.voxel_mm) +
                         " needs about " + std::to_string(est.voxels) + " voxels (" +
                         std::to_string(bytes >> 20) + " MiB), over the budget of " +
                         std::to_string(budget.max_voxels) + " voxels; try voxel_mm " +
                         std::to_string(fit) + " or larger");
  }

  ensure_openvdb_initialized();
  const double h = settings.voxel_mm;
  auto xform = openvdb::math::Transform::createLinearTransform(h);
  std::vector<openvdb::Vec3s> pts;
  pts.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices)
    pts.emplace_back(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z));
  std::vector<openvdb::Vec3I> tris;
  tris.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) tris.emplace_back(f[0], f[1], f[2]);
  // Index-space points as OpenVDB's meshToSignedDistanceField makes them, then its
  // meshToVolume, which can also return each voxel's nearest triangle.
  std::vector<openvdb::Vec3s> index_pts(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    index_pts[i] = openvdb::Vec3s(xform->worldToIndex(openvdb::Vec3d(pts[i])));
  const openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(
      index_pts, tris);
  openvdb::Int32Grid::Ptr nearest =
      settings.exact_distances ? openvdb::Int32Grid::create() : openvdb::Int32Grid::Ptr();

  ProgressInterrupter interrupter(progress, "sdf " + name);
  openvdb::FloatGrid::Ptr grid;
  if (closed) {
    report.sign = SignMethod::FloodFill;
    const float in_band = fill ? std::numeric_limits<float>::max() : static_cast<float>(int_vox);
    grid = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
        interrupter, adapter, *xform, static_cast<float>(ext_vox), in_band, 0, nearest.get());
    report.exterior_band_mm = ext_vox * h;
    report.interior_band_mm = fill ? std::numeric_limits<double>::infinity() : int_vox * h;
    report.interior_filled = fill;
  } else {
    report.sign = SignMethod::RayVote;
    const float band = static_cast<float>(int_vox);
    grid = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
        interrupter, adapter, *xform, band, band, openvdb::tools::UNSIGNED_DISTANCE_FIELD,
        nearest.get());
    if (interrupter.cancelled()) throw Cancelled("distance grid of " + name);
    // Sign every active voxel by the majority of six half-ray parities (±x, ±y, ±z) through
    // the voxel centre; a hole spoils few of the six rays, so the vote survives it.
    std::vector<openvdb::Vec3d> pts_index;
    pts_index.reserve(mesh.vertices.size());
    for (const Vec3& v : mesh.vertices) pts_index.emplace_back(v.x / h, v.y / h, v.z / h);
    const openvdb::CoordBBox range = grid->evalActiveVoxelBoundingBox();
    std::array<ColumnHits, 3> rays;
    for_each_index(3, [&](std::size_t a) {
      rays[a] = rasterize_rays(pts_index, tris, static_cast<int>(a), range);
    });
    std::vector<openvdb::FloatTree::LeafNodeType*> leaves;
    leaves.reserve(grid->tree().leafCount());
    for (auto it = grid->tree().beginLeaf(); it; ++it) leaves.push_back(it.getLeaf());
    std::vector<std::size_t> ties(leaves.size(), 0);
    for_each_index(leaves.size(), [&](std::size_t li) {
      auto* leaf = leaves[li];
      for (auto it = leaf->beginValueOn(); it; ++it) {
        const int votes = inside_votes(rays, it.getCoord());
        if (votes == 3) ++ties[li];
        if (votes > 3) it.setValue(-std::fabs(*it));
      }
    }, ExecutionPolicy::Par, 16);
    std::size_t tie_count = 0;
    for (auto t : ties) tie_count += t;
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::tools::signedFloodFill(grid->tree());
    report.exterior_band_mm = int_vox * h;
    report.interior_band_mm = int_vox * h;
    report.warnings.push_back(
        "mesh '" + name + "' is not closed (" + std::to_string(report.topology.boundary_edges) +
        " boundary, " + std::to_string(report.topology.non_manifold_edges) + " non-manifold, " +
        std::to_string(report.topology.inconsistent_edges) +
        " inconsistently oriented edges): sign taken from a 6-ray parity vote" +
        (tie_count ? " (" + std::to_string(tie_count) + " tied voxels set outside)" : ""));
  }
  if (interrupter.cancelled()) throw Cancelled("distance grid of " + name);
  if (!grid) throw InternalError("meshToVolume returned no grid for " + name);
  grid->setName(name);

  auto impl = make_impl(grid, name, h, report.exterior_band_mm, report.interior_band_mm,
                        nearest, &mesh);
  report.active_voxels = impl->active_voxels;
  report.memory_bytes = impl->memory_bytes;
  report.exact_distances = impl->nearest != nullptr;
  report.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report_out) *report_out = std::move(report);
  return SdfGrid(std::move(impl));
}

// ---------------------------------------------------------------------------------------------
// Grid files (a cache between runs). The report travels as grid metadata.

namespace {

// 2: the nearest-triangle grid travels with the distances (exact_distances).
constexpr const char* kFormat = "vgrade-sdf-2";


}  // namespace

void write_sdf_file(const SdfGrid& grid, const SdfBuildReport& report,
                    const std::filesystem::path& path) {
  ensure_openvdb_initialized();
  // A shallow copy shares the (immutable) tree; the metadata goes on the copy only.
  openvdb::FloatGrid::Ptr copy = grid.impl().grid->copy();
  copy->insertMeta("vgrade_format", openvdb::StringMetadata(kFormat));
  copy->insertMeta("vgrade_mesh", openvdb::StringMetadata(report.mesh));
  copy->insertMeta("vgrade_voxel_mm", openvdb::DoubleMetadata(grid.voxel_mm()));
  copy->insertMeta("vgrade_exterior_band_mm", openvdb::DoubleMetadata(report.exterior_band_mm));
  copy->insertMeta("vgrade_interior_band_mm", openvdb::DoubleMetadata(report.interior_band_mm));
  copy->insertMeta("vgrade_sign", openvdb::Int32Metadata(static_cast<int>(report.sign)));
  copy->insertMeta("vgrade_interior_filled", openvdb::BoolMetadata(report.interior_filled));
  const MeshTopologyReport& t = report.topology;
  for (const auto& [key, value] :
       {std::pair{"vgrade_triangles", t.triangles}, {"vgrade_degenerate_faces", t.degenerate_faces},
        {"vgrade_boundary_edges", t.boundary_edges},
        {"vgrade_non_manifold_edges", t.non_manifold_edges},
        {"vgrade_inconsistent_edges", t.inconsistent_edges},
        {"vgrade_estimated_voxels", static_cast<std::size_t>(report.estimated_voxels)}})
    copy->insertMeta(key, openvdb::Int64Metadata(static_cast<openvdb::Int64>(value)));
  std::string warnings;
  for (const std::string& w : report.warnings) warnings += w + '\n';
  copy->insertMeta("vgrade_warnings", openvdb::StringMetadata(warnings));

  // The file: a line "vgrade-sdf-2 <payload bytes> <FNV-1a of the payload>", then the grid as
  // an OpenVDB stream. The header lets a reader reject a truncated, spoiled or foreign file
  // before OpenVDB parses it (OpenVDB can take minutes on a truncated stream).
  openvdb::GridCPtrVec grids{copy};
  if (grid.impl().nearest) {
    openvdb::Int32Grid::Ptr nearest = grid.impl().nearest->copy();
    nearest->setName("nearest_triangle");
    nearest->insertMeta("vgrade_mesh_fingerprint",
                        openvdb::StringMetadata(hex64(grid.impl().mesh_fingerprint)));
    grids.push_back(nearest);
  }
  std::ostringstream payload_stream(std::ios::binary);
  try {
    openvdb::io::Stream(payload_stream).write(grids);
  } catch (const std::exception& e) {
    throw InputError(path.string(), "", std::string("cannot encode the grid: ") + e.what());
  }
  const std::string payload = payload_stream.str();
  const std::string header = std::string(kFormat) + " " + std::to_string(payload.size()) + " " +
                             std::to_string(fnv1a64(payload)) + "\n";

  // Concurrent runs (cluster tasks sharing a grid cache) may write the same grid: each writes
  // its own temporary, and the last rename wins with a complete file.
  AtomicFile out(path, true);
  out.stream() << header << payload;
  out.commit();
}

std::string openvdb_version() { return openvdb::getLibraryVersionString(); }

std::optional<SdfGrid> read_sdf_file(const std::filesystem::path& path, SdfBuildReport* report,
                                     const TriangleMesh* mesh) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  ensure_openvdb_initialized();
  try {
    std::ifstream in(path, std::ios::binary);
    std::string format;
    std::size_t size = 0;
    std::uint64_t hash = 0;
    if (!(in >> format >> size >> hash) || format != kFormat || in.get() != '\n')
      return std::nullopt;
    const auto file_size = std::filesystem::file_size(path, ec);
    if (ec || file_size != static_cast<std::uintmax_t>(in.tellg()) + size) return std::nullopt;
    std::string payload(size, '\0');
    if (!in.read(payload.data(), static_cast<std::streamsize>(size)) || fnv1a64(payload) != hash)
      return std::nullopt;
    std::istringstream payload_stream(payload, std::ios::binary);
    openvdb::io::Stream stream(payload_stream);
    openvdb::GridPtrVecPtr grids = stream.getGrids();
    if (!grids || grids->empty() || grids->size() > 2) return std::nullopt;
    openvdb::FloatGrid::Ptr grid = openvdb::gridPtrCast<openvdb::FloatGrid>(grids->front());
    if (!grid || grid->metaValue<std::string>("vgrade_format") != kFormat) return std::nullopt;
    // The nearest triangles index the mesh the grid was built from: only with that mesh.
    openvdb::Int32Grid::Ptr nearest;
    if (grids->size() == 2) {
      nearest = openvdb::gridPtrCast<openvdb::Int32Grid>(grids->back());
      if (!nearest || !mesh ||
          nearest->metaValue<std::string>("vgrade_mesh_fingerprint") !=
              hex64(mesh_fingerprint(*mesh, kFnv1a64Offset)))
        return std::nullopt;
      check_faces(*mesh, "", grid->getName());  // throws: caught below, no grid
    }
    SdfBuildReport r;
    r.mesh = grid->metaValue<std::string>("vgrade_mesh");
    r.voxel_mm = grid->metaValue<double>("vgrade_voxel_mm");
    r.exterior_band_mm = grid->metaValue<double>("vgrade_exterior_band_mm");
    r.interior_band_mm = grid->metaValue<double>("vgrade_interior_band_mm");
    const int sign = grid->metaValue<openvdb::Int32>("vgrade_sign");
    if (sign != static_cast<int>(SignMethod::FloodFill) &&
        sign != static_cast<int>(SignMethod::RayVote))
      return std::nullopt;
    r.sign = static_cast<SignMethod>(sign);
    r.interior_filled = grid->metaValue<bool>("vgrade_interior_filled");
    auto count = [&](const char* key) {
      return static_cast<std::size_t>(std::max<openvdb::Int64>(0, grid->metaValue<openvdb::Int64>(key)));
    };
    r.topology.triangles = count("vgrade_triangles");
    r.topology.degenerate_faces = count("vgrade_degenerate_faces");
    r.topology.boundary_edges = count("vgrade_boundary_edges");
    r.topology.non_manifold_edges = count("vgrade_non_manifold_edges");
    r.topology.inconsistent_edges = count("vgrade_inconsistent_edges");
    r.estimated_voxels = count("vgrade_estimated_voxels");
    const std::string warnings = grid->metaValue<std::string>("vgrade_warnings");
    for (std::size_t b = 0, e; b < warnings.size(); b = e + 1) {
      e = warnings.find('\n', b);
      if (e == std::string::npos) e = warnings.size();
      r.warnings.push_back(warnings.substr(b, e - b));
    }
    // The grid as written, with a uniform voxel of the recorded size.
    const openvdb::Vec3d vs = grid->voxelSize();
    if (!(r.voxel_mm > 0.0) || vs[0] != r.voxel_mm || vs[1] != r.voxel_mm || vs[2] != r.voxel_mm)
      return std::nullopt;
    auto impl = make_impl(grid, grid->getName(), r.voxel_mm, r.exterior_band_mm,
                          r.interior_band_mm, nearest, mesh);
    r.active_voxels = impl->active_voxels;
    r.memory_bytes = impl->memory_bytes;
    r.exact_distances = impl->nearest != nullptr;
    if (report) *report = std::move(r);
    return SdfGrid(std::move(impl));
  } catch (...) {
    return std::nullopt;  // unreadable or foreign: the caller builds the grid
  }
}

}  // namespace vgrade::fields
