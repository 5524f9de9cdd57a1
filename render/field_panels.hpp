#pragma once
/// \file field_panels.hpp
/// Sampled field slices side by side, each with its colour legend (`fields slice --png`).

#include <span>
#include <string>

#include "render/raster.hpp"

namespace vgrade::render {

/// One sampled image: `values` is width·height, row-major from the top.
struct FieldPanel {
  std::string name;
  std::span<const float> values;
  bool is_distance = false;  ///< signed distance: a diverging scale centred on 0
};

/// Up to six panels of `width` × `height` samples in one picture.
Canvas render_field_panels(std::span<const FieldPanel> panels, int width, int height);

}  // namespace vgrade::render
