#pragma once
/// \file sdf_grid.hpp
/// A mesh turned into a narrow-band signed-distance grid (OpenVDB FloatGrid behind an opaque
/// handle; no OpenVDB headers here). Distances are millimetres in the job frame, negative
/// inside, positive outside.
///
/// Outside the stored band a sample returns ±background: |d| is clamped to the band width
/// (exterior band on the outside, interior band on the inside, in mm), the sign stays correct.
///
/// Two readings: `sample` interpolates trilinearly between voxel centres (its error grows
/// with the voxel where the distance has a kink: at edges, corners and medial surfaces);
/// `distance` (with SdfSettings::exact_distances, the default) is the exact distance to the
/// nearest of the triangles nearest the 8 voxel centres around the point (walking on to nearer
/// triangles around the corners of the edge or corner its nearest point is on, while it is on
/// one), signed by the trilinear value. Near Benchy's hull at 0.4 mm voxels: 95 % of points exact, 99 % within
/// 0.01 mm; trilinear is more than 0.05 mm off at 11 % (tests/fields/test_sdf_grid.cpp).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "fields/field_spec.hpp"
#include "fields/voxel_budget.hpp"

namespace vgrade::fields {

/// How the inside/outside sign was obtained.
enum class SignMethod {
  FloodFill,  ///< closed mesh: OpenVDB's own exterior flood fill (meshToVolume)
  RayVote,    ///< open or broken mesh: unsigned distance, sign by a vote of 6 axis-ray parities
};

/// Defects counted from the faces (welded vertex indices), and what was done about them.
struct MeshTopologyReport {
  std::size_t triangles = 0;
  std::size_t degenerate_faces = 0;       ///< repeated vertex index or zero area
  std::size_t boundary_edges = 0;         ///< edges used by one face (holes)
  std::size_t non_manifold_edges = 0;     ///< edges used by more than two faces
  std::size_t inconsistent_edges = 0;     ///< edges two faces traverse in the same direction
  bool closed() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && inconsistent_edges == 0;
  }
};

/// What build_sdf did.
struct SdfBuildReport {
  std::string mesh;  ///< the name given to build_sdf
  MeshTopologyReport topology;
  SignMethod sign = SignMethod::FloodFill;
  double voxel_mm = 0.0;
  double exterior_band_mm = 0.0;  ///< |d| clamp outside
  double interior_band_mm = 0.0;  ///< |d| clamp inside (large when the interior is filled)
  bool interior_filled = false;
  bool exact_distances = false;  ///< the grid keeps each voxel's nearest triangle
  std::uint64_t estimated_voxels = 0;
  std::uint64_t active_voxels = 0;
  std::uint64_t memory_bytes = 0;
  double build_seconds = 0.0;
  std::vector<std::string> warnings;  ///< user-facing, each names what and how many
};

/// Counts boundary, non-manifold, inconsistently oriented edges and degenerate faces.
MeshTopologyReport analyze_topology(const TriangleMesh& mesh);

/// Surface area of the mesh in mm².
double surface_area_mm2(const TriangleMesh& mesh);

/// An immutable signed-distance grid. Cheap to copy (shared, read-only grid).
class SdfGrid {
 public:
  struct Impl;  ///< defined in fields/sdf_grid_impl.hpp (includes OpenVDB)

  SdfGrid() = default;
  explicit SdfGrid(std::shared_ptr<const Impl> impl);

  bool valid() const { return impl_ != nullptr; }
  const std::string& name() const;
  double voxel_mm() const;
  double exterior_band_mm() const;  ///< background value outside (mm)
  double interior_band_mm() const;  ///< |background| inside (mm)
  BBox3 active_bbox() const;        ///< world bbox of active voxels (mm, voxel centres)
  std::uint64_t active_voxels() const;
  std::uint64_t memory_bytes() const;

  /// Trilinear signed distance at `p` (mm, job frame). Convenience: builds a fresh accessor on
  /// every call, thread-safe but slow; use an Accessor or the batch call in loops.
  double sample(Vec3 p) const;
  /// Batch: out[i] = φ(pts[i]); parallel over chunks, one accessor per chunk.
  void sample(std::span<const Vec3> pts, std::span<double> out) const;
  /// True when the grid keeps each voxel's nearest triangle (so `distance` is exact).
  bool has_nearest_triangles() const;

