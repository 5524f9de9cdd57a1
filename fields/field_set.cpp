#include "fields/field_set.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>
#include <set>

#include <muParser.h>
#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/parallel.hpp"
#include "fields/gray_image.hpp"
#include "fields/planar_region.hpp"
#include "fields/sdf_grid_impl.hpp"

namespace vgrade::fields {

namespace {

std::string field_path(const ChannelSpec& ch, std::size_t i) {
  return "channels." + ch.name + ".fields[" + std::to_string(i) + "]";
}

std::string variable_name(const std::string& part) {
  std::string s = "d_";
  for (char c : part)
    s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  return s;
}

double mu_clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }
double mu_smoothstep(double e0, double e1, double x) {
  if (e0 == e1) return x < e0 ? 0.0 : 1.0;
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// muParser keeps some static state (locale, default operators); serialise set-up, evaluation
// stays per instance.
std::mutex& parser_setup_mutex() {
  static std::mutex m;
  return m;
}

void define_common(mu::Parser& p, const std::map<std::string, double>& constants) {
  p.DefineFun("clamp", mu_clamp);
  p.DefineFun("smoothstep", mu_smoothstep);
  for (const auto& [name, value] : constants) p.DefineConst(name, value);
}

}  // namespace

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

namespace {

enum class Kind { Region, Ramp, Expression, Volume, Image };

struct CompiledField {
  Kind kind = Kind::Region;
  int sdf = -1;      // region / ramp
  int section = -1;  // region evaluated from exact sections (index into Impl::sections)
  int sign_section = -1;  // ramp or blended region: the sign of d from this exact section
  RegionField region;
  RampField ramp;
  int expression = -1;  // index into Impl::expressions
  int volume = -1;
  int image = -1;
};

struct CompiledChannel {
  ChannelSpec spec;
  std::vector<CompiledField> fields;
  std::vector<int> sdfs;      // distance grids this channel reads (sorted, unique)
  std::vector<int> sections;  // exact sections whose boundary this channel jumps at
  bool planar = false;        // some field reads an exact section (points go to the plane)
  bool piecewise_constant = false;  // every field is a section region
};

struct CompiledExpression {
  std::string path;  // for messages
  std::string text;
  std::map<std::string, double> constants;
  std::vector<std::pair<std::string, int>> distance_vars;  // variable name → sdf index
  double distance_band_mm = 0.0;  // as asked for; 0 = the grid's default band
};

struct LoadedVolume {
  openvdb::FloatGrid::Ptr grid;
  Affine3 job_to_grid_world;
  openvdb::CoordBBox active;
};

struct LoadedImage {
  GrayImage image;
  Vec3 origin;
  Affine3 job_to_unit;  // job point − origin ↦ (s, t, r)
  double value_black = 0.0, value_white = 1.0;
};

}  // namespace

struct FieldSet::Impl {
  std::vector<std::string> sdf_names;  // sorted
  std::vector<SdfGrid> sdfs;           // parallel to sdf_names
  std::vector<CompiledChannel> channels;
  std::vector<CompiledExpression> expressions;
  std::vector<LoadedVolume> volumes;
  std::vector<LoadedImage> images;
  // Exact sections: per sectioned part (sorted names), one region per layer.
  std::vector<std::string> section_names;
  std::vector<std::vector<PlanarRegion>> sections;
  Affine3 to_slicing;
  std::vector<double> plane_z;
  FieldSetReport report;

  int section_index(const std::string& name) const {
    auto it = std::lower_bound(section_names.begin(), section_names.end(), name);
    return (it != section_names.end() && *it == name)
               ? static_cast<int>(it - section_names.begin())
               : -1;
  }

  /// The point in the slicing frame, checked to lie on the layer's plane.
  Vec2 on_plane(Vec3 p, int layer) const {
    if (layer < 0 || static_cast<std::size_t>(layer) >= plane_z.size())
      throw InternalError("FieldSet: layer " + std::to_string(layer) + " has no sections");
    const Vec3 q = to_slicing.apply(p);
    const double z = plane_z[static_cast<std::size_t>(layer)];
    if (!(std::fabs(q.z - z) <= 1e-6 + 1e-9 * std::fabs(z)))
      throw InternalError("FieldSet: a sample of layer " + std::to_string(layer) +
                          " lies off the layer's plane (z " + format_g(q.z) + " vs " +
                          format_g(z) + ")");
    return {q.x, q.y};
  }

