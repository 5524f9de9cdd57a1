#include "io/layers_json.hpp"

#include "core/format.hpp"
#include "core/atomic_file.hpp"

namespace vgrade::io {
namespace {

void append_ring(std::string& out, const Polygon& ring, int decimals) {
  out += '[';
  for (std::size_t i = 0; i < ring.size(); ++i) {
    if (i) out += ',';
    out += '[';
    append_fixed(out, ring[i].x, decimals);
    out += ',';
    append_fixed(out, ring[i].y, decimals);
    out += ']';
  }
  out += ']';
}

void append_key(std::string& out, const char* key, double value, int decimals) {
  out += '"';
  out += key;
  out += "\": ";
  append_fixed(out, value, decimals);
}

void append_key(std::string& out, const char* key, std::size_t value) {
  out += '"';
  out += key;
  out += "\": ";
  out += std::to_string(value);
}

}  // namespace

std::string layers_json(const LayerStack& stack, const LayersJsonOptions& options) {
  const int hd = options.height_decimals, ad = options.area_decimals;
  double volume = 0.0;
  for (const Layer& layer : stack.layers) volume += area(layer.polygons) * layer.height();

  std::string out = "{\n  \"format\": \"vgrade-layers\",\n  \"version\": 1,\n  ";
  append_key(out, "layer_count", stack.layers.size());
  out += ",\n  ";
  append_key(out, "volume_mm3", volume, ad);
  out += ",\n  \"to_machine\": {\"linear\": [";
  for (int i = 0; i < 9; ++i) {
    if (i) out += ", ";
    append_fixed(out, stack.to_machine.linear[i], 12);
  }
  out += "], \"translation\": [";
  const Vec3 t = stack.to_machine.translation;
  append_fixed(out, t.x, hd);
  out += ", ";
  append_fixed(out, t.y, hd);
  out += ", ";
  append_fixed(out, t.z, hd);
  out += "]},\n  \"report\": {";
  append_key(out, "open_loops_closed", stack.report.open_loops_closed);
  out += ", ";
  append_key(out, "open_loops_dropped", stack.report.open_loops_dropped);
  out += ", ";
  append_key(out, "degenerate_faces", stack.report.degenerate_faces);
  out += "},\n  \"layers\": [";
  for (std::size_t i = 0; i < stack.layers.size(); ++i) {
    const Layer& layer = stack.layers[i];
    std::size_t holes = 0;
    for (const ExPolygon& p : layer.polygons) holes += p.holes.size();
    out += i ? ",\n    {" : "\n    {";
    append_key(out, "index", static_cast<std::size_t>(layer.index));
    out += ", ";
    append_key(out, "z_bottom", layer.z_bottom, hd);
    out += ", ";
    append_key(out, "z_top", layer.z_top, hd);
    out += ", ";
    append_key(out, "z_slice", layer.z_slice, hd);
    out += ", ";
    append_key(out, "height", layer.height(), hd);
    out += ", ";
    append_key(out, "area_mm2", area(layer.polygons), ad);
    out += ", ";
    append_key(out, "outer_loops", layer.polygons.size());
    out += ", ";
    append_key(out, "holes", holes);
    if (options.include_polygons) {
      out += ", \"polygons\": [";
      for (std::size_t k = 0; k < layer.polygons.size(); ++k) {
        const ExPolygon& p = layer.polygons[k];
        out += k ? ", {\"contour\": " : "{\"contour\": ";
        append_ring(out, p.contour, options.coordinate_decimals);
        out += ", \"holes\": [";
        for (std::size_t h = 0; h < p.holes.size(); ++h) {
          if (h) out += ", ";
          append_ring(out, p.holes[h], options.coordinate_decimals);
        }
        out += "]}";
      }
      out += ']';
    }
    out += '}';
  }
  out += stack.layers.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return out;
}

void write_layers_json(const std::filesystem::path& path, const LayerStack& stack,
                       const LayersJsonOptions& options) {
  write_file_atomically(path, layers_json(stack, options));
}

}  // namespace vgrade::io
