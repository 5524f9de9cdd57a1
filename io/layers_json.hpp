#pragma once
/// \file layers_json.hpp
/// A LayerStack summary as JSON: per layer its heights, area and ring counts, plus the
/// SliceReport and the transform back to machine coordinates.
///
/// Layout (numbers fixed-point, locale-free):
/// {"format": "vgrade-layers", "version": 1, "layer_count": N, "volume_mm3": V,
///  "to_machine": {"linear": [9 row-major], "translation": [x, y, z]},
///  "report": {"open_loops_closed": n, "open_loops_dropped": n, "degenerate_faces": n},
///  "layers": [{"index": 0, "z_bottom": mm, "z_top": mm, "z_slice": mm, "height": mm,
///              "area_mm2": a, "outer_loops": n, "holes": n,
///              "polygons": [{"contour": [[x, y], ...], "holes": [[[x, y], ...], ...]}]}]}
/// "polygons" is present only with LayersJsonOptions::include_polygons.

#include <filesystem>
#include <string>

#include "engine/layer_stack.hpp"

namespace vgrade::io {

struct LayersJsonOptions {
  bool include_polygons = false;  ///< also write every ring's coordinates (slicing frame, mm)
  int height_decimals = 6;        ///< z values, mm
  int area_decimals = 4;          ///< areas (mm²) and volume (mm³)
  int coordinate_decimals = 5;    ///< polygon coordinates, mm (Clipper resolution is 1e-5)
};

/// The JSON document (ends with a newline).
std::string layers_json(const LayerStack& stack, const LayersJsonOptions& options = {});

/// Writes layers_json() to `path` atomically.
void write_layers_json(const std::filesystem::path& path, const LayerStack& stack,
                       const LayersJsonOptions& options = {});

}  // namespace vgrade::io
