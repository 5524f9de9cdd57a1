#include "render/svg_writer.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <system_error>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::render {
namespace {

void append_ring(std::string& out, const Polygon& ring, const SvgView& view, double margin,
                 int decimals) {
  if (ring.size() < 3) return;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    out += i == 0 ? 'M' : 'L';
    append_fixed(out, ring[i].x - view.min.x + margin, decimals);
    out += ' ';
    append_fixed(out, view.max.y - ring[i].y + margin, decimals);  // y up → SVG y down
  }
  out += 'Z';
}

}  // namespace

SvgView stack_view(const LayerStack& stack) {
  SvgView view{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()},
               {-std::numeric_limits<double>::infinity(),
                -std::numeric_limits<double>::infinity()}};
  for (const Layer& layer : stack.layers)
    for (const ExPolygon& poly : layer.polygons)
      for (const Vec2& p : poly.contour) {
        view.min = {std::min(view.min.x, p.x), std::min(view.min.y, p.y)};
        view.max = {std::max(view.max.x, p.x), std::max(view.max.y, p.y)};
      }
  if (!(view.max.x >= view.min.x)) return SvgView{};
  return view;
}

std::string layer_svg(const Layer& layer, const SvgView& view, const SvgOptions& options) {
  const double w = view.max.x - view.min.x + 2.0 * options.margin_mm;
  const double h = view.max.y - view.min.y + 2.0 * options.margin_mm;
  std::string out;
  out += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"";
  append_fixed(out, w * options.pixels_per_mm, 0);
  out += "\" height=\"";
  append_fixed(out, h * options.pixels_per_mm, 0);
  out += "\" viewBox=\"0 0 ";
  append_fixed(out, w, options.decimals);
  out += ' ';
  append_fixed(out, h, options.decimals);
  out += "\">\n<title>layer " + std::to_string(layer.index) + " z_slice=";
  append_fixed(out, layer.z_slice, 4);
  out += " mm, area=";
  append_fixed(out, area(layer.polygons), 3);
  out += " mm2</title>\n<g fill=\"" + options.fill + "\" fill-rule=\"evenodd\" stroke=\"" +
         options.stroke + "\" stroke-width=\"";
  append_fixed(out, options.stroke_width_mm, 4);
  out += "\">\n";
  for (const ExPolygon& poly : layer.polygons) {
    out += "<path d=\"";
    append_ring(out, poly.contour, view, options.margin_mm, options.decimals);
    for (const Polygon& hole : poly.holes)
      append_ring(out, hole, view, options.margin_mm, options.decimals);
    out += "\"/>\n";
  }
  out += "</g>\n</svg>\n";
  return out;
}

void write_layer_svgs(const std::filesystem::path& folder, const LayerStack& stack,
                      const SvgOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec || !std::filesystem::is_directory(folder))
    throw InputError(folder.string(), "", "cannot create folder: " + ec.message());
  const SvgView view = stack_view(stack);
  for (const Layer& layer : stack.layers) {
    char name[32];
    std::snprintf(name, sizeof name, "layer_%04d.svg", layer.index);
    write_file_atomically(folder / name, layer_svg(layer, view, options));
  }
}

}  // namespace vgrade::render
