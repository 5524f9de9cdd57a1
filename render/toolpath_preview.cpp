#include "render/toolpath_preview.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format.hpp"

namespace vgrade::render {

namespace {

constexpr Rgb kTravel{200, 200, 200};

Rgb kind_color(PathKind kind) {
  switch (kind) {
    case PathKind::OuterPerimeter: return {230, 120, 30};
    case PathKind::Inset: return {240, 190, 60};
    case PathKind::Skin: return {180, 60, 170};
    case PathKind::Infill: return {170, 40, 40};
    case PathKind::Skeleton: return {40, 150, 110};
    case PathKind::Travel: return kTravel;
  }
  return {0, 0, 0};
}

int legend_room(const ColorScale& scale, const LegendOptions& legend) {
  return legend_width_px(scale, legend) + 24;
}

}  // namespace

std::pair<double, double> channel_range(const Toolpaths& paths, std::size_t channel) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const LayerToolpaths& l : paths.layers)
    for_each_segment(l, deposition_paths, [&](const Segment& s) {
      const double v = l.channel(s.i, channel);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    });
  if (!std::isfinite(lo)) {
    const double nominal = channel < paths.channels.nominal.size()
                               ? paths.channels.nominal[channel] : 0.0;
    return {nominal, nominal};
  }
  return {lo, hi};
}

Canvas render_layer_preview(const Toolpaths& paths, std::size_t layer,
                            const PreviewOptions& options) {
  Canvas canvas(options.width_px, options.height_px);
  const LayerToolpaths& l = paths.layers.at(layer);
  ColorScale scale;
  LegendOptions legend;
  int right_margin = 0;
  const bool by_channel =
      options.channel >= 0 && static_cast<std::size_t>(options.channel) < paths.channels.size();
  if (by_channel) {
    const auto c = static_cast<std::size_t>(options.channel);
    if (options.scale) {
      scale = *options.scale;
    } else {
      const auto [lo, hi] = channel_range(paths, c);
      scale.min_value = lo;
      scale.max_value = hi;
    }
    legend.label = paths.channels.names[c];
    right_margin = legend_room(scale, legend);
  }
  // Fit the whole job's XY extent so layers line up between pictures.
  Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2 hi{-lo.x, -lo.y};
  for (const LayerToolpaths& any : paths.layers)
    for (const Vec2& p : any.points) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  if (!std::isfinite(lo.x)) lo = hi = Vec2{};
  const View view = fit_view(lo, hi, options.width_px - right_margin, options.height_px, 28);

  for_each_segment(l, all_paths, [&](const Segment& s) {
    const Vec2 a = view.to_px(s.a), b = view.to_px(s.b);
    if (s.path.kind == PathKind::Travel) {
      canvas.draw_line(a, b, 1.0, kTravel);
      return;
    }
    const double w = std::max(1.0, l.width_mm[s.i] * view.px_per_mm * 0.8);
    const Rgb color = by_channel ? scale(l.channel(s.i, static_cast<std::size_t>(options.channel)))
                                 : kind_color(s.path.kind);
    canvas.draw_line(a, b, w, color);
  });
  std::string title = options.title;
  if (title.empty()) {
    title = "LAYER " + std::to_string(l.index) + "  Z ";
    append_fixed(title, l.z_mm, 2);
    title += " MM";
  }
  canvas.draw_text(8, 8, title, {0, 0, 0}, 2);
  if (by_channel)
    draw_legend(canvas, options.width_px - right_margin + 8, 40, options.height_px - 80, scale,
                legend);
  return canvas;
}

}  // namespace vgrade::render
