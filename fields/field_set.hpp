#pragma once
/// \file field_set.hpp
/// Channels compiled into sampleable field stacks over shared signed-distance grids.
///
/// Semantics (all positions mm in the job frame, d = signed distance, negative inside):
///
/// Each field at a point yields a value v and a weight w in [0, 1]; it *contributes* when w > 0.
/// - Region: v = value; w = 1 for d <= -blend/2, 0 for d >= +blend/2, and in between
///   shape((blend/2 - d) / blend) with shape = the field's Continuity. blend_mm = 0: w = 1 for
///   d <= 0, else 0 (the surface counts as inside). Without a blend and with PlanarSections
///   for its part, w = 1 inside the part's exact section on the layer's plane, else 0.
/// - With PlanarSections for its part, a ramp's or a blended region's d is the grid's |d|,
///   negative inside the part's exact section and positive outside, so a ramp that starts or
///   stops at the surface (clamp off, d_from or d_to 0) jumps exactly at the section's boundary
///   (reported by section_crossings) and agrees with the part's section regions.
/// - Ramp: t = (d - d_from) / (d_to - d_from); v = value_from + shape(t)·(value_to - value_from),
///   w = 1 for t in [0, 1]; outside, t is clamped to [0, 1] when `clamp`, else w = 0.
///   d_from == d_to is a step (t = 0 below, 1 at or above). An empty mesh = the build part.
/// - Expression: v = formula, w = 1 everywhere. Variables: x, y, z (mm), layer (index),
///   d (distance to the build part), d_<part> (distance to a part; characters other than
///   [A-Za-z0-9_] in the part name become '_'), the field's constants; functions: muParser's
///   built-ins (sin, sqrt, min, max, ...) plus clamp(v, lo, hi) and smoothstep(e0, e1, x).
///   A non-finite result does not contribute (w = 0).
/// - Volume: trilinear in the .vdb float grid (job point mapped by spec.transform⁻¹, then the
///   grid's own world→index transform); w = 1 inside the active voxel bounding box (index
///   space, voxel centres inclusive), else 0.
/// - Image: the box origin + s·width·û + t·height·v̂ + r·depth·n̂, (s, t, r) in [0, 1]³;
///   bilinear over pixel centres (edge pixels clamp), gray g in [0, 1] (8-bit),
///   v = value_black + g·(value_white - value_black); w = 1 inside the box, else 0.
///   t = 0 is the image's bottom row.
/// shape: Linear t, Smoothstep 3t²-2t³ (C1), Smootherstep 6t⁵-15t⁴+10t³ (C2).
///
/// Resolve over fields f1 (highest priority) .. fn with nominal N; where none contributes the
/// result is N for every rule.
/// - FirstWins: painter's order, a = N, then for i = n..1: a = a + w_i·(v_i - a) (a = v_i
///   exactly when w_i = 1). A field with w = 1 hides everything below it (lower fields are then
///   not evaluated); a soft edge blends over what lies below.
/// - Max / Min: max / min over contributing fields of e_i = N + w_i·(v_i - N).
/// - Average: (Σ w_i v_i + max(0, 1 - Σ w_i)·N) / max(1, Σ w_i) (weighted mean, N fills the
///   missing weight below 1).
/// - Add: N + Σ w_i·v_i (fields are offsets).
/// - Multiply: N · Π (1 + w_i·(v_i - 1)) (fields are factors).
///
/// Distances are clamped at the band (see sdf_grid.hpp). build_field_set widens a mesh's band
/// so that every ramp range and region blend on it lies inside the band; distances used in
/// expressions get the SdfSettings band only.

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "fields/field_spec.hpp"
#include "fields/sdf_grid.hpp"
#include "fields/voxel_budget.hpp"

namespace vgrade::fields {

/// Exact cross-sections of parts on a stack of planar layers, cut by the slicer at the planes
/// the grader samples. A region field without a blend on such a part is evaluated from them
/// (point in polygon) instead of a distance grid, and its boundary is found exactly; a part
/// whose every use is such a region gets no grid at all. Samples on layer i must then lie on
/// plane i (z = plane_z[i] in the slicing frame).
struct PlanarSections {
  Affine3 to_slicing;           ///< job frame → slicing frame (the layers' normal is +z)
  std::vector<double> plane_z;  ///< per layer index: z of the sampling plane, slicing frame
  /// Part name → one cross-section per layer (slicing frame; CCW contours, CW holes).
  std::map<std::string, std::vector<ExPolygons>> parts;
};

struct FieldSetOptions {
  VoxelBudget budget;          ///< over all grids of the set
  bool widen_bands = true;     ///< widen bands to cover ramp ranges and region blends
  /// Optional exact sections (see PlanarSections); must outlive build_field_set only.
  /// check_field_set reads only which parts have them.
  const PlanarSections* sections = nullptr;
  /// Builds one part's grid with build_sdf's contract; empty = build_sdf itself. A cache
  /// passes its own, so field sets that differ only in values share their grids.
  std::function<SdfGrid(const TriangleMesh& mesh, const SdfSettings& settings,
                        const std::string& name, SdfBuildReport* report,
                        const ProgressFn& progress, const VoxelBudget& budget)>
      build_grid;
};

/// A part evaluated from its exact sections.
struct SectionReport {
  std::string mesh;
  std::size_t layers = 0;  ///< layers the part's section is not empty on
  std::size_t edges = 0;   ///< boundary edges over all layers
};

struct FieldSetReport {
  std::vector<SdfBuildReport> sdfs;       ///< one per distinct mesh, in sdf_names() order
  std::vector<SectionReport> sections;    ///< parts evaluated from sections, by name
  std::vector<std::string> warnings;      ///< user-facing
};

/// The parts exact sections would serve: those a region without a blend refers to, and those
/// other than the build part a ramp or a blended region refers to, whose mesh is closed (an open mesh's sign comes from the grid's ray vote
/// instead). A region without a blend is then evaluated from them alone; a ramp or a blended
/// region still reads the grid's distance but takes its sign from the section. Sorted; none
/// when settings.exact_sections is off.
std::vector<std::string> parts_for_sections(
    const std::vector<ChannelSpec>& channels,
    const std::map<std::string, const TriangleMesh*>& meshes_by_part_name,
    const SdfSettings& settings = {}, const std::string& build_part_name = {});

class Sampler;

/// Immutable after build; share it read-only between threads, each with its own Sampler.
class FieldSet {
 public:
  struct Impl;

