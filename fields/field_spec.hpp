#pragma once
/// \file field_spec.hpp
/// Typed, validated description of parameter channels and their fields, as parsed from a job
/// file by io/ (no JSON here). fields/ turns it into a sampleable FieldSet.
///
/// Frames: every position is in the job (machine) frame, millimetres. Meshes are referred to by
/// the name of a part in the job; signed distance is negative inside, positive outside.

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "core/geometry.hpp"
#include "core/hash.hpp"
#include "core/transform.hpp"

namespace vgrade::fields {

/// Continuity of a transition: C0 linear, C1 smoothstep, C2 smootherstep.
enum class Continuity { Linear, Smoothstep, Smootherstep };

/// How overlapping fields of one channel combine at a point (fields are in priority order,
/// first = highest).
enum class Resolve { FirstWins, Max, Min, Average, Add, Multiply };

/// A constant `value` inside mesh `mesh`; with blend_mm > 0 the value fades across the
/// boundary over a band of that width centred on the surface (weight 1 inside at d <= -blend/2,
/// 0 outside at d >= +blend/2).
struct RegionField {
  std::string mesh;
  double value = 0.0;
  double blend_mm = 0.0;
  Continuity continuity = Continuity::Linear;
};

/// A value driven by signed distance d to `mesh` (empty = the build part's own surface):
/// d in [d_from_mm, d_to_mm] maps to [value_from, value_to] with the given continuity; outside
/// the input range the value is clamped to the end values when `clamp`, otherwise the ramp does
/// not contribute there.
struct RampField {
  std::string mesh;
  double d_from_mm = 0.0;
  double d_to_mm = 1.0;
  double value_from = 0.0;
  double value_to = 1.0;
  bool clamp = true;
  Continuity continuity = Continuity::Linear;
};

/// A muParser formula in x, y, z (mm, job frame), `layer` (index), `d_<mesh>` (signed distance
/// to a named part, mm) and named constants; also clamp(v, lo, hi), smoothstep(e0, e1, x),
/// min, max. Contributes everywhere.
struct ExpressionField {
  std::string expression;
  std::map<std::string, double> constants;
  /// Distances `d_<part>` the formula reads are exact for |d| up to this (mm) and clamped
  /// beyond; 0 = the grid's own narrow band (a warning says how wide that is).
  double distance_band_mm = 0.0;
};

/// An imported float grid from a .vdb file, sampled trilinearly. `transform` maps the grid's
/// world frame into the job frame. Contributes inside the grid's active bounding box.
struct VolumeField {
  std::filesystem::path file;
  std::string grid;  ///< grid name; empty = the first float grid
  Affine3 transform;
};

/// A grayscale PNG projected along `direction` over `depth_mm`. The image's lower-left corner
/// sits at `origin`; its width runs along `u_axis` for `width_mm`, its height along `v_axis`
/// for `height_mm`. Black maps to value_black, white to value_white. Contributes inside the box
/// origin + [0,width]·u + [0,height]·v + [0,depth]·direction.
struct ImageField {
  std::filesystem::path file;
  Vec3 origin{};
  Vec3 u_axis{1, 0, 0};
  Vec3 v_axis{0, 0, 1};
  Vec3 direction{0, 1, 0};
  double width_mm = 10.0;
  double height_mm = 10.0;
  double depth_mm = 1.0;
  double value_black = 0.0;
  double value_white = 1.0;
};

using FieldKind = std::variant<RegionField, RampField, ExpressionField, VolumeField, ImageField>;

struct FieldSpec {
  std::string name;  ///< for reports and errors ("channels.esp.fields[0]" when unnamed)
  FieldKind kind;
};

/// One named per-segment parameter (e.g. `esp`, `power_w`, `speed_mm_s`, `feed`,
/// `infill_density`) with its nominal value and an ordered stack of fields.
struct ChannelSpec {
  std::string name;
  std::string unit;        ///< free text for reports ("ratio", "W", "mm/s")
  double nominal = 0.0;    ///< value where no field contributes
  Resolve resolve = Resolve::FirstWins;
  double tolerance = 0.01; ///< max |emitted − field| along a graded segment (same unit)
  std::vector<FieldSpec> fields;  ///< priority order, first = highest
};

/// How a part's mesh becomes a distance grid.
struct SdfSettings {
  double voxel_mm = 0.25;
  double exterior_band_voxels = 3.0;
  double interior_band_voxels = 3.0;
  bool fill_interior = false;  ///< distances far inside (ramps deep into the part)
  /// Evaluate regions without a blend on closed parts from their exact per-layer
  /// cross-sections instead of a grid (see PlanarSections); false forces grids everywhere.
  bool exact_sections = true;
  /// Distances from a grid are exact distances to the mesh triangles nearest the sample (the
  /// nearest triangles of the 8 voxel corners around it, kept with the grid), signed by the
  /// grid; false: trilinear between voxel centres.
  bool exact_distances = true;
  /// Per-mesh voxel size overriding voxel_mm (a fine grid for a small logo, a coarse one for a
  /// smooth ramp deep into a large part), keyed by part name.
  std::map<std::string, double> mesh_voxel_mm;

  /// The voxel size of mesh `name`'s grid.
  double voxel_for(const std::string& name) const {
    const auto it = mesh_voxel_mm.find(name);
    return it == mesh_voxel_mm.end() ? voxel_mm : it->second;
  }
  /// The finest voxel size of any grid (sampling steps are derived from it).
  double finest_voxel_mm() const {
    double h = voxel_mm;
    for (const auto& [name, v] : mesh_voxel_mm) h = std::min(h, v);
    return h;
  }
};

/// Cache keys, written next to the specs they identify: every member that changes a result is
/// in the key (the definitions unpack each struct whole, so a new member fails to compile
/// until it is keyed).
void append_key(KeyWriter& k, const ChannelSpec& channel);
/// The settings a distance grid depends on (not the per-mesh voxel table nor exact_sections,
/// which choose between grids and sections).
void append_grid_key(KeyWriter& k, const SdfSettings& settings);
/// Everything of the settings a field set depends on.
void append_key(KeyWriter& k, const SdfSettings& settings);

}  // namespace vgrade::fields
