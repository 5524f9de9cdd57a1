#pragma once
/// \file layer_plan.hpp
/// Where the layers are: heights along the slicing direction from the mesh's extent, a first
/// layer of its own height, then constant layers; each layer is cut at its mid-height.

#include <optional>
#include <vector>

#include "engine/layer_stack.hpp"

namespace vgrade {

/// Material above the last full layer thinner than this (mm) gets no layer of its own.
inline constexpr double kLayerSliverMm = 1e-4;

/// Layer heights. Field names in errors are the CLI option names.
struct LayerPlanOptions {
  double layer_height_mm = 0.2;                 ///< every layer after the first, mm (> 0)
  std::optional<double> first_layer_height_mm;  ///< first layer, mm (> 0); unset = layer height
  std::size_t max_layers = 1'000'000;           ///< guards against absurd heights
};

/// Throws InputError (Param::LayerHeight or Param::FirstLayerHeight) when a height is not a
/// positive finite number.
void validate(const LayerPlanOptions& options);

/// Layers covering [z_min_mm, z_max_mm] (slicing-frame z, mm), bottom to top, polygons empty.
/// Layer 0 spans [z_min, z_min + first]; layer i > 0 spans [z_min + first + (i-1)·h, ... + h].
/// The count is the smallest whose top reaches z_max − kLayerSliverMm, so float noise in a mesh
/// (Benchy's z_min is −8e-8 mm) does not add a near-empty layer; a flat or empty extent gives
/// no layers. Each layer's z_slice is its mid-height. Validates `options`; throws InputError
/// (Param::LayerHeight) when more than max_layers would be needed.
std::vector<Layer> plan_layers(double z_min_mm, double z_max_mm, const LayerPlanOptions& options);

}  // namespace vgrade
