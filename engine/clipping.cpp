#include "engine/clipping.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/format.hpp"
#include "engine/polygon_ops.hpp"

namespace vgrade {
namespace {

/// The outcome of one layer, written by index from the parallel loop.
struct LayerOutcome {
  bool clipped = false;
  ExPolygons polygons;               // the clipped cross-section when `clipped`
  std::vector<double> part_removed;  // per part, mm²
  std::vector<double> part_section;  // per part, mm²
  double removed = 0.0;
};

struct Box2 {
  Vec2 min{INFINITY, INFINITY}, max{-INFINITY, -INFINITY};
  bool overlaps(const Box2& o) const {
    return !(max.x < o.min.x || o.max.x < min.x || max.y < o.min.y || o.max.y < min.y);
  }
};

Box2 contour_box(const ExPolygons& polys) {
  Box2 b;
  for (const ExPolygon& p : polys)
    for (const Vec2& v : p.contour) {
      b.min = {std::min(b.min.x, v.x), std::min(b.min.y, v.y)};
      b.max = {std::max(b.max.x, v.x), std::max(b.max.y, v.y)};
    }
  return b;
}

LayerOutcome clip_one_layer(const Layer& layer, std::span<const ClippingPart> parts, std::size_t i,
                            const ClippingOptions& options) {
  LayerOutcome out;
  out.part_removed.assign(parts.size(), 0.0);
  out.part_section.assign(parts.size(), 0.0);
  ExPolygons cutters;
  std::size_t overlapping = 0;
  const Box2 layer_box = contour_box(layer.polygons);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const ExPolygons& section = parts[k].layers[i];
    if (section.empty()) continue;
    out.part_section[k] = area(section);
    // Disjoint boxes: nothing to remove, and no Clipper call on the whole layer.
    if (layer.polygons.empty() || !contour_box(section).overlaps(layer_box)) continue;
    const double removed = area(intersection_ex(layer.polygons, section));
    if (!(removed > 0.0)) continue;
    out.part_removed[k] = removed;
    cutters.insert(cutters.end(), section.begin(), section.end());
    ++overlapping;
  }
  // A layer no part overlaps keeps its polygons as sliced (no rounding through Clipper).
  if (overlapping == 0) return out;
  if (overlapping > 1) cutters = union_ex(cutters);
  out.clipped = true;
  out.polygons = difference_ex(layer.polygons, cutters);
  std::erase_if(out.polygons, [&](const ExPolygon& p) { return area(p) < options.min_area_mm2; });
  out.removed = std::max(0.0, area(layer.polygons) - area(out.polygons));
  return out;
}

std::string mm(double v, int decimals = 2) { return format_fixed(v, decimals); }

std::string layer_range(std::size_t first, std::size_t last) {
  return first == last ? "layer " + std::to_string(first)
                       : "layers " + std::to_string(first) + "–" + std::to_string(last);
}

}  // namespace

ClippingPart slice_clipping_part(std::string name, const TriangleMesh& mesh,
                                 const LayerStack& build, const SliceOptions& options) {
  ClippingPart part;
  part.name = std::move(name);
  LayerStack cut = slice_mesh_at_layers(mesh, build, options);
  part.layers.reserve(cut.layers.size());
  for (Layer& l : cut.layers) part.layers.push_back(std::move(l.polygons));
  part.slice = cut.report;
  return part;
}

