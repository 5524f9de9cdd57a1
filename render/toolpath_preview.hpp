#pragma once
/// \file toolpath_preview.hpp
/// Pictures of toolpaths: one layer seen from above with its paths coloured by a channel, and
/// the "emboss map", every deposition segment projected onto a plane (the part's face) with
/// modulated segments coloured by value, so a child shows as the picture it makes.

#include <optional>
#include <string>

#include "core/geometry.hpp"
#include "engine/toolpath.hpp"
#include "render/colormap.hpp"
#include "render/raster.hpp"

namespace vgrade::render {

struct PreviewOptions {
  int width_px = 900;
  int height_px = 700;
  int channel = -1;           ///< schema index to colour by; -1 = colour by path kind
  std::optional<ColorScale> scale;  ///< unset: the channel's range over the whole job
  std::string title;          ///< drawn top-left
};

/// Layer `layer` of `paths` from above (slicing frame XY), beads drawn at their width, travel
/// as thin grey lines, with a legend when coloured by a channel.
Canvas render_layer_preview(const Toolpaths& paths, std::size_t layer,
                            const PreviewOptions& options);

/// The emboss map: every deposition segment in machine coordinates projected onto the plane
/// spanned by `u_axis` (image right) and `v_axis` (image up), drawn one layer-height thick;
/// segments at the channel's nominal in light grey, the others by value on top. The map
/// shows where the modulated segments lie on the part's face.
Canvas render_emboss_map(const Toolpaths& paths, std::size_t channel, Vec3 u_axis, Vec3 v_axis,
                         const PreviewOptions& options);

/// The range [min, max] of channel `channel` over all deposition segments.
std::pair<double, double> channel_range(const Toolpaths& paths, std::size_t channel);

}  // namespace vgrade::render
