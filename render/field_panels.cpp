#include "render/field_panels.hpp"

#include <algorithm>
#include <cmath>

#include "render/colormap.hpp"

namespace vgrade::render {

Canvas render_field_panels(std::span<const FieldPanel> panels, int width, int height) {
  const std::size_t count = std::min<std::size_t>(6, panels.size());
  const int panel_w = std::clamp(width, 120, 700);
  const double scale = static_cast<double>(panel_w) / width;
  const int panel_h = std::max(60, static_cast<int>(std::lround(height * scale)));
  const int legend_w = 90, pad = 8, title_h = 24;
  const int cell_w = panel_w + legend_w + 2 * pad;
  Canvas canvas(static_cast<int>(count) * cell_w, panel_h + title_h + 2 * pad);
  for (std::size_t c = 0; c < count; ++c) {
    const auto& v = panels[c].values;
    ColorScale cs;
    if (panels[c].is_distance) {
      float m = 0.0f;
      for (float x : v) m = std::max(m, std::fabs(x));
      cs = signed_distance_scale(m > 0 ? m : 1.0);
    } else {
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      cs.min_value = *lo;
      cs.max_value = *hi;
    }
    const int x0 = static_cast<int>(c) * cell_w + pad;
    const int y0 = title_h + pad;
    for (int y = 0; y < panel_h; ++y)
      for (int x = 0; x < panel_w; ++x) {
        const int i = std::min(width - 1, static_cast<int>(x / scale));
        const int j = std::min(height - 1, static_cast<int>(y / scale));
        canvas.set_pixel(x0 + x, y0 + y, cs(v[static_cast<std::size_t>(j) * width + i]));
      }
    canvas.draw_text(x0, 8, panels[c].name, {0, 0, 0}, 1);
    LegendOptions legend;
    legend.decimals = 2;
    draw_legend(canvas, x0 + panel_w + 6, y0, panel_h, cs, legend);
  }
  return canvas;
}

}  // namespace vgrade::render
