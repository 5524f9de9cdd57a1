#pragma once
/// \file job_file.hpp
/// The JSON job file (docs/job-format.md) parsed once, at the boundary, into a validated,
/// typed Job. Nothing downstream looks at JSON.
///
/// Errors are vgrade::InputError(source = the job file as given, field = the JSON path, e.g.
/// `parts[2].transform.scale`, message). Syntax errors name "line L, column C" as the field.
/// Frames: millimetres, right-handed, Z up in the job frame; angles in degrees.

#include <cstddef>
#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.hpp"
#include "core/transform.hpp"
#include "fields/field_spec.hpp"
#include "io/gcode_values.hpp"
#include "io/gcode_writer.hpp"
#include "io/lpbf_settings.hpp"

namespace vgrade::io {

/// What a part is for.
enum class PartRole {
  Build,     ///< "build": the part that is sliced and printed (exactly one per job)
  Settings,  ///< "settings": a region whose inside gets its own path settings (not printed)
  Child,     ///< "child": a volume that grades parameter channels (not printed)
  Clipping,  ///< "clipping": a volume removed from the build part (not printed)
};

/// "build", "settings", "child" or "clipping".
std::string_view to_string(PartRole role);

/// One rotation of `deg` degrees about `axis` (any non-zero vector, right-hand rule).
struct AxisRotation {
  Vec3 axis{0, 0, 1};
  double deg = 0.0;
};

/// A part's placement relative to its parent (or the job frame): scale first, then the
/// rotations in list order, then the translation: p' = T · R_n ⋯ R_1 · S · p.
struct PartTransform {
  Vec3 translate_mm{};
  std::vector<AxisRotation> rotations;  ///< `rotate_deg: [rx, ry, rz]` gives X, then Y, then Z
  Vec3 scale{1, 1, 1};                  ///< per-axis factor, each > 0