ClippingReport clip_layers(LayerStack& stack, std::span<const ClippingPart> parts,
                           const ClippingOptions& options) {
  const std::size_t n = stack.layers.size();
  for (const ClippingPart& p : parts)
    if (p.layers.size() != n)
      throw InternalError("clip_layers: clipping part '" + p.name + "' has " +
                          std::to_string(p.layers.size()) + " layers, the build " +
                          std::to_string(n));
  std::vector<LayerOutcome> outcomes(n);
  for_each_index(
      n, [&](std::size_t i) { outcomes[i] = clip_one_layer(stack.layers[i], parts, i, options); },
      options.policy);

  ClippingReport report;
  report.layers.resize(n);
  report.parts.resize(parts.size());
  for (std::size_t k = 0; k < parts.size(); ++k) {
    report.parts[k].name = parts[k].name;
    report.parts[k].slice = parts[k].slice;
    report.parts[k].area_removed_mm2_by_layer.assign(n, 0.0);
  }
  // Sums run in layer order, so they do not depend on the thread count.
  for (std::size_t i = 0; i < n; ++i) {
    Layer& layer = stack.layers[i];
    LayerOutcome& o = outcomes[i];
    ClippedLayer& cl = report.layers[i];
    cl.z_bottom = layer.z_bottom;
    cl.z_top = layer.z_top;
    cl.area_before_mm2 = area(layer.polygons);
    for (std::size_t k = 0; k < parts.size(); ++k) {
      ClippingPartReport& pr = report.parts[k];
      if (o.part_section[k] > 0.0) {
        ++pr.layers_reached;
        pr.section_area_mm2 += o.part_section[k];
      }
      if (o.part_removed[k] > 0.0) {
        ++pr.layers_touched;
        pr.area_removed_mm2 += o.part_removed[k];
        pr.volume_removed_mm3 += o.part_removed[k] * layer.height();
        pr.area_removed_mm2_by_layer[i] = o.part_removed[k];
      }
    }
    if (!o.clipped) continue;
    cl.area_removed_mm2 = o.removed;
    cl.emptied = !layer.polygons.empty() && o.polygons.empty();
    report.area_removed_mm2 += o.removed;
    report.volume_removed_mm3 += o.removed * layer.height();
    if (cl.emptied) ++report.layers_emptied;
    layer.polygons = std::move(o.polygons);
  }
  // Empty layers at the top, when clipping emptied any of them, have nothing left to print.
  std::size_t keep = n;
  while (keep > 0 && stack.layers[keep - 1].polygons.empty()) --keep;
  const bool emptied_on_top =
      std::any_of(report.layers.begin() + static_cast<std::ptrdiff_t>(keep), report.layers.end(),
                  [](const ClippedLayer& l) { return l.emptied; });
  if (emptied_on_top) {
    report.top_layers_removed = n - keep;
    stack.layers.resize(keep);
  }
  return report;
}

std::vector<std::string> clipping_warnings(const ClippingReport& report,
                                           const std::string& build_name) {
  std::vector<std::string> warnings;
  const std::string build = "build part '" + build_name + "'";
  const std::size_t n = report.layers.size();
  for (const ClippingPartReport& p : report.parts) {
    const std::string part = "clipping part '" + p.name + "'";
    if (p.slice.open_loops_closed + p.slice.open_loops_dropped > 0)
      warnings.push_back(part + ": " + std::to_string(p.slice.open_loops_closed) +
                         " open loops closed, " + std::to_string(p.slice.open_loops_dropped) +
                         " dropped");
    if (p.layers_touched > 0) continue;
    std::string w = part + " removes nothing from " + build + ": ";
    if (p.layers_reached == 0) {
      w += "its cross-sections reach none of the build's " + std::to_string(n) + " layers";
      if (n > 0)
        w += " (z " + mm(report.layers.front().z_bottom) + "–" + mm(report.layers.back().z_top) +
             " mm)";
    } else {
      w += "its cross-sections reach " + std::to_string(p.layers_reached) + " of the build's " +
           std::to_string(n) + " layers (" + mm(p.section_area_mm2) +
           " mm² in all) but overlap none of its material";
    }
    warnings.push_back(w + "; check its transform");
  }
  // Runs of emptied layers below the last printed one: what is printed above has no support.
  const std::size_t printed_end = n - report.top_layers_removed;
  bool printed_below = false;
  for (std::size_t i = 0; i < printed_end;) {
    if (!report.layers[i].emptied) {
      printed_below = printed_below || report.layers[i].area_before_mm2 > 0.0;
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < printed_end && report.layers[j + 1].emptied) ++j;
    const double gap = report.layers[j].z_top - report.layers[i].z_bottom;
    std::string w = "clipping removes all of " + build + " in " + layer_range(i, j) + " (z " +
                    mm(report.layers[i].z_bottom) + "–" + mm(report.layers[j].z_top) + " mm): ";
    if (printed_below)
      w += "the layers above are printed over a " + mm(gap) + " mm gap with nothing under them";
    else
      w += "the first printed layer starts " + mm(gap) +
           " mm above the build's bottom with nothing under it";
    warnings.push_back(w);
    i = j + 1;
  }
  return warnings;
}

}  // namespace vgrade
