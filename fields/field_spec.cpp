#include "fields/field_spec.hpp"

#include <type_traits>

namespace vgrade::fields {

namespace {

void append_key(KeyWriter& k, const RegionField& f) {
  const auto& [mesh, value, blend_mm, continuity] = f;
  k.text(mesh);
  k.number(value);
  k.number(blend_mm);
  k.tag(static_cast<char>(continuity));
}

void append_key(KeyWriter& k, const RampField& f) {
  const auto& [mesh, d_from_mm, d_to_mm, value_from, value_to, clamp, continuity] = f;
  k.text(mesh);
  k.number(d_from_mm);
  k.number(d_to_mm);
  k.number(value_from);
  k.number(value_to);
  k.flag(clamp);
  k.tag(static_cast<char>(continuity));
}

void append_key(KeyWriter& k, const ExpressionField& f) {
  const auto& [expression, constants, distance_band_mm] = f;
  k.text(expression);
  for (const auto& [name, value] : constants) {
    k.text(name);
    k.number(value);
  }
  k.number(distance_band_mm);
}

void append_key(KeyWriter& k, const VolumeField& f) {
  const auto& [file, grid, transform] = f;
  k.text(file.string());
  k.text(grid);
  k.bytes(&transform, sizeof transform);
}

void append_key(KeyWriter& k, const ImageField& f) {
  const auto& [file, origin, u_axis, v_axis, direction, width_mm, height_mm, depth_mm,
               value_black, value_white] = f;
  k.text(file.string());
  k.vec(origin);
  k.vec(u_axis);
  k.vec(v_axis);
  k.vec(direction);
  k.number(width_mm);
  k.number(height_mm);
  k.number(depth_mm);
  k.number(value_black);
  k.number(value_white);
}

}  // namespace

void append_key(KeyWriter& k, const ChannelSpec& channel) {
  const auto& [name, unit, nominal, resolve, tolerance, fields] = channel;
  k.text(name);
  k.text(unit);
  k.number(nominal);
  k.tag(static_cast<char>(resolve));
  k.number(tolerance);
  for (const FieldSpec& f : fields) {
    const auto& [field_name, kind] = f;
    k.text(field_name);
    k.tag(static_cast<char>(kind.index()));
    std::visit([&k](const auto& spec) { append_key(k, spec); }, kind);
  }
  k.tag('|');
}

void append_grid_key(KeyWriter& k, const SdfSettings& s) {
  k.number(s.voxel_mm);
  k.number(s.exterior_band_voxels);
  k.number(s.interior_band_voxels);
  k.flag(s.fill_interior);
  k.flag(s.exact_distances);
}

void append_key(KeyWriter& k, const SdfSettings& s) {
  const auto& [voxel_mm, exterior_band_voxels, interior_band_voxels, fill_interior,
               exact_sections, exact_distances, mesh_voxel_mm] = s;
  append_grid_key(k, s);
  k.flag(exact_sections);
  for (const auto& [name, v] : mesh_voxel_mm) {
    k.text(name);
    k.number(v);
  }
}

}  // namespace vgrade::fields