  int sdf_index(const std::string& name) const {
    auto it = std::lower_bound(sdf_names.begin(), sdf_names.end(), name);
    return (it != sdf_names.end() && *it == name) ? static_cast<int>(it - sdf_names.begin()) : -1;
  }
};

struct Sampler::State {
  const FieldSet::Impl* set = nullptr;
  std::vector<SdfGrid::Accessor> sdf;
  std::vector<CachedTrilinear> volume;
  std::vector<std::unique_ptr<mu::Parser>> parsers;
  double x = 0, y = 0, z = 0, layer = 0;
  Vec2 planar;                              // current point in the slicing frame (sections)
  std::vector<double> d_now;                // current point's distance per sdf
  std::vector<std::vector<double>> d_block; // per sdf, distances over a block of points
  std::vector<double> paint_v, paint_w;     // FirstWins stack, sized to the longest channel
};

Sampler::Sampler(const FieldSet& set) : state_(std::make_unique<State>()) {
  const FieldSet::Impl& im = set.impl();
  State& s = *state_;
  s.set = &im;
  s.sdf.reserve(im.sdfs.size());
  for (const SdfGrid& g : im.sdfs) s.sdf.emplace_back(g);
  s.volume.reserve(im.volumes.size());
  for (const LoadedVolume& v : im.volumes) s.volume.emplace_back(v.grid->tree());
  s.d_now.assign(im.sdfs.size(), 0.0);
  s.d_block.assign(im.sdfs.size(), {});
  std::size_t longest = 0;
  for (const CompiledChannel& ch : im.channels) longest = std::max(longest, ch.fields.size());
  s.paint_v.assign(longest, 0.0);
  s.paint_w.assign(longest, 0.0);
  std::lock_guard<std::mutex> lock(parser_setup_mutex());
  for (const CompiledExpression& e : im.expressions) {
    auto p = std::make_unique<mu::Parser>();
    define_common(*p, e.constants);
    p->DefineVar("x", &s.x);
    p->DefineVar("y", &s.y);
    p->DefineVar("z", &s.z);
    p->DefineVar("layer", &s.layer);
    for (const auto& [name, idx] : e.distance_vars) p->DefineVar(name, &s.d_now[idx]);
    p->SetExpr(e.text);
    try {
      p->Eval();  // parse now, not on the hot path
    } catch (const mu::Parser::exception_type& err) {
      throw InternalError(e.path + ": expression failed after validation: " + err.GetMsg());
    }
    s.parsers.push_back(std::move(p));
  }
}
Sampler::~Sampler() = default;
Sampler::Sampler(Sampler&&) noexcept = default;
Sampler& Sampler::operator=(Sampler&&) noexcept = default;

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

namespace {

// The field's distance at the current point: the grid's, with its sign from the part's exact
// section where there is one (so inside and outside agree with the section regions exactly).
double signed_distance(const FieldSet::Impl& im, const CompiledField& f, const Sampler::State& s) {
  const double d = s.d_now[static_cast<std::size_t>(f.sdf)];
  if (f.sign_section < 0) return d;
  const auto layer = static_cast<std::size_t>(s.layer);
  return im.sections[static_cast<std::size_t>(f.sign_section)][layer].contains(s.planar)
             ? -std::fabs(d)
             : std::fabs(d);
}

// Whether a ramp's value jumps where d crosses 0 (the part's surface).
bool jumps_at_surface(const RampField& r) {
  if (r.d_from_mm == r.d_to_mm) return r.d_from_mm == 0.0;
  return !r.clamp && (r.d_from_mm == 0.0 || r.d_to_mm == 0.0);
}

// Value and weight of one field at the sampler's current point (x, y, z, d_now set).
bool eval_field(const FieldSet::Impl& im, const CompiledField& f, Sampler::State& s, Vec3 p,
                double& v, double& w) {
  switch (f.kind) {
    case Kind::Region: {
      v = f.region.value;
      if (f.section >= 0) {
        const auto layer = static_cast<std::size_t>(s.layer);
        w = im.sections[static_cast<std::size_t>(f.section)][layer].contains(s.planar) ? 1.0
                                                                                      : 0.0;
        return w > 0.0;
      }
      const double d = signed_distance(im, f, s);
      const double half = 0.5 * f.region.blend_mm;
      v = f.region.value;
      if (half <= 0.0) {
        w = d <= 0.0 ? 1.0 : 0.0;
      } else {
        w = continuity_shape(f.region.continuity, (half - d) / f.region.blend_mm);
      }
      return w > 0.0;
    }
    case Kind::Ramp: {
      const RampField& r = f.ramp;
      const double d = signed_distance(im, f, s);
      double t;
      if (r.d_to_mm == r.d_from_mm) {
        t = d < r.d_from_mm ? 0.0 : 1.0;
      } else {
        t = (d - r.d_from_mm) / (r.d_to_mm - r.d_from_mm);
        if ((t < 0.0 || t > 1.0) && !r.clamp) {
          w = 0.0;
          return false;
        }
      }
      v = r.value_from + continuity_shape(r.continuity, t) * (r.value_to - r.value_from);
      w = 1.0;
      return true;
    }
    case Kind::Expression: {
      v = s.parsers[static_cast<std::size_t>(f.expression)]->Eval();
      w = std::isfinite(v) ? 1.0 : 0.0;
      return w > 0.0;
    }
    case Kind::Volume: {
      const LoadedVolume& vol = im.volumes[static_cast<std::size_t>(f.volume)];
      const Vec3 q = vol.job_to_grid_world.apply(p);
      const openvdb::Vec3d ijk = vol.grid->transform().worldToIndex(openvdb::Vec3d(q.x, q.y, q.z));
      const auto& lo = vol.active.min();
      const auto& hi = vol.active.max();
      if (vol.active.empty() || ijk[0] < lo[0] || ijk[1] < lo[1] || ijk[2] < lo[2] ||
          ijk[0] > hi[0] || ijk[1] > hi[1] || ijk[2] > hi[2]) {
        w = 0.0;
        return false;
      }
      v = s.volume[static_cast<std::size_t>(f.volume)].sample(ijk[0], ijk[1], ijk[2]);
      w = 1.0;
      return true;
    }
    case Kind::Image: {
      const LoadedImage& img = im.images[static_cast<std::size_t>(f.image)];
      const Vec3 u = img.job_to_unit.apply_linear(p - img.origin);
      if (!(u.x >= 0.0 && u.x <= 1.0 && u.y >= 0.0 && u.y <= 1.0 && u.z >= 0.0 && u.z <= 1.0)) {
        w = 0.0;
        return false;
      }
      const double px = u.x * img.image.width - 0.5;
      const double py = (1.0 - u.y) * img.image.height - 0.5;
      const double g = img.image.bilinear(px, py);
      v = img.value_black + g * (img.value_white - img.value_black);
      w = 1.0;
      return true;
    }
  }
  return false;
}

}  // namespace

void FieldSet::sample(std::size_t channel, std::span<const Vec3> pts, int layer,
                      std::span<double> out, Sampler& sampler) const {
  const Impl& im = impl();
  if (channel >= im.channels.size()) throw InternalError("FieldSet::sample: bad channel index");
  if (out.size() != pts.size()) throw InternalError("FieldSet::sample: size mismatch");
  Sampler::State& s = sampler.state();
  if (s.set != &im) throw InternalError("FieldSet::sample: sampler of another FieldSet");
  const CompiledChannel& ch = im.channels[channel];
  const double nominal = ch.spec.nominal;
  const Resolve rule = ch.spec.resolve;
  s.layer = layer;
  constexpr std::size_t kBlock = 256;
  for (std::size_t b = 0; b < pts.size(); b += kBlock) {
    const std::size_t n = std::min(kBlock, pts.size() - b);
    const auto block = pts.subspan(b, n);
    for (int g : ch.sdfs) {
      auto& buf = s.d_block[static_cast<std::size_t>(g)];
      buf.resize(kBlock);
      s.sdf[static_cast<std::size_t>(g)].distance(block, std::span<double>(buf.data(), n));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p = block[i];
      s.x = p.x;
      s.y = p.y;
      s.z = p.z;
      for (int g : ch.sdfs)
        s.d_now[static_cast<std::size_t>(g)] = s.d_block[static_cast<std::size_t>(g)][i];
      if (ch.planar) s.planar = im.on_plane(p, layer);
      double result = nominal;
      double v = 0.0, w = 0.0;
      switch (rule) {
        case Resolve::FirstWins: {
          // Only fields down to the first opaque one (w = 1) can show: evaluate top-down until
          // then, paint bottom-up. An opaque field sets the value exactly.
          std::size_t m = 0;
          for (const CompiledField& f : ch.fields) {
            if (!eval_field(im, f, s, p, v, w)) continue;
            s.paint_v[m] = v;
            s.paint_w[m] = w;
            ++m;
            if (w >= 1.0) break;
          }
          while (m-- > 0)
            result = s.paint_w[m] >= 1.0 ? s.paint_v[m]
                                         : result + s.paint_w[m] * (s.paint_v[m] - result);
          break;
        }
        case Resolve::Max:
        case Resolve::Min: {
          bool any = false;
          for (const CompiledField& f : ch.fields) {
            if (!eval_field(im, f, s, p, v, w)) continue;
            const double e = nominal + w * (v - nominal);
            if (!any) result = e;
            else result = rule == Resolve::Max ? std::max(result, e) : std::min(result, e);
            any = true;
          }
          break;
        }
        case Resolve::Average: {
          double sw = 0.0, swv = 0.0;
          for (const CompiledField& f : ch.fields)
            if (eval_field(im, f, s, p, v, w)) {
              sw += w;
              swv += w * v;
            }
          result = (swv + std::max(0.0, 1.0 - sw) * nominal) / std::max(1.0, sw);
          break;
        }
        case Resolve::Add:
          for (const CompiledField& f : ch.fields)
            if (eval_field(im, f, s, p, v, w)) result += w * v;
          break;
        case Resolve::Multiply:
          for (const CompiledField& f : ch.fields)
            if (eval_field(im, f, s, p, v, w)) result *= 1.0 + w * (v - 1.0);
          break;
      }
      out[b + i] = result;
    }
  }
}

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

double FieldSet::finest_grid_voxel_mm() const {
  double h = 0.0;
  for (const SdfGrid& g : impl().sdfs) h = h == 0.0 ? g.voxel_mm() : std::min(h, g.voxel_mm());
  return h;
}

void FieldSet::sample_sdf(const std::string& name, std::span<const Vec3> pts,
                          std::span<double> out, Sampler& sampler) const {
  const int g = impl().sdf_index(name);
  if (g < 0) throw InputError("", name, "no distance grid for part '" + name + "'");
  if (out.size() != pts.size()) throw InternalError("FieldSet::sample_sdf: size mismatch");
  sampler.state().sdf[static_cast<std::size_t>(g)].distance(pts, out);
}

void FieldSet::sample_sdf_gradient(const std::string& name, std::span<const Vec3> pts,
                                   std::span<Vec3> out, Sampler& sampler) const {
  const int g = impl().sdf_index(name);
  if (g < 0) throw InputError("", name, "no distance grid for part '" + name + "'");
  if (out.size() != pts.size()) throw InternalError("FieldSet::sample_sdf_gradient: size");
  auto& acc = sampler.state().sdf[static_cast<std::size_t>(g)];
  for (std::size_t i = 0; i < pts.size(); ++i) out[i] = acc.gradient(pts[i]);
}

std::vector<double> FieldSet::sample_parallel(std::size_t channel, std::span<const Vec3> pts,
                                              int layer) const {
  std::vector<double> out(pts.size());
  for_each_range(pts.size(), [&](std::size_t b, std::size_t e) {
    Sampler s(*this);
    sample(channel, pts.subspan(b, e - b), layer, std::span<double>(out).subspan(b, e - b), s);
  }, auto_policy(pts.size(), 2048), 2048);
  return out;
}

// ---------------------------------------------------------------------------------------------

namespace {

struct MeshNeed {
  const TriangleMesh* mesh = nullptr;
  double exterior_mm = 0.0;  // distance outside that must be resolved
  double interior_mm = 0.0;  // distance inside that must be resolved
};

const TriangleMesh* find_mesh(const std::map<std::string, const TriangleMesh*>& meshes,
                              const std::string& name, const std::string& path) {
  auto it = meshes.find(name);
  if (it == meshes.end() || !it->second) {
    std::string known;
    for (const auto& [k, m] : meshes) known += (known.empty() ? "" : ", ") + k;
    throw InputError("", path, "no part named '" + name + "' (parts: " +
                                   (known.empty() ? "none" : known) + ")");
  }
  return it->second;
}

void need_distance(std::map<std::string, MeshNeed>& needs, const std::string& name,
                   const TriangleMesh* mesh, double lo_mm, double hi_mm) {
  MeshNeed& n = needs[name];
  n.mesh = mesh;
  n.exterior_mm = std::max(n.exterior_mm, std::max(0.0, hi_mm));
  n.interior_mm = std::max(n.interior_mm, std::max(0.0, -lo_mm));
}

CompiledExpression compile_expression(const ExpressionField& e, const std::string& path,
                                      const std::map<std::string, const TriangleMesh*>& meshes,
                                      const std::string& build_part,
                                      std::map<std::string, MeshNeed>& needs,
                                      std::vector<std::string>& distance_parts) {
  CompiledExpression c;
  c.path = path;
  c.text = e.expression;
  c.constants = e.constants;
  c.distance_band_mm = e.distance_band_mm;
  if (e.expression.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError("", path + ".expression", "empty expression");
  // Every part's distance is a candidate variable; only those used get a grid.
  std::map<std::string, std::string> var_to_part;
  for (const auto& [part, mesh] : meshes)
    if (mesh) var_to_part.emplace(variable_name(part), part);
  if (meshes.count(build_part)) var_to_part.emplace("d", build_part);
  double dummy = 0.0;
  mu::Parser p;
  std::set<std::string> used;
  {
    std::lock_guard<std::mutex> lock(parser_setup_mutex());
    try {
      define_common(p, e.constants);
      for (const char* v : {"x", "y", "z", "layer"}) p.DefineVar(v, &dummy);
      for (const auto& [var, part] : var_to_part) p.DefineVar(var, &dummy);
      p.SetExpr(e.expression);
      for (const auto& [var, ptr] : p.GetUsedVar()) used.insert(var);
      p.Eval();
    } catch (const mu::Parser::exception_type& err) {
      if (err.GetCode() == mu::ecUNASSIGNABLE_TOKEN) {
        std::string known = "x, y, z, layer";
        for (const auto& [var, part] : var_to_part) known += ", " + var;
        for (const auto& [k, v] : e.constants) known += ", " + k;
        throw InputError("", path + ".expression",
                         "unknown variable " + err.GetToken() + " (known: " + known + ")");
      }
      throw InputError("", path + ".expression", err.GetMsg());
    }
  }
  for (const std::string& var : used) {
    auto it = var_to_part.find(var);
    if (it == var_to_part.end()) continue;  // x, y, z, layer
    need_distance(needs, it->second, meshes.at(it->second), -e.distance_band_mm,
                  e.distance_band_mm);
    c.distance_vars.emplace_back(var, -1);
    distance_parts.push_back(it->second);
  }
  return c;
}

LoadedVolume load_volume(const VolumeField& v, const std::string& path) {
  LoadedVolume out;
  const std::string file = v.file.string();
  if (!std::filesystem::exists(v.file)) throw InputError(file, path + ".file", "file not found");
  try {
    openvdb::io::File f(file);
    f.open(false);
    std::string name = v.grid;
    if (name.empty()) {
      auto metas = f.readAllGridMetadata();
      for (const auto& m : *metas)
        if (m->isType<openvdb::FloatGrid>()) {
          name = m->getName();
          break;
        }
      if (name.empty()) throw InputError(file, path + ".grid", "the file holds no float grid");
    } else if (!f.hasGrid(name)) {
      throw InputError(file, path + ".grid", "no grid named '" + name + "' in the file");
    }
    openvdb::GridBase::Ptr base = f.readGrid(name);
    f.close();
    out.grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!out.grid)
      throw InputError(file, path + ".grid",
                       "grid '" + name + "' is " + base->valueType() + ", not float");
  } catch (const openvdb::Exception& e) {
    throw InputError(file, path + ".file", std::string("cannot read VDB: ") + e.what());
  }
  if (std::fabs(v.transform.determinant()) < 1e-12)
    throw InputError(file, path + ".transform", "transform is singular");
  out.job_to_grid_world = v.transform.inverse();
  out.active = out.grid->evalActiveVoxelBoundingBox();
  return out;
}

LoadedImage load_image(const ImageField& f, const std::string& path) {
  LoadedImage out;
  out.image = read_gray_png(f.file, path + ".file");
  out.origin = f.origin;
  out.value_black = f.value_black;
  out.value_white = f.value_white;
  if (!(f.width_mm > 0) || !(f.height_mm > 0) || !(f.depth_mm > 0))
    throw InputError("", path, "width_mm, height_mm and depth_mm must be positive");
  const Vec3 cu = normalized(f.u_axis) * f.width_mm;
  const Vec3 cv = normalized(f.v_axis) * f.height_mm;
  const Vec3 cw = normalized(f.direction) * f.depth_mm;
  Affine3 m;  // unit box → job offsets: columns are the three edges
  m.linear = {cu.x, cv.x, cw.x, cu.y, cv.y, cw.y, cu.z, cv.z, cw.z};
  const double det = m.determinant();
  if (!(std::fabs(det) > 1e-9 * f.width_mm * f.height_mm * f.depth_mm))
    throw InputError("", path, "u_axis, v_axis and direction must be linearly independent");
  out.job_to_unit = m.inverse();
  return out;
}

// Band widths (voxels) of one mesh at voxel size `voxel_mm`: the settings' widths, widened so
// the distances the fields need (mm) lie inside the band.
std::pair<double, double> band_voxels(const MeshNeed& n, const SdfSettings& st, double voxel_mm,
                                      bool widen) {
  double ext = st.exterior_band_voxels, in = st.interior_band_voxels;
  if (widen) {
    ext = std::max(ext, std::ceil(n.exterior_mm / voxel_mm) + 1.0);
    in = std::max(in, std::ceil(n.interior_mm / voxel_mm) + 1.0);
  }
  return {ext, in};
}

std::uint64_t mesh_voxels(const MeshNeed& n, const SdfSettings& st, double voxel_mm, bool widen) {
  const auto [ext, in] = band_voxels(n, st, voxel_mm, widen);
  return estimate_sdf_cost(surface_area_mm2(*n.mesh), n.mesh->bbox(), voxel_mm, ext, in,
                           st.fill_interior)
      .voxels;
}

/// All grids' voxels with every voxel size (global and per-mesh) multiplied by `scale`.
std::uint64_t total_voxels(const std::map<std::string, MeshNeed>& needs, const SdfSettings& st,
                           double scale, bool widen) {
  std::uint64_t sum = 0;
  for (const auto& [name, n] : needs) sum += mesh_voxels(n, st, st.voxel_for(name) * scale, widen);
  return sum;
}

/// The first phase of build_field_set: every field compiled and checked, the meshes it needs
/// with their band widths, and the voxel budget checked; no grid allocated yet.
struct PreparedFields {
  std::unique_ptr<FieldSet::Impl> im = std::make_unique<FieldSet::Impl>();
  std::map<std::string, MeshNeed> needs;
  // Parts referenced per channel, and per field, resolved to sdf indices once grids exist.
  std::vector<std::vector<std::string>> field_parts;
  std::vector<std::vector<std::vector<std::string>>> expr_parts;
  std::map<std::string, std::pair<double, double>> bands;
};

PreparedFields prepare_fields(const std::vector<ChannelSpec>& channels,
                              const std::map<std::string, const TriangleMesh*>& meshes,
                              const SdfSettings& settings, const std::string& build_part_name,
                              const FieldSetOptions& options) {
  PreparedFields prep;
  auto& im = prep.im;
  auto& needs = prep.needs;
  auto& field_parts = prep.field_parts;
  auto& expr_parts = prep.expr_parts;
  field_parts.resize(channels.size());
  expr_parts.resize(channels.size());

  const auto has_sections = [&options](const std::string& part) {
    return options.sections && options.sections->parts.count(part) > 0;
  };
  std::set<std::string> channel_names;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const ChannelSpec& ch = channels[c];
    if (ch.name.empty()) throw InputError("", "channels[" + std::to_string(c) + "]", "channel without a name");
    if (!channel_names.insert(ch.name).second)
      throw InputError("", "channels." + ch.name, "duplicate channel");
    CompiledChannel cc;
    cc.spec = ch;
    field_parts[c].resize(ch.fields.size());
    expr_parts[c].resize(ch.fields.size());
    for (std::size_t i = 0; i < ch.fields.size(); ++i) {
      const std::string path = field_path(ch, i);
      CompiledField f;
      std::visit(
          [&](const auto& spec) {
            using T = std::decay_t<decltype(spec)>;
            if constexpr (std::is_same_v<T, RegionField>) {
              f.kind = Kind::Region;
              f.region = spec;
              if (!(spec.blend_mm >= 0.0))
                throw InputError("", path + ".blend_mm", "must be >= 0");
              const TriangleMesh* m = find_mesh(meshes, spec.mesh, path + ".mesh");
              const bool sectioned = spec.blend_mm == 0.0 && has_sections(spec.mesh);
              if (!sectioned)
                need_distance(needs, spec.mesh, m, -0.5 * spec.blend_mm, 0.5 * spec.blend_mm);
              field_parts[c][i] = spec.mesh;
              // Markers, resolved to indices once sections exist.
              f.section = sectioned ? 0 : -1;
              f.sign_section = !sectioned && has_sections(spec.mesh) ? 0 : -1;
            } else if constexpr (std::is_same_v<T, RampField>) {
              f.kind = Kind::Ramp;
              f.ramp = spec;
              const std::string part = spec.mesh.empty() ? build_part_name : spec.mesh;
              const TriangleMesh* m = find_mesh(meshes, part, path + ".mesh");
              need_distance(needs, part, m, std::min(spec.d_from_mm, spec.d_to_mm),
                            std::max(spec.d_from_mm, spec.d_to_mm));
              field_parts[c][i] = part;
              f.sign_section = has_sections(part) ? 0 : -1;
            } else if constexpr (std::is_same_v<T, ExpressionField>) {
              f.kind = Kind::Expression;
              f.expression = static_cast<int>(im->expressions.size());
              im->expressions.push_back(compile_expression(spec, path, meshes, build_part_name,
                                                           needs, expr_parts[c][i]));
            } else if constexpr (std::is_same_v<T, VolumeField>) {
              f.kind = Kind::Volume;
              f.volume = static_cast<int>(im->volumes.size());
              im->volumes.push_back(load_volume(spec, path));
            } else {
              f.kind = Kind::Image;
              f.image = static_cast<int>(im->images.size());
              im->images.push_back(load_image(spec, path));
            }
          },
          ch.fields[i].kind);
      cc.fields.push_back(f);
    }
    im->channels.push_back(std::move(cc));
  }

