#pragma once
/// \file axes.hpp
/// Round tick values and a plot frame with millimetre axes along its bottom and left edges,
/// drawn through the Canvas API (lines, rectangles and text only).

#include <string>
#include <vector>

#include "render/raster.hpp"

namespace vgrade::render {

/// Tick values that are multiples of a round step (1, 2 or 5 × 10^k).
struct Ticks {
  std::vector<double> values;  ///< ascending, all inside [lo, hi] (within 1e-9 of a step)
  double step = 0.0;           ///< 0 when the range is degenerate (one value, lo)
  int decimals = 0;            ///< digits after the point that print every value exactly
};

/// About `target` (>= 2) round ticks inside [lo, hi]: the step is the smallest of 1, 2 or 5 ×
/// 10^k that gives at most `target` of them. lo == hi gives the single value lo, with the
/// decimals that show it to 4 significant digits.
Ticks nice_ticks(double lo, double hi, int target = 6);

/// One image axis: the value shown at pixel p is (p − px_at_zero) / px_per_unit, so a negative
/// px_per_unit runs the values against the pixels (a map whose right is −X labels X falling).
struct LinearAxis {
  double px_at_zero = 0.0;
  double px_per_unit = 1.0;  ///< non-zero
  std::string label;         ///< e.g. "X (MM)"
};

struct AxesOptions {
  int target_ticks = 6;
  int tick_length_px = 4;
  int font_scale = 1;
  Rgb ink{0, 0, 0};
};

/// Frames the plot rectangle [x0, x1) × [y0, y1) (pixels) and labels `x` along the bottom edge
/// (tick labels below it, the axis label under them) and `y` along the left edge (tick labels to
/// its left, the axis label above its top end). Ticks are round values (nice_ticks) of the
/// range each edge shows. Needs about left_margin_px() to the left and bottom_margin_px() below.
void draw_axes(Canvas& canvas, int x0, int y0, int x1, int y1, const LinearAxis& x,
               const LinearAxis& y, const AxesOptions& options = {});

/// Room draw_axes uses left of the frame for tick labels of up to `label_chars` characters.
int axes_left_margin_px(int label_chars, const AxesOptions& options = {});
/// Room draw_axes uses below the frame (tick labels and the axis label).
int axes_bottom_margin_px(const AxesOptions& options = {});

}  // namespace vgrade::render
