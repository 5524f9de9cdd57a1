#pragma once
/// \file colormap.hpp
/// Perceptual colour maps for previews and a legend bar with tick labels.
///
/// - viridis: sequential, lightness rising monotonically from dark purple to yellow (matplotlib's
///   viridis by van der Walt and Smith, CC0; 17 of its 256 entries, interpolated linearly).
/// - diverging: blue → light grey → red, symmetric in lightness about the middle (Moreland's
///   "cool to warm", 9 anchors, interpolated linearly); for signed quantities such as signed
///   distance, with 0 at the neutral middle.

#include <string>

#include "render/raster.hpp"

namespace vgrade::render {

enum class Colormap { Viridis, Diverging };

/// Sequential map; `t` is clamped to [0, 1] (NaN gives the t = 0 colour).
Rgb viridis(double t);
/// Diverging map; `t` is clamped to [0, 1], 0.5 is the neutral middle.
Rgb diverging(double t);

/// Values in [min_value, max_value] mapped linearly onto a colour map; values outside clamp,
/// NaN gives `nan_color`.
struct ColorScale {
  Colormap map = Colormap::Viridis;
  double min_value = 0.0;
  double max_value = 1.0;
  Rgb nan_color{128, 128, 128};

  /// The map position of `value` in [0, 1] (0.5 for a degenerate range).
  double position(double value) const;
  Rgb operator()(double value) const;
};

/// The diverging scale for signed distance: [-max_abs_mm, +max_abs_mm], 0 at the middle
/// (blue inside, red outside).
ColorScale signed_distance_scale(double max_abs_mm);

/// How a legend is laid out.
struct LegendOptions {
  std::string label;  ///< drawn above the bar (e.g. "ESP" or "SDF MM"); may be empty
  int ticks = 5;      ///< labelled values, evenly spaced from min to max (>= 2)
  int decimals = 2;   ///< digits after the point of the tick labels
  /// Instead: at most `ticks` round values (1, 2 or 5 × 10^k steps, render/axes.hpp) inside the
  /// range, each with as many decimals as its step needs (`decimals` is then unused).
  bool round_ticks = false;
  int bar_width_px = 14;
  int font_scale = 1;
  Rgb text_color{0, 0, 0};
};

/// Width in pixels the legend needs (bar, tick marks and the widest label).
int legend_width_px(const ColorScale& scale, const LegendOptions& options);

/// Draws a vertical bar with max at the top and min at the bottom, its top-left corner at
/// (x, y) and `height_px` tall (the label, if any, sits above y), tick marks and labels to its
/// right.
void draw_legend(Canvas& canvas, int x, int y, int height_px, const ColorScale& scale,
                 const LegendOptions& options);

}  // namespace vgrade::render