  /// Per-task cached reader: reuses the OpenVDB accessor and the last leaf touched, so points
  /// near each other are cheap. Not thread-safe; one per task. The SdfGrid must outlive it.
  class Accessor {
   public:
    explicit Accessor(const SdfGrid& grid);
    ~Accessor();
    Accessor(Accessor&&) noexcept;
    Accessor& operator=(Accessor&&) noexcept;
    /// Trilinear φ at `p` (mm).
    double sample(Vec3 p);
    void sample(std::span<const Vec3> pts, std::span<double> out);
    /// The signed distance at `p` (mm): the exact distance to the nearest of the 8 corner
    /// voxels' nearest triangles, with the sign of φ, clamped at the band; φ itself where the
    /// grid keeps no triangles or a corner lies outside the band.
    double distance(Vec3 p);
    void distance(std::span<const Vec3> pts, std::span<double> out);
    /// ∇φ by central differences of the trilinear field over one voxel (1/mm · mm = unitless).
    Vec3 gradient(Vec3 p);

    struct State;

   private:
    std::unique_ptr<State> state_;
  };
  Accessor accessor() const { return Accessor(*this); }

  /// Reference sampler: a fresh OpenVDB accessor and BoxSampler per call (the uncached
  /// baseline for benchmarks and a cross-check for the fast path in tests).
  double sample_uncached(Vec3 p) const;

  const Impl& impl() const;

 private:
  std::shared_ptr<const Impl> impl_;
};

/// Converts `mesh` (job frame, mm) into a signed-distance grid named `name`.
///
/// Checks `budget` before allocating: an estimate over the budget throws InputError naming the
/// mesh and suggesting a voxel_mm that fits. Closed meshes use OpenVDB's meshToVolume sign;
/// open or broken ones (see MeshTopologyReport) get an unsigned distance signed by a vote of
/// six axis-ray parities per voxel, then a signed flood fill of the tiles; `report` says which.
/// `fill_interior` stores distances through the whole interior (closed meshes only).
/// `progress` may cancel; cancellation throws Cancelled.
SdfGrid build_sdf(const TriangleMesh& mesh, const SdfSettings& settings, const std::string& name,
                  SdfBuildReport* report = nullptr, const ProgressFn& progress = {},
                  const VoxelBudget& budget = {});

/// Writes `grid` and its build report to a grid file at `path`: a one-line header (format tag,
/// payload size, FNV-1a hash) and the grid as an OpenVDB stream with the report as metadata,
/// followed by its nearest-triangle grid when it has one.
/// Written through a temporary name in the same folder and renamed, so a reader never sees
/// half a file. Throws InputError naming the path when it cannot be written.
void write_sdf_file(const SdfGrid& grid, const SdfBuildReport& report,
                    const std::filesystem::path& path);

/// Reads what write_sdf_file wrote: the same grid (bit for bit) and report (build_seconds 0).
/// A grid kept with its nearest triangles needs the mesh it was built from (`mesh`, the same
/// faces in the same order; the caller's key guarantees that). Any failure (missing,
/// truncated, spoiled, another format, nearest triangles but no mesh or another mesh)
/// is nullopt, never an error: the caller builds the grid instead. The header is checked
/// before OpenVDB parses anything.
std::optional<SdfGrid> read_sdf_file(const std::filesystem::path& path, SdfBuildReport* report,
                                     const TriangleMesh* mesh = nullptr);

/// Writes `grids` (name, grid) as OpenVDB level sets into one `.vdb` file at `path`, through a
/// temporary name in the same folder and renamed. Throws InputError naming the path.
void write_vdb_file(const std::vector<std::pair<std::string, SdfGrid>>& grids,
                    const std::filesystem::path& path);

/// The OpenVDB library version ("10.0.1"), for keys of files it wrote.
std::string openvdb_version();

}  // namespace vgrade::fields
