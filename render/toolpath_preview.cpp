#include "render/toolpath_preview.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format.hpp"
#include "core/parallel.hpp"

namespace vgrade::render {

namespace {

constexpr Rgb kTravel{200, 200, 200};
constexpr Rgb kNominalGrey{205, 205, 205};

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

Canvas render_emboss_map(const Toolpaths& paths, std::size_t channel, Vec3 u_axis, Vec3 v_axis,
                         const PreviewOptions& options) {
  Canvas canvas(options.width_px, options.height_px);
  const Vec3 u = normalized(u_axis), v = normalized(v_axis);
  const double nominal = paths.channels.nominal.at(channel);
  ColorScale scale;
  if (options.scale) {
    scale = *options.scale;
  } else {
    const auto [lo, hi] = channel_range(paths, channel);
    scale.min_value = std::min(lo, nominal);
    scale.max_value = std::max(hi, nominal);
  }
  LegendOptions legend;
  legend.label = paths.channels.names.at(channel);
  const int right_margin = legend_room(scale, legend);

  auto project = [&](const LayerToolpaths& l, std::size_t i) {
    const Vec2 p = l.points[i];
    const Vec3 m = paths.to_machine.apply({p.x, p.y, l.z_mm - 0.5 * l.height_mm});
    return Vec2{dot(m, u), dot(m, v)};
  };
  Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2 hi{-lo.x, -lo.y};
  for (const LayerToolpaths& l : paths.layers)
    for (const Path& p : l.paths) {
      if (p.kind == PathKind::Travel) continue;
      for (std::uint32_t k = 0; k < p.count; ++k) {
        const Vec2 q = project(l, p.first + k);
        lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
        hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
      }
    }
  if (!std::isfinite(lo.x)) lo = hi = Vec2{};
  const View view = fit_view(lo, hi, options.width_px - right_margin, options.height_px, 28);

  // Two passes: nominal segments first, modulated ones on top, so the picture shows through.
  // A part's every segment lands on this one picture (Benchy: 145k), so the strokes are listed
  // once and drawn band by band in parallel; every pixel sees the same strokes in the same
  // order at any thread count.
  struct Stroke {
    Vec2 a, b;
    double thick;
    Rgb color;
  };
  std::vector<Stroke> strokes;
  for (int pass = 0; pass < 2; ++pass)
    for (const LayerToolpaths& l : paths.layers) {
      const double thick = std::max(1.0, l.height_mm * view.px_per_mm);
      for_each_segment(l, deposition_paths, [&](const Segment& s) {
        const double value = l.channel(s.i, channel);
        const bool modulated = std::fabs(value - nominal) > 1e-9;
        if (modulated != (pass == 1)) return;
        strokes.push_back({view.to_px(project(l, s.i)), view.to_px(project(l, s.i + 1)), thick,
                           modulated ? scale(value) : kNominalGrey});
      });
    }
  constexpr int kBandRows = 32;
  const int bands = (canvas.height() + kBandRows - 1) / kBandRows;
  for_each_index(static_cast<std::size_t>(bands), [&](std::size_t band) {
    const int y0 = static_cast<int>(band) * kBandRows;
    const int y1 = std::min(canvas.height(), y0 + kBandRows);
    for (const Stroke& s : strokes) {
      const double reach = 0.5 * s.thick + 1.0;
      if (std::min(s.a.y, s.b.y) - reach >= y1 || std::max(s.a.y, s.b.y) + reach < y0) continue;
      canvas.draw_line(s.a, s.b, s.thick, s.color, y0, y1);
    }
  });
  canvas.draw_text(8, 8, options.title.empty() ? "EMBOSS MAP" : options.title, {0, 0, 0}, 2);
  draw_legend(canvas, options.width_px - right_margin + 8, 40, options.height_px - 80, scale,
              legend);
  return canvas;
}

}  // namespace vgrade::render