  FieldSet();
  explicit FieldSet(std::unique_ptr<Impl> impl);
  ~FieldSet();
  FieldSet(FieldSet&&) noexcept;
  FieldSet& operator=(FieldSet&&) noexcept;

  std::size_t channel_count() const;
  const ChannelSpec& channel(std::size_t index) const;
  /// Index of channel `name`, or nullopt.
  std::optional<std::size_t> find_channel(const std::string& name) const;

  /// Part names that have a distance grid, sorted.
  std::vector<std::string> sdf_names() const;
  /// The grid of part `name`; throws InputError when there is none.
  const SdfGrid& sdf(const std::string& name) const;

  const FieldSetReport& report() const;

  /// out[i] = channel value at pts[i] on layer `layer`. Thread-safe given one Sampler per task.
  void sample(std::size_t channel, std::span<const Vec3> pts, int layer, std::span<double> out,
              Sampler& sampler) const;
  /// Signed distance to part `name` (mm), clamped at the band.
  void sample_sdf(const std::string& name, std::span<const Vec3> pts, std::span<double> out,
                  Sampler& sampler) const;
  /// ∇d of part `name` (central differences over one voxel; unit length in the band).
  void sample_sdf_gradient(const std::string& name, std::span<const Vec3> pts,
                           std::span<Vec3> out, Sampler& sampler) const;

  /// True when every field of `channel` is evaluated from exact sections, so its value is
  /// constant between the crossings section_crossings reports.
  bool piecewise_constant(std::size_t channel) const;
  /// True when the value of `channel` may jump at an exact section's boundary (a section
  /// region, or a ramp that starts or stops at a sectioned part's surface).
  bool has_sections(std::size_t channel) const;
  /// Appends the parameters t in [0, 1] at which the segment a→b (job frame, on layer
  /// `layer`'s plane) crosses the boundary of a section `channel` may jump at (see
  /// has_sections); unsorted, possibly repeated. Nothing when the channel has none.
  void section_crossings(std::size_t channel, Vec3 a, Vec3 b, int layer,
                         std::vector<double>& t) const;
  /// The finest voxel of the grids built (0 when there are none).
  double finest_grid_voxel_mm() const;

  /// Convenience: parallel over chunks with one Sampler each.
  std::vector<double> sample_parallel(std::size_t channel, std::span<const Vec3> pts,
                                      int layer) const;

  const Impl& impl() const;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Per-task sampling state: OpenVDB accessors (one per grid), muParser instances (one per
/// expression field), scratch buffers. Not thread-safe; the FieldSet must outlive it.
class Sampler {
 public:
  explicit Sampler(const FieldSet& set);
  ~Sampler();
  Sampler(Sampler&&) noexcept;
  Sampler& operator=(Sampler&&) noexcept;

  struct State;
  State& state() { return *state_; }

 private:
  std::unique_ptr<State> state_;
};

/// Builds every referenced mesh's SDF once (shared by channels), compiles expressions, loads
/// volume and image files. `meshes_by_part_name` must hold every part a field refers to;
/// `build_part_name` is the part meant by an empty ramp mesh and by `d`.
/// Errors are InputError with field paths like "channels.esp.fields[1].expression".
FieldSet build_field_set(const std::vector<ChannelSpec>& channels,
                         const std::map<std::string, const TriangleMesh*>& meshes_by_part_name,
                         const SdfSettings& settings, const std::string& build_part_name,
                         const FieldSetOptions& options = {}, const ProgressFn& progress = {});

/// Everything build_field_set checks before it allocates a grid: channel names, every field's
/// values and references, expressions compiled, volume and image files read, the voxel budget.
/// Throws the same InputErrors; appends band-widening warnings to `warnings`. For `validate`.
void check_field_set(const std::vector<ChannelSpec>& channels,
                     const std::map<std::string, const TriangleMesh*>& meshes_by_part_name,
                     const SdfSettings& settings, const std::string& build_part_name,
                     const FieldSetOptions& options = {},
                     std::vector<std::string>* warnings = nullptr);

/// The transition shape on t in [0, 1] (t is clamped).
double continuity_shape(Continuity c, double t);

}  // namespace vgrade::fields