  /// The matrix T · R_n ⋯ R_1 · S.
  Affine3 matrix() const;
};

/// Placement helper (parsed and validated here; the placement itself is computed later): put
/// the part on the surface of part `onto` at `point`, or where `ray` first hits it, its contact
/// face against the surface, its own up along `up`, sunk `embed_depth_mm` into the surface
/// (engine/placement.hpp; docs/job-format.md, "place").
struct Placement {
  std::string onto;
  std::optional<Vec3> point;          ///< job frame, mm
  std::optional<Vec3> ray_origin;     ///< job frame, mm (set together with ray_direction)
  std::optional<Vec3> ray_direction;  ///< unit vector
  double embed_depth_mm = 0.0;        ///< ≥ 0
  std::optional<Vec3> face;  ///< unit, the part's own frame (after its scale and rotations);
                             ///< unset = "largest"
  std::optional<Vec3> up;    ///< unit, job frame; unset = +Z (+Y on a horizontal surface)
  bool mirror = false;       ///< place the mirror image
};

/// Path-shaping overrides inside a settings part (unset = the process value).
struct RegionOverrides {
  std::optional<double> infill_density;  ///< 0..1 (a fraction)
  std::optional<double> infill_angle_deg;
  std::optional<int> perimeters;  ///< 0..100
  std::optional<bool> infill;     ///< false: no infill inside the region
};

/// `repair` on a part: its mesh is mended before it is placed (repair/mesh_repair.hpp).
struct PartRepair {
  std::size_t max_hole_edges = 1000;  ///< holes with at most this many edges are filled
  bool autorefine = false;            ///< also autorefine self-intersections
};

struct Part {
  std::string name;  ///< identifier: [A-Za-z_][A-Za-z0-9_]*, unique
  PartRole role = PartRole::Build;
  std::filesystem::path mesh;  ///< resolved against the job file's folder
  /// The object of a 3MF `mesh` (io/project_3mf.hpp names them); empty: every model object.
  std::string object;
  std::optional<PartRepair> repair;  ///< unset: the mesh is used as read
  PartTransform transform;
  std::string parent;  ///< empty = placed in the job frame
  std::optional<Placement> place;
  RegionOverrides settings;  ///< only for role Settings
  std::optional<double> voxel_mm;  ///< this part's distance grid voxel size (else fields.voxel_mm)
};

/// Sparse infill pattern ("concentric" is refused by the parser as not supported yet).
enum class InfillPattern { Lines, Grid };
/// "lines" or "grid".
std::string_view to_string(InfillPattern pattern);

/// Feed speeds, mm/s (> 0). first_layer_mm_s = 0 uses each kind's own speed.
struct ProcessSpeeds {
  double outer_perimeter_mm_s = 10.0;
  double perimeter_mm_s = 10.0;
  double infill_mm_s = 10.0;
  double skin_mm_s = 10.0;
  double first_layer_mm_s = 0.0;
};

/// Path planning settings of the build part (plain values; io/settings_table.hpp declares their
/// keys and ranges and maps them onto the engine's RegionSettings).
struct ProcessSettings {
  double layer_height_mm = 0.5;                 ///< (0, 100]
  std::optional<double> first_layer_height_mm;  ///< unset = layer_height_mm
  double bead_width_mm = 1.0;                   ///< (0, 100]
  int perimeters = 2;                           ///< 0..100
  bool outer_perimeter_first = false;           ///< outermost loop before the insets
  double infill_density = 1.0;                  ///< 0..1 (1 = solid)
  double infill_angle_deg = 45.0;               ///< first layer's infill direction
  InfillPattern infill_pattern = InfillPattern::Lines;
  bool alternate_angle = true;  ///< sparse infill turns 90° on odd layers
  bool zigzag = true;           ///< raster lines connected along the boundary
  int top_solid_layers = 0;     ///< 0..1000
  int bottom_solid_layers = 0;  ///< 0..1000
  ProcessSpeeds speeds;
  bool skeleton = true;                        ///< thin walls become medial-axis beads
  std::optional<double> min_feature_width_mm;  ///< unset = min(0.15, 0.3 × bead_width_mm)
  double min_path_length_mm = 0.1;             ///< shorter deposition paths are dropped
  double min_area_mm2 = 0.005;                 ///< smaller islands and skins are dropped
  double simplify_tolerance_mm = 0.01;         ///< outline simplification before planning
  Vec3 slicing_direction{0, 0, 1};  ///< job frame, unit vector
  double min_segment_mm = 0.2;      ///< shortest graded sub-segment, (0, 1000]
  double lead_mm = 0.0;             ///< set-point changes issued this early, ≥ 0
  double latency_s = 0.0;           ///< controller latency: changes also lead latency × speed
  double setpoint_ramp_mm = 0.0;    ///< steps become staircase ramps over this length, ≥ 0
  /// Largest gap closed where a broken mesh leaves open section chains, mm. Not a job key yet:
  /// `vgrade slice --close-gap` sets it; job files keep the slicer's default.
  double close_gap_mm = 2.0;
};

/// Where and how G-code is written.
struct OutputSettings {
  std::string gcode_file;  ///< file name inside the output folder; default "<job name>.gcode"
  GcodeOptions gcode;      ///< dialect and its options
};

/// A validated job. Paths are absolute or relative to the current directory (already
/// resolved against the job file's folder).
struct Job {
  int version = 1;
  std::string name;
  std::filesystem::path source;  ///< the job file (for messages)
  std::filesystem::path folder;  ///< relative paths in the file were resolved against this
  std::vector<Part> parts;       ///< file order
  ProcessSettings process;
  OutputSettings output;
  fields::SdfSettings sdf;
  /// Set when the job has an `lpbf` object: scan vectors and a CLI file instead of G-code.
  std::optional<LpbfSettings> lpbf;
  std::vector<fields::ChannelSpec> channels;  ///< declaration order
  /// Every channel's range (`min`/`max`, or its kind's default): graded values outside it are
  /// refused before any output is written (io::check_gcode_values).
  ChannelRanges channel_ranges;

  /// Index of the part named `name`, or -1.
  int find_part(std::string_view name) const;
  /// The one build part.
  const Part& build_part() const;
};

/// Limits and checks of the parser.
struct JobParseOptions {
  bool check_files_exist = true;      ///< mesh, image and volume files must exist
  std::size_t max_bytes = 16u << 20;  ///< larger files are refused
  int max_depth = 32;                 ///< deepest [ / { nesting accepted
  /// Most keys in one object: the largest a job needs is well under it (64 channels, ~30
  /// settings of a group). Checked before nlohmann's ordered_json inserts a key, each insert
  /// being a linear search: 10^5 keys took 13–30 s to build, 10^6 about ten minutes.
  std::size_t max_object_keys = 256;
};

/// Reads and validates the job file at `path`; relative paths inside resolve against its
/// folder.
Job load_job(const std::filesystem::path& path, const JobParseOptions& options = {});

/// Parses job text. `source` names the file in errors; relative paths resolve against
/// `folder`.
Job parse_job(std::string_view text, const std::string& source, const std::filesystem::path& folder,
              const JobParseOptions& options = {});

/// nlohmann's exception text without its "[json.exception.<kind>.<id>] " prefix, for messages.
std::string json_error_text(const std::exception& e);

/// The world transform of every part (index-aligned with job.parts): a part without parent
/// gets its own matrix; a child gets world(parent) · own, so it moves with its parent.
std::vector<Affine3> placed_transforms(const Job& job);

}  // namespace vgrade::io
