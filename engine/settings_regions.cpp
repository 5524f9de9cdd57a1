#include "engine/settings_regions.hpp"

#include <cmath>

#include "core/error.hpp"
#include "engine/polygon_ops.hpp"

namespace vgrade {
namespace {

ExPolygons drop_small(ExPolygons polys, double min_area_mm2) {
  std::erase_if(polys, [&](const ExPolygon& p) { return area(p) < min_area_mm2; });
  return polys;
}

}  // namespace

void SettingsRegion::validate(const std::string& source) const {
  const SettingsOverrides& o = overrides;
  if (o.infill_density &&
      (!std::isfinite(*o.infill_density) || *o.infill_density < 0.0 || *o.infill_density > 1.0))
    throw InputError(source, "infill_density", "must be in [0, 1]");
  if (o.infill_angle_deg && !std::isfinite(*o.infill_angle_deg))
    throw InputError(source, "infill_angle_deg", "must be a finite number");
  if (o.perimeters && (*o.perimeters < 0 || *o.perimeters > 100))
    throw InputError(source, "perimeters", "must be in [0, 100]");
}

InfillSplit split_infill_area(const ExPolygons& infill_area,
                              std::span<const SettingsRegion> regions, std::size_t layer,
                              double min_area_mm2) {
  InfillSplit out;
  out.pieces.resize(regions.size());
  ExPolygons rest = infill_area;
  for (std::size_t r = 0; r < regions.size() && !rest.empty(); ++r) {
    if (layer >= regions[r].layers.size())
      throw InternalError("split_infill_area: settings region '" + regions[r].name +
                          "' has fewer layers than the build");
    const ExPolygons& section = regions[r].layers[layer];
    if (section.empty()) continue;
    out.pieces[r] = drop_small(intersection_ex(rest, section), min_area_mm2);
    rest = difference_ex(rest, section);
  }
  out.base = drop_small(std::move(rest), min_area_mm2);
  return out;
}

}  // namespace vgrade