  // Band widths per mesh (voxels, at the mesh's own voxel size), widened to cover ramp ranges
  // and blends, then the budget over all grids before any is allocated.
  const double h = settings.voxel_mm;
  if (!(h > 0.0)) throw InputError(Param::VoxelSize, "", "must be positive");
  for (const auto& [name, v] : settings.mesh_voxel_mm)
    if (!(v > 0.0)) throw InputError(Param::PartVoxelSize, name, "must be positive");
  const bool widen = options.widen_bands;
  auto& bands = prep.bands;
  for (const auto& [name, n] : needs) {
    bands[name] = band_voxels(n, settings, settings.voxel_for(name), widen);
    const auto [ext, in] = bands[name];
    if (ext > settings.exterior_band_voxels || in > settings.interior_band_voxels)
      im->report.warnings.push_back("band of '" + name + "' widened to " +
                                    std::to_string(static_cast<int>(ext)) + " outside / " +
                                    std::to_string(static_cast<int>(in)) +
                                    " inside voxels to cover ramps and blends");
  }
  // A formula's distances are clamped at the band: say how far they are exact when the job
  // did not ask (a formula like clamp(-d_leaf/2, 0, 1) needs 2 mm, more than 3 voxels).
  for (std::size_t c = 0; c < im->channels.size(); ++c)
    for (std::size_t i = 0; i < im->channels[c].fields.size(); ++i) {
      const CompiledField& f = im->channels[c].fields[i];
      if (f.kind != Kind::Expression) continue;
      const CompiledExpression& e = im->expressions[static_cast<std::size_t>(f.expression)];
      if (e.distance_band_mm > 0.0) continue;
      for (std::size_t k = 0; k < e.distance_vars.size(); ++k) {
        const std::string& part = expr_parts[c][i][k];
        const auto [ext, in] = bands[part];
        const double h_part = settings.voxel_for(part);
        im->report.warnings.push_back(
            e.path + ": " + e.distance_vars[k].first + " is exact only from " +
            format_g(-in * h_part, 3) + " to " + format_g(ext * h_part, 3) +
            " mm (the grid's band) and clamped beyond; set distance_band_mm to the distance "
            "range the formula needs");
      }
    }

