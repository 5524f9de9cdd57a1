// Exact sections in a FieldSet: which parts get them, their index, and the jumps they cause.
#include <set>

#include "core/parallel.hpp"
#include "fields/field_set_impl.hpp"

namespace vgrade::fields {

namespace field_set_impl {

bool jumps_at_surface(const RampField& r) {
  if (r.d_from_mm == r.d_to_mm) return r.d_from_mm == 0.0;
  return !r.clamp && (r.d_from_mm == 0.0 || r.d_to_mm == 0.0);
}

void index_sections(FieldSet::Impl& im, const std::vector<std::vector<std::string>>& field_parts,
                    const FieldSetOptions& options) {
  std::set<std::string> sectioned;
  for (std::size_t c = 0; c < im.channels.size(); ++c)
    for (std::size_t i = 0; i < im.channels[c].fields.size(); ++i)
      if (im.channels[c].fields[i].section >= 0 || im.channels[c].fields[i].sign_section >= 0)
        sectioned.insert(field_parts[c][i]);
  if (!sectioned.empty()) {
    const PlanarSections& ps = *options.sections;
    im.to_slicing = ps.to_slicing;
    im.plane_z = ps.plane_z;
    for (const std::string& name : sectioned) {
      const std::vector<ExPolygons>& layers = ps.parts.at(name);
      if (layers.size() != ps.plane_z.size())
        throw InternalError("build_field_set: part '" + name + "' has " +
                            std::to_string(layers.size()) + " sections for " +
                            std::to_string(ps.plane_z.size()) + " planes");
      std::vector<PlanarRegion> regions(layers.size());
      for_each_range(layers.size(), [&](std::size_t b, std::size_t e) {
        for (std::size_t l = b; l < e; ++l) regions[l] = PlanarRegion(layers[l]);
      }, auto_policy(layers.size(), 8), 8);
      SectionReport rep;
      rep.mesh = name;
      for (const PlanarRegion& r : regions) {
        rep.layers += r.empty() ? 0 : 1;
        rep.edges += r.edge_count();
      }
      im.section_names.push_back(name);
      im.sections.push_back(std::move(regions));
      im.report.sections.push_back(std::move(rep));
    }
  }
}

}  // namespace field_set_impl

using namespace field_set_impl;

bool FieldSet::piecewise_constant(std::size_t channel) const {
  return impl().channels.at(channel).piecewise_constant;
}

bool FieldSet::has_sections(std::size_t channel) const {
  return !impl().channels.at(channel).sections.empty();
}

void FieldSet::section_crossings(std::size_t channel, Vec3 a, Vec3 b, int layer,
                                 std::vector<double>& t) const {
  const Impl& im = impl();
  const CompiledChannel& ch = im.channels.at(channel);
  if (ch.sections.empty()) return;
  const Vec2 pa = im.on_plane(a, layer), pb = im.on_plane(b, layer);
  for (int g : ch.sections)
    im.sections[static_cast<std::size_t>(g)][static_cast<std::size_t>(layer)].crossings(pa, pb,
                                                                                         t);
}

std::vector<std::string> parts_for_sections(
    const std::vector<ChannelSpec>& channels,
    const std::map<std::string, const TriangleMesh*>& meshes, const SdfSettings& settings,
    const std::string& build_part_name) {
  if (!settings.exact_sections) return {};
  // Regions without a blend on any part; ramps and blends (which only take the sign) on
  // children and settings parts: toolpaths lie inside the build part anyway.
  std::set<std::string> names;
  for (const ChannelSpec& ch : channels)
    for (const FieldSpec& f : ch.fields) {
      if (const auto* r = std::get_if<RegionField>(&f.kind)) {
        if (r->blend_mm == 0.0 || r->mesh != build_part_name) names.insert(r->mesh);
      } else if (const auto* m = std::get_if<RampField>(&f.kind)) {
        if (!m->mesh.empty() && m->mesh != build_part_name) names.insert(m->mesh);
      }
    }
  std::vector<std::string> out;
  for (const std::string& n : names) {
    const auto it = meshes.find(n);
    if (it != meshes.end() && it->second && analyze_topology(*it->second).closed())
      out.push_back(n);
  }
  return out;
}

}  // namespace vgrade::fields
