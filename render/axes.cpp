#include "render/axes.hpp"

#include <algorithm>
#include <cmath>

#include "core/format.hpp"

namespace vgrade::render {

Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  if (!std::isfinite(lo) || !std::isfinite(hi)) return t;
  if (lo > hi) std::swap(lo, hi);
  target = std::max(target, 2);
  const double span = hi - lo;
  if (!(span > 1e-12 * std::max(1.0, std::fabs(lo)))) {
    const double magnitude = std::fabs(lo) > 0 ? std::floor(std::log10(std::fabs(lo))) : 0.0;
    t.decimals = static_cast<int>(std::clamp(3.0 - magnitude, 0.0, 9.0));
    t.values = {lo};
    return t;
  }
  // The smallest round step that puts at most `target` multiples inside [lo, hi].
  double exponent = std::floor(std::log10(span / target));
  for (int guard = 0; guard < 8; ++guard, exponent += 1.0) {
    const double decade = std::pow(10.0, exponent);
    for (double m : {1.0, 2.0, 5.0}) {
      const double step = m * decade;
      const double first = std::ceil(lo / step - 1e-9);
      const double last = std::floor(hi / step + 1e-9);
      if (last - first + 1 > target) continue;
      t.step = step;
      t.decimals = static_cast<int>(std::clamp(-exponent, 0.0, 9.0));
      for (double k = first; k <= last; k += 1.0) {
        const double v = k * step;
        t.values.push_back(v == 0.0 ? 0.0 : v);
      }
      return t;
    }
  }
  t.values = {lo, hi};  // unreachable for finite spans
  return t;
}

namespace {

int glyph_h(const AxesOptions& o) { return Canvas::kGlyphHeight * std::max(o.font_scale, 1); }

// The round ticks of the values an axis shows between pixels p0 and p1.
Ticks axis_ticks(const LinearAxis& a, double p0, double p1, int target) {
  const double v0 = (p0 - a.px_at_zero) / a.px_per_unit;
  const double v1 = (p1 - a.px_at_zero) / a.px_per_unit;
  return nice_ticks(std::min(v0, v1), std::max(v0, v1), target);
}

}  // namespace

int axes_left_margin_px(int label_chars, const AxesOptions& options) {
  return options.tick_length_px + 4 +
         Canvas::text_width(std::string(static_cast<std::size_t>(std::max(label_chars, 1)), '0'),
                            options.font_scale) +
         4;
}

int axes_bottom_margin_px(const AxesOptions& options) {
  return options.tick_length_px + 4 + 2 * glyph_h(options) + 8;
}

void draw_axes(Canvas& canvas, int x0, int y0, int x1, int y1, const LinearAxis& x,
               const LinearAxis& y, const AxesOptions& options) {
  if (x1 <= x0 || y1 <= y0 || x.px_per_unit == 0.0 || y.px_per_unit == 0.0) return;
  const Rgb ink = options.ink;
  const int fs = std::max(options.font_scale, 1);
  const int tick = options.tick_length_px;
  // Frame one pixel outside the plot rectangle.
  canvas.fill_rect(x0 - 1, y0 - 1, x1 + 1, y0, ink);
  canvas.fill_rect(x0 - 1, y1, x1 + 1, y1 + 1, ink);
  canvas.fill_rect(x0 - 1, y0 - 1, x0, y1 + 1, ink);
  canvas.fill_rect(x1, y0 - 1, x1 + 1, y1 + 1, ink);

  const Ticks xt = axis_ticks(x, x0, x1, options.target_ticks);
  for (double v : xt.values) {
    const int px = static_cast<int>(std::lround(x.px_at_zero + v * x.px_per_unit - 0.5));
    if (px < x0 - 1 || px > x1) continue;
    canvas.fill_rect(px, y1 + 1, px + 1, y1 + 1 + tick, ink);
    const std::string s = format_fixed(v, xt.decimals);
    canvas.draw_text(px - Canvas::text_width(s, fs) / 2, y1 + tick + 4, s, ink, fs);
  }
  if (!x.label.empty())
    canvas.draw_text((x0 + x1 - Canvas::text_width(x.label, fs)) / 2,
                     y1 + tick + 4 + glyph_h(options) + 4, x.label, ink, fs);

  const Ticks yt = axis_ticks(y, y0, y1, options.target_ticks);
  for (double v : yt.values) {
    const int py = static_cast<int>(std::lround(y.px_at_zero + v * y.px_per_unit - 0.5));
    if (py < y0 - 1 || py > y1) continue;
    canvas.fill_rect(x0 - 1 - tick, py, x0 - 1, py + 1, ink);
    const std::string s = format_fixed(v, yt.decimals);
    canvas.draw_text(x0 - 1 - tick - 3 - Canvas::text_width(s, fs), py - glyph_h(options) / 2, s,
                     ink, fs);
  }
  if (!y.label.empty()) canvas.draw_text(x0, y0 - 4 - glyph_h(options), y.label, ink, fs);
}

}  // namespace vgrade::render
