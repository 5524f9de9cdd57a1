#include "fields/field_set.hpp"

#include <set>

#include "fields/field_set_impl.hpp"

// The field set is split by phase: field_set_compile.cpp (fields compiled and checked, bands,
// budget), field_set_sections.cpp (exact sections and their jumps), field_set_sampling.cpp.

namespace vgrade::fields {

using namespace field_set_impl;

double continuity_shape(Continuity c, double t) {
  t = std::clamp(t, 0.0, 1.0);
  switch (c) {
    case Continuity::Linear: return t;
    case Continuity::Smoothstep: return t * t * (3.0 - 2.0 * t);
    case Continuity::Smootherstep: return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
  }
  return t;
}

// ---------------------------------------------------------------------------------------------

FieldSet::FieldSet() : impl_(std::make_unique<Impl>()) {}
FieldSet::FieldSet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FieldSet::~FieldSet() = default;
FieldSet::FieldSet(FieldSet&&) noexcept = default;
FieldSet& FieldSet::operator=(FieldSet&&) noexcept = default;

const FieldSet::Impl& FieldSet::impl() const {
  if (!impl_) throw InternalError("FieldSet: moved-from");
  return *impl_;
}
std::size_t FieldSet::channel_count() const { return impl().channels.size(); }
const ChannelSpec& FieldSet::channel(std::size_t i) const { return impl().channels.at(i).spec; }
std::optional<std::size_t> FieldSet::find_channel(const std::string& name) const {
  const auto& chs = impl().channels;
  for (std::size_t i = 0; i < chs.size(); ++i)
    if (chs[i].spec.name == name) return i;
  return std::nullopt;
}
std::vector<std::string> FieldSet::sdf_names() const { return impl().sdf_names; }
const SdfGrid& FieldSet::sdf(const std::string& name) const {
  const int i = impl().sdf_index(name);
  if (i < 0) throw InputError("", name, "no distance grid for part '" + name + "'");
  return impl().sdfs[static_cast<std::size_t>(i)];
}
const FieldSetReport& FieldSet::report() const { return impl().report; }

double FieldSet::finest_grid_voxel_mm() const {
  double h = 0.0;
  for (const SdfGrid& g : impl().sdfs) h = h == 0.0 ? g.voxel_mm() : std::min(h, g.voxel_mm());
  return h;
}

namespace {

// Builds each referenced mesh's grid once, in name order.
void build_grids(PreparedFields& prep, const SdfSettings& settings,
                 const FieldSetOptions& options, const ProgressFn& progress) {
  auto& im = prep.im;
  auto& needs = prep.needs;
  auto& bands = prep.bands;
  std::size_t built = 0;
  for (const auto& [name, n] : needs) {
    SdfSettings st = settings;
    st.voxel_mm = settings.voxel_for(name);
    st.exterior_band_voxels = bands[name].first;
    st.interior_band_voxels = bands[name].second;
    SdfBuildReport rep;
    ProgressFn sub;
    if (progress) {
      const double base = static_cast<double>(built) / needs.size();
      const double span = 1.0 / needs.size();
      sub = [&progress, base, span](std::string_view stage, double f) {
        return progress(stage, base + span * f);
      };
    }
    VoxelBudget one = options.budget;
    im->sdfs.push_back(options.build_grid ? options.build_grid(*n.mesh, st, name, &rep, sub, one)
                                          : build_sdf(*n.mesh, st, name, &rep, sub, one));
    im->sdf_names.push_back(name);
    for (const auto& w : rep.warnings) im->report.warnings.push_back(w);
    im->report.sdfs.push_back(std::move(rep));
    ++built;
  }
}

// Resolves the part names of every field to grid and section indices, and derives what each
// channel reads and where it may jump.
void resolve_indices(FieldSet::Impl& im, const std::vector<std::vector<std::string>>& field_parts,
                     const std::vector<std::vector<std::vector<std::string>>>& expr_parts) {
  for (std::size_t c = 0; c < im.channels.size(); ++c) {
    CompiledChannel& cc = im.channels[c];
    std::set<int> used, used_sections;
    for (std::size_t i = 0; i < cc.fields.size(); ++i) {
      CompiledField& f = cc.fields[i];
      if (f.section >= 0) {
        f.section = im.section_index(field_parts[c][i]);
        used_sections.insert(f.section);
      } else if (f.kind == Kind::Region || f.kind == Kind::Ramp) {
        f.sdf = im.sdf_index(field_parts[c][i]);
        used.insert(f.sdf);
        if (f.sign_section >= 0) {
          f.sign_section = im.section_index(field_parts[c][i]);
          if (f.sign_section < 0) throw InternalError("build_field_set: unresolved section");
          cc.planar = true;
          if (f.kind == Kind::Ramp && jumps_at_surface(f.ramp))
            used_sections.insert(f.sign_section);
        }
      } else if (f.kind == Kind::Expression) {
        auto& e = im.expressions[static_cast<std::size_t>(f.expression)];
        for (std::size_t k = 0; k < e.distance_vars.size(); ++k) {
          e.distance_vars[k].second = im.sdf_index(expr_parts[c][i][k]);
          used.insert(e.distance_vars[k].second);
        }
      }
    }
    for (int g : used)
      if (g < 0) throw InternalError("build_field_set: unresolved distance grid");
    for (int g : used_sections)
      if (g < 0) throw InternalError("build_field_set: unresolved section");
    cc.sdfs.assign(used.begin(), used.end());
    cc.sections.assign(used_sections.begin(), used_sections.end());
    cc.planar = cc.planar || !cc.sections.empty();
    cc.piecewise_constant =
        !cc.fields.empty() && std::all_of(cc.fields.begin(), cc.fields.end(),
                                          [](const CompiledField& f) { return f.section >= 0; });
  }
}

}  // namespace

void check_field_set(const std::vector<ChannelSpec>& channels,
                     const std::map<std::string, const TriangleMesh*>& meshes,
                     const SdfSettings& settings, const std::string& build_part_name,
                     const FieldSetOptions& options, std::vector<std::string>* warnings) {
  PreparedFields prep = prepare_fields(channels, meshes, settings, build_part_name, options);
  if (warnings)
    for (auto& w : prep.im->report.warnings) warnings->push_back(std::move(w));
}

FieldSet build_field_set(const std::vector<ChannelSpec>& channels,
                         const std::map<std::string, const TriangleMesh*>& meshes,
                         const SdfSettings& settings, const std::string& build_part_name,
                         const FieldSetOptions& options, const ProgressFn& progress) {
  PreparedFields prep = prepare_fields(channels, meshes, settings, build_part_name, options);
  build_grids(prep, settings, options, progress);
  index_sections(*prep.im, prep.field_parts, options);
  resolve_indices(*prep.im, prep.field_parts, prep.expr_parts);
  return FieldSet(std::move(prep.im));
}

}  // namespace vgrade::fields
