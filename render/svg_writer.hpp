#pragma once
/// \file svg_writer.hpp
/// Layer cross-sections as SVG pictures: filled polygons, holes cut with the even-odd rule.
///
/// Frame: SVG user units are millimetres; x to the right and y up as in the slicing frame
/// (the picture is flipped so y points up on screen). All layers of a stack share one view so
/// the files line up when flipped through.

#include <filesystem>
#include <string>

#include "engine/layer_stack.hpp"

namespace vgrade::render {

/// The region drawn, in slicing-frame millimetres.
struct SvgView {
  Vec2 min{0.0, 0.0};
  Vec2 max{1.0, 1.0};
};

struct SvgOptions {
  double margin_mm = 2.0;            ///< blank border around the view
  double pixels_per_mm = 10.0;       ///< only sets the width/height attributes
  std::string fill = "#4a90d9";      ///< polygon fill colour
  std::string stroke = "#1f3f66";    ///< outline colour
  double stroke_width_mm = 0.05;
  int decimals = 4;                  ///< digits after the point for coordinates
};

/// Bounds of every polygon in the stack (a unit square at the origin when empty).
SvgView stack_view(const LayerStack& stack);

/// One layer as a complete SVG document over `view`.
std::string layer_svg(const Layer& layer, const SvgView& view, const SvgOptions& options = {});

/// Writes `folder`/layer_0000.svg, layer_0001.svg, ... (index from Layer::index, four digits at
/// least), creating the folder. Each file is written atomically. Throws InputError naming the
/// folder when it cannot be created.
void write_layer_svgs(const std::filesystem::path& folder, const LayerStack& stack,
                      const SvgOptions& options = {});

}  // namespace vgrade::render
