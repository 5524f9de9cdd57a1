#include "engine/layer_plan.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/format.hpp"

namespace vgrade {
namespace {

/// Above this a "layer height that fits" is no advice: the part's size is what is wrong.
constexpr double kMaxSensibleLayerMm = 10.0;

void require_positive(double value, Param param) {
  if (!std::isfinite(value) || value <= 0.0)
    throw InputError(param, "",
                     "must be a positive number of millimetres, got " +
                         (std::isfinite(value) ? format_fixed(value, 6) : std::string("NaN/inf")));
}

}  // namespace

void validate(const LayerPlanOptions& options) {
  require_positive(options.layer_height_mm, Param::LayerHeight);
  if (options.first_layer_height_mm)
    require_positive(*options.first_layer_height_mm, Param::FirstLayerHeight);
}

std::vector<Layer> plan_layers(double z_min, double z_max, const LayerPlanOptions& options) {
  validate(options);
  std::vector<Layer> layers;
  if (!(z_max > z_min)) return layers;
  const double h = options.layer_height_mm;
  const double h0 = options.first_layer_height_mm.value_or(h);
  const double extent = z_max - z_min;
  double count_d = 1.0;
  if (extent > h0 + kLayerSliverMm) count_d += std::ceil((extent - h0 - kLayerSliverMm) / h);
  if (!(count_d <= static_cast<double>(options.max_layers))) {
    // Say what to change: a layer height that fits, or, when even that would be absurd, that
    // the part's height is the problem (wrong units or scale).
    const double fitting_h = extent / static_cast<double>(options.max_layers);
    const std::string advice =
        fitting_h <= kMaxSensibleLayerMm
            ? "a layer height of at least " + format_fixed(fitting_h, 6) + " mm fits"
            : "the part is " + format_g(extent) +
                  " mm tall along the slicing direction: check the mesh's units and scale";
    throw InputError(Param::LayerHeight, "",
                     "would need " + format_g(count_d) + " layers for an extent of " +
                         format_g(extent) + " mm (limit " + std::to_string(options.max_layers) +
                         "); " + advice);
  }
  const auto count = static_cast<std::size_t>(count_d);
  layers.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    Layer& layer = layers[i];
    layer.index = static_cast<int>(i);
    // Computed from the index, not accumulated, so heights carry no summed rounding error.
    layer.z_bottom = i == 0 ? z_min : z_min + h0 + static_cast<double>(i - 1) * h;
    layer.z_top = i == 0 ? z_min + h0 : z_min + h0 + static_cast<double>(i) * h;
    layer.z_slice = 0.5 * (layer.z_bottom + layer.z_top);
  }
  return layers;
}

}  // namespace vgrade
