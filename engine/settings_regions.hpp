#pragma once
/// \file settings_regions.hpp
/// Settings regions: volumes (a job's "settings" parts) inside which the build part's infill is
/// planned with other path-shaping settings (the paper's Figure 1: denser infill around holes,
/// or no infill at all in a region).
///
/// Semantics, per layer and island of the build part (see plan_toolpaths):
/// - The build part's perimeters, thin-wall beads and skin/sparse split are planned exactly as
///   without regions; regions never move or add build perimeters.
/// - The island's infill area (the centre-line area inside the last perimeter) is split by the
///   regions' cross-sections in priority order: region 0 takes infill ∩ section_0, region 1
///   takes what is left ∩ section_1, and so on; the rest keeps the build's settings. A region
///   wins over every later one where they overlap.
/// - Each piece is filled with its own settings: sparse infill at the region's density (0 = no
///   sparse infill) and angle (the build's per-layer alternation still applies). Skin (top and
///   bottom solid layers, computed from the build's infill areas) stays solid inside a region
///   at the build's skin angle — unless the region says `infill = false`: then its piece gets
///   neither skin nor sparse infill (and no extra loops).
/// - `perimeters = n` (n > 0) adds n closed loops (PathKind::Inset) inside the region's piece,
///   offset like build perimeters: loop k runs (k + 1/2) bead widths inside the piece's outline
///   (which includes the cut along the region's boundary), and the piece's skin and sparse
///   infill fill what is left n bead widths inside. So a region around a hole gets a thicker
///   wall around the hole and a loop along its own boundary. The build's infill next to the cut
///   overlaps the outer extra loop by half a bead, like infill meets any perimeter. 0 (or unset)
///   adds none.
/// - Every path planned with a region's settings has Path::region = region index + 1.
///
/// All coordinates are millimetres in the build's slicing frame.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/geometry.hpp"

namespace vgrade {

/// What a settings region changes (unset = the build's value).
struct SettingsOverrides {
  std::optional<double> infill_density{};  ///< sparse fill ratio in [0, 1]
  std::optional<double> infill_angle_deg{};///< sparse raster angle of even layers, degrees
  std::optional<int> perimeters{};         ///< extra loops around the region's piece, [0, 100]
  bool infill = true;                      ///< false: no skin, no sparse infill, no loops inside
};

/// One settings region: its cross-section per layer and its overrides.
struct SettingsRegion {
  std::string name;                 ///< for reports and messages
  std::vector<ExPolygons> layers;   ///< one entry per layer of the build's LayerStack
  SettingsOverrides overrides;

  /// Throws InputError(source, "<field>", ...) for an out-of-range override.
  void validate(const std::string& source = "settings region") const;
};

/// The split of one island's infill area.
struct InfillSplit {
  ExPolygons base;                  ///< keeps the build's settings
  std::vector<ExPolygons> pieces;   ///< pieces[r]: region r's part (index-aligned with regions)
};

/// Splits `infill_area` of layer `layer` by the regions' cross-sections in priority order (see
/// the file comment). Pieces smaller than `min_area_mm2` are dropped (from both sides: a
/// sliver is neither a region's piece nor the base's).
InfillSplit split_infill_area(const ExPolygons& infill_area,
                              std::span<const SettingsRegion> regions, std::size_t layer,
                              double min_area_mm2);

}  // namespace vgrade