  const std::uint64_t total = total_voxels(needs, settings, 1.0, widen);
  if (total > options.budget.max_voxels) {
    // The smallest common factor on every voxel size that fits the budget.
    double lo = 1.0, hi = 1.0;
    while (total_voxels(needs, settings, hi, widen) > options.budget.max_voxels) hi *= 2.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (total_voxels(needs, settings, mid, widen) > options.budget.max_voxels ? lo : hi) = mid;
    }
    std::string biggest;
    std::uint64_t most = 0;
    for (const auto& [name, n] : needs) {
      const auto v = mesh_voxels(n, settings, settings.voxel_for(name), widen);
      if (v >= most) most = v, biggest = name;
    }
    const double fit = h * hi;
    const double mag = std::pow(10.0, std::floor(std::log10(fit)) - 1.0);
    const bool overrides = !settings.mesh_voxel_mm.empty();
    throw InputError(Param::VoxelSize, "",
                     "distance grids need about " + std::to_string(total) + " voxels at voxel_mm " +
                         std::to_string(h) + " (largest: mesh '" + biggest + "', " +
                         std::to_string(most) + " at voxel_mm " +
                         format_g(settings.voxel_for(biggest)) + "), over the budget of " +
                         std::to_string(options.budget.max_voxels) + "; try voxel_mm " +
                         std::to_string(std::ceil(fit / mag) * mag) + " or larger" +
                         (overrides ? " (and each part's voxel_mm " + format_g(hi, 3) + "x larger)"
                                    : std::string()));
  }
  return prep;
}

}  // namespace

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
  auto& im = prep.im;
  auto& needs = prep.needs;
  auto& bands = prep.bands;
  const auto& field_parts = prep.field_parts;
  const auto& expr_parts = prep.expr_parts;

  // Build each referenced mesh's grid once, in name order.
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

  // Index the exact sections of the parts that section-evaluated regions refer to.
  std::set<std::string> sectioned;
  for (std::size_t c = 0; c < im->channels.size(); ++c)
    for (std::size_t i = 0; i < im->channels[c].fields.size(); ++i)
      if (im->channels[c].fields[i].section >= 0 || im->channels[c].fields[i].sign_section >= 0)
        sectioned.insert(field_parts[c][i]);
  if (!sectioned.empty()) {
    const PlanarSections& ps = *options.sections;
    im->to_slicing = ps.to_slicing;
    im->plane_z = ps.plane_z;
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
      im->section_names.push_back(name);
      im->sections.push_back(std::move(regions));
      im->report.sections.push_back(std::move(rep));
    }
  }

  // Resolve part names to grid and section indices.
  for (std::size_t c = 0; c < im->channels.size(); ++c) {
    CompiledChannel& cc = im->channels[c];
    std::set<int> used, used_sections;
    for (std::size_t i = 0; i < cc.fields.size(); ++i) {
      CompiledField& f = cc.fields[i];
      if (f.section >= 0) {
        f.section = im->section_index(field_parts[c][i]);
        used_sections.insert(f.section);
      } else if (f.kind == Kind::Region || f.kind == Kind::Ramp) {
        f.sdf = im->sdf_index(field_parts[c][i]);
        used.insert(f.sdf);
        if (f.sign_section >= 0) {
          f.sign_section = im->section_index(field_parts[c][i]);
          if (f.sign_section < 0) throw InternalError("build_field_set: unresolved section");
          cc.planar = true;
          if (f.kind == Kind::Ramp && jumps_at_surface(f.ramp))
            used_sections.insert(f.sign_section);
        }
      } else if (f.kind == Kind::Expression) {
        auto& e = im->expressions[static_cast<std::size_t>(f.expression)];
        for (std::size_t k = 0; k < e.distance_vars.size(); ++k) {
          e.distance_vars[k].second = im->sdf_index(expr_parts[c][i][k]);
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
  return FieldSet(std::move(im));
}

}  // namespace vgrade::fields
