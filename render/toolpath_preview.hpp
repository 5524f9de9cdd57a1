#pragma once
/// \file toolpath_preview.hpp
/// Pictures of toolpaths: one layer seen from above with its paths coloured by a channel (the
/// emboss map of a child is in render/emboss_map.hpp).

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

/// The range [min, max] of channel `channel` over all deposition segments.
std::pair<double, double> channel_range(const Toolpaths& paths, std::size_t channel);

}  // namespace vgrade::render
