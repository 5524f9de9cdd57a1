#include "io/job_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstring>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>
#include <variant>

#include <tbb/task_arena.h>

#include "core/error.hpp"
#include "core/format.hpp"
#include "core/hash.hpp"
#include "engine/clipping.hpp"
#include "engine/grading.hpp"
#include "engine/path_planner.hpp"
#include "engine/placement.hpp"
#include "engine/slicer.hpp"
#include "fields/field_set.hpp"
#include "io/atomic_file.hpp"
#include "io/gcode_writer.hpp"
#include "io/mesh_info.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "io/run_report.hpp"
#include "io/toolpath_preview.hpp"

namespace vgrade::io {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string part_field(std::size_t i, const std::string& key = "") {
  std::string f = "parts[" + std::to_string(i) + "]";
  if (!key.empty()) f += "." + key;
  return f;
}

/// Errors raised deep inside (the slicer names CLI options, fields name JSON-like paths without
/// a file, the mesh reader names the mesh) are re-attributed to the job file and the job key the
/// user has to change. Runs `f` and rethrows with `job.source` and the mapped field.
template <typename F>
auto attributed(const Job& job, const std::string& fallback_field, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    static const std::pair<const char*, const char*> kFieldNames[] = {
        {"--layer-height", "process.layer_height_mm"},
        {"--first-layer-height", "process.first_layer_height_mm"},
        {"--direction", "process.slicing_direction"},
        {"--close-gap", "process"},
        {"sdf.voxel_mm", "fields.voxel_mm"}};
    const std::string src = job.source.string();
    if (e.source() == src) throw;
    std::string field = e.field();
    for (const auto& [from, to] : kFieldNames)
      if (field == from) field = to;
    if (field.empty() || (field.rfind("channels", 0) != 0 && field.rfind("process", 0) != 0 &&
                          field.rfind("fields", 0) != 0 && field.rfind("parts", 0) != 0)) {
      // Not a job key (a mesh file's line, a triangle): keep it in the message.
      const std::string where = e.source().empty() ? e.field()
                                : e.field().empty() ? e.source()
                                                    : e.source() + ": " + e.field();
      throw InputError(src, fallback_field, (where.empty() ? "" : where + ": ") + e.message());
    }
    if (!e.source().empty() && field.rfind("channels", 0) != 0)
      throw InputError(src, field, e.source() + ": " + e.message());
    throw InputError(src, field, e.message());
  }
}

bool boxes_overlap(const BBox3& a, const BBox3& b) {
  return !(a.empty() || b.empty() || a.max.x < b.min.x || b.max.x < a.min.x ||
           a.max.y < b.min.y || b.max.y < a.min.y || a.max.z < b.min.z || b.max.z < a.min.z);
}

/// Places parts in dependency order (parents and `onto` targets first).
class Placer {
 public:
  Placer(const Job& job, std::vector<TriangleMesh> local_meshes,
         std::vector<std::string>* warnings)
      : job_(job), local_(std::move(local_meshes)), warnings_(warnings) {
    placed_.resize(job.parts.size());
    state_.assign(job.parts.size(), 0);
    own_ = placed_transforms(job);
  }

  std::vector<PlacedPart> run() {
    for (std::size_t i = 0; i < job_.parts.size(); ++i) place(i);
    std::vector<PlacedPart> out(job_.parts.size());
    for (std::size_t i = 0; i < job_.parts.size(); ++i) {
      out[i].name = job_.parts[i].name;
      out[i].role = job_.parts[i].role;
      out[i].transform = world_[i];
      out[i].mesh = std::move(placed_[i]);
    }
    return out;
  }

 private:
  void place(std::size_t i) {
    if (state_[i] == 2) return;
    const Part& part = job_.parts[i];
    if (state_[i] == 1)
      throw InputError(job_.source.string(), part_field(i, "place.onto"),
                       "placement cycle through part '" + part.name + "'");
    state_[i] = 1;
    if (world_.size() != job_.parts.size()) world_.resize(job_.parts.size());
    Affine3 xf = own_[i];
    if (part.place) {
      const int onto = job_.find_part(part.place->onto);
      if (onto < 0)
        throw InputError(job_.source.string(), part_field(i, "place.onto"),
                         "no part named '" + part.place->onto + "'");
      place(static_cast<std::size_t>(onto));
      const TriangleMesh& target = placed_[static_cast<std::size_t>(onto)];
      // The part's own scale and rotations shape it; the placement decides where it goes.
      const Affine3 local = own_local(i);
      const TriangleMesh shaped = transformed(local_[i], local);
      std::optional<SurfaceHit> hit;
      if (part.place->point) {
        hit = closest_point(target, *part.place->point);
      } else if (part.place->ray_origin && part.place->ray_direction) {
        hit = raycast(target, *part.place->ray_origin, *part.place->ray_direction);
        if (!hit)
          throw InputError(job_.source.string(), part_field(i, "place.ray"),
                           "the ray misses part '" + part.place->onto + "'");
      }
      if (!hit)
        throw InputError(job_.source.string(), part_field(i, "place"),
                         "part '" + part.place->onto + "' has no surface to place onto");
      xf = place_on_surface(shaped, *hit, part.place->embed_depth_mm) * local;
    }
    world_[i] = xf;
    placed_[i] = transformed(local_[i], xf);
    state_[i] = 2;
  }

  /// Scale and rotations of the part only (no translation, no parent).
  Affine3 own_local(std::size_t i) const {
    PartTransform t = job_.parts[i].transform;
    t.translate_mm = {};
    return t.matrix();
  }

  const Job& job_;
  std::vector<TriangleMesh> local_;
  std::vector<std::string>* warnings_;
  std::vector<TriangleMesh> placed_;
  std::vector<int> state_;
  std::vector<Affine3> own_;
  std::vector<Affine3> world_;
};

/// Whether any channel's field reads the distance to the build part: a region or ramp on it
/// (an empty mesh is the build part) or an expression using `d` or `d_<build>`.
bool fields_read_build_distance(const Job& job, const std::string& build_name) {
  const auto reads = [&](const fields::FieldSpec& f) {
    if (const auto* r = std::get_if<fields::RegionField>(&f.kind))
      return r->mesh.empty() || r->mesh == build_name;
    if (const auto* r = std::get_if<fields::RampField>(&f.kind))
      return r->mesh.empty() || r->mesh == build_name;
    const auto* e = std::get_if<fields::ExpressionField>(&f.kind);
    if (!e) return false;
    std::string token;
    for (const char ch : e->expression + ' ') {
      if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') {
        token += ch;
        continue;
      }
      if (token == "d" || token == "d_" + build_name) return true;
      token.clear();
    }
    return false;
  };
  for (const fields::ChannelSpec& c : job.channels)
    if (std::any_of(c.fields.begin(), c.fields.end(), reads)) return true;
  return false;
}

/// Fields measure distances from the build part's mesh, not from the faces clipping cuts:
/// a warning with the area removed when both happen.
std::optional<std::string> clipped_distance_warning(const Job& job, const std::string& build_name,
                                                    const ClippingReport& clipping) {
  if (!(clipping.area_removed_mm2 > 0.0) || !fields_read_build_distance(job, build_name))
    return std::nullopt;
  return "fields measure distances from build part '" + build_name +
         "' as meshed, not from the faces the clipping parts cut (" +
         format_fixed(clipping.area_removed_mm2, 2) +
         " mm² removed over all layers): near the cuts they take the uncut part's values";
}

std::string box_text(const BBox3& b) {
  std::string t;
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = axis == 0 ? b.min.x : axis == 1 ? b.min.y : b.min.z;
    const double hi = axis == 0 ? b.max.x : axis == 1 ? b.max.y : b.max.z;
    t += (axis ? " × " : "") + format_fixed(lo, 2) + "–" + format_fixed(hi, 2);
  }
  return t + " mm";
}

RegionSettings region_settings_for(const Job& job) {
  const ProcessSettings& p = job.process;
  RegionSettings r;
  r.bead_width_mm = p.bead_width_mm;
  r.perimeters = p.perimeters;
  r.infill_density = p.infill_density;
  r.infill_angle_deg = p.infill_angle_deg;
  switch (p.infill_pattern) {
    case io::InfillPattern::Lines: r.infill_pattern = vgrade::InfillPattern::Lines; break;
    case io::InfillPattern::Grid: r.infill_pattern = vgrade::InfillPattern::Grid; break;
    default:
      throw InputError(job.source.string(), "process.infill_pattern",
                       "pattern '" + std::string(to_string(p.infill_pattern)) +
                           "' is not supported by the planner yet (use lines or grid)");
  }
  r.top_solid_layers = p.top_solid_layers;
  r.bottom_solid_layers = p.bottom_solid_layers;
  r.perimeter_speed_mm_s = p.speeds.perimeter_mm_s;
  r.infill_speed_mm_s = p.speeds.infill_mm_s;
  r.skin_speed_mm_s = p.speeds.skin_mm_s;
  r.travel_speed_mm_s = job.output.gcode.travel_speed_mm_s > 0
                            ? job.output.gcode.travel_speed_mm_s : r.travel_speed_mm_s;
  r.min_feature_width_mm = std::min(r.min_feature_width_mm, 0.3 * r.bead_width_mm);
  r.validate(job.source.string() + ": process");
  return r;
}

/// Adapts a FieldSet to the grader's sampler interface: graded channel i samples job
/// channel `map[i]`.
class FieldSetSampler : public ChannelSampler {
 public:
  FieldSetSampler(const fields::FieldSet& set, std::vector<std::size_t> map)
      : set_(set), sampler_(set), map_(std::move(map)) {}
  void sample(std::size_t channel, std::span<const Vec3> points, int layer,
              std::span<double> out) override {
    set_.sample(map_[channel], points, layer, out, sampler_);
  }
  void jumps(std::size_t channel, Vec3 a, Vec3 b, int layer, std::vector<double>& t) override {
    set_.section_crossings(map_[channel], a, b, layer, t);
  }
  KnownJumps known_jumps(std::size_t channel) override {
    if (set_.piecewise_constant(map_[channel])) return KnownJumps::ExactAndConstant;
    return set_.has_sections(map_[channel]) ? KnownJumps::Exact : KnownJumps::None;
  }

 private:
  const fields::FieldSet& set_;
  fields::Sampler sampler_;
  std::vector<std::size_t> map_;
};

/// Projection axes for the emboss map of a child: the plane of the child's flat face, seen
/// from outside the build part (right × up points at the viewer), with `up` kept upright.
std::pair<Vec3, Vec3> emboss_axes(const TriangleMesh& child, const BBox3& build_box, Vec3 up) {
  Vec3 n = largest_flat_face(child).normal;
  if (length(n) == 0.0) n = {0, -1, 0};
  const BBox3 cb = child.bbox();
  const Vec3 child_centre = (cb.min + cb.max) * 0.5;
  const Vec3 build_centre = (build_box.min + build_box.max) * 0.5;
  if (dot(n, child_centre - build_centre) < 0) n = n * -1.0;  // outward, towards the viewer
  up = normalized(up);
  Vec3 u = cross(up, n);
  if (length(u) < 1e-6) return {{1, 0, 0}, {0, 1, 0}};
  u = normalized(u);
  Vec3 v = normalized(cross(n, u));
  if (dot(v, up) < 0) v = v * -1.0;
  if (dot(cross(u, v), n) < 0) u = u * -1.0;
  return {u, v};
}

}  // namespace

/// A mesh as read from its file, with the reader's and the analysis' warnings.
struct LoadedMesh {
  TriangleMesh mesh;
  std::vector<std::string> warnings;
};

struct JobCache::Impl {
  mutable std::mutex mutex;
  std::map<std::string, std::shared_future<std::shared_ptr<const LoadedMesh>>> meshes;
  std::map<std::string, std::shared_future<std::shared_ptr<const fields::FieldSet>>> field_sets;
  std::deque<std::string> field_set_order;  // insertion order, for dropping the oldest
  std::size_t max_field_sets = 16;
  struct Grid {
    fields::SdfGrid grid;
    fields::SdfBuildReport report;
  };
  std::map<std::string, std::shared_future<std::shared_ptr<const Grid>>> grids;
  std::deque<std::string> grid_order;
  std::filesystem::path grid_dir;  // grids kept on disk between processes (empty: none)
  Stats stats;
};

JobCache::JobCache(std::size_t max_field_sets, std::filesystem::path grid_dir)
    : impl_(std::make_unique<Impl>()) {
  impl_->max_field_sets = std::max<std::size_t>(1, max_field_sets);
  impl_->grid_dir = std::move(grid_dir);
}
JobCache::~JobCache() = default;

JobCache::Stats JobCache::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stats;
}

namespace {

/// The entry `key` of `map`, built by `build()` on first use. The first caller builds it
/// outside the lock (isolated, so the building thread does not pick up another job's task that
/// could wait for this very entry); later callers wait for the same result or exception.
/// With `order`, at most `max_entries` entries are kept: the oldest is dropped (callers that
/// already hold its future or value are unaffected; a later caller builds it again).
template <typename T, typename Build>
std::shared_ptr<const T> cached(
    std::mutex& mutex, std::map<std::string, std::shared_future<std::shared_ptr<const T>>>& map,
    const std::string& key, std::size_t& hits, std::size_t& builds, Build&& build,
    std::deque<std::string>* order = nullptr, std::size_t max_entries = 0) {
  std::promise<std::shared_ptr<const T>> promise;
  std::shared_future<std::shared_ptr<const T>> future;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = map.find(key);
    if (it != map.end()) {
      ++hits;
      future = it->second;
    } else {
      ++builds;
      map.emplace(key, promise.get_future().share());
      future = {};
      if (order) {
        order->push_back(key);
        while (order->size() > max_entries) {
          map.erase(order->front());
          order->pop_front();
        }
      }
    }
  }
  if (future.valid()) return future.get();
  try {
    std::shared_ptr<const T> value;
    tbb::this_task_arena::isolate([&] { value = build(); });
    promise.set_value(value);
    return value;
  } catch (...) {
    promise.set_exception(std::current_exception());
    throw;
  }
}

void key_bytes(std::string& k, const void* p, std::size_t n) {
  k.append(static_cast<const char*>(p), n);
}
void key_num(std::string& k, double v) { key_bytes(k, &v, sizeof v); }
void key_str(std::string& k, const std::string& s) {
  const std::uint64_t n = s.size();
  key_bytes(k, &n, sizeof n);
  k += s;
}
void key_vec(std::string& k, const Vec3& v) {
  key_num(k, v.x);
  key_num(k, v.y);
  key_num(k, v.z);
}

/// The seed of a second, independent FNV-1a hash (two together make collisions negligible).
constexpr std::uint64_t kSecondSeed = 0x9e3779b97f4a7c15ull;

/// A placed mesh, by content: its name and two 64-bit hashes with different seeds.
void key_mesh(std::string& k, const std::string& name, const TriangleMesh& mesh) {
  key_str(k, name);
  const std::size_t nv = mesh.vertices.size() * sizeof(Vec3);
  const std::size_t nf = mesh.faces.size() * sizeof(mesh.faces[0]);
  for (std::uint64_t seed : {kFnv1a64Offset, kSecondSeed}) {
    std::uint64_t h = fnv1a64_bytes(mesh.vertices.data(), nv, seed);
    h = fnv1a64_bytes(mesh.faces.data(), nf, h);
    key_bytes(k, &h, sizeof h);
  }
  const std::uint64_t counts[2] = {mesh.vertices.size(), mesh.faces.size()};
  key_bytes(k, counts, sizeof counts);
}

/// A grid from the cache folder when it holds one for `key`, else built (and written there).
std::shared_ptr<const JobCache::Impl::Grid> grid_from_file_or_built(
    JobCache::Impl& c, const std::string& key, const TriangleMesh& mesh,
    const fields::SdfSettings& st, const std::string& name, const ProgressFn& progress,
    const fields::VoxelBudget& budget) {
  auto count = [&c](std::size_t JobCache::Stats::*field) {
    std::lock_guard<std::mutex> lock(c.mutex);
    ++(c.stats.*field);
  };
  JobCache::Impl::Grid g;
  std::filesystem::path file;
  if (!c.grid_dir.empty()) {
    // The file name: two 64-bit hashes of the key and of the file format and OpenVDB version.
    const std::string k = "vgrade-grid-file-2|" + fields::openvdb_version() + "|" + key;
    file = c.grid_dir / (hex64(fnv1a64(k)) + hex64(fnv1a64(k, kSecondSeed)) + ".vgrid");
    if (auto loaded = fields::read_sdf_file(file, &g.report, &mesh)) {
      g.grid = *loaded;
      count(&JobCache::Stats::grid_file_reads);
      return std::make_shared<const JobCache::Impl::Grid>(std::move(g));
    }
  }
  g.grid = fields::build_sdf(mesh, st, name, &g.report, progress, budget);
  if (!file.empty()) {
    try {
      std::filesystem::create_directories(c.grid_dir);
      fields::write_sdf_file(g.grid, g.report, file);
      count(&JobCache::Stats::grid_file_writes);
    } catch (const std::exception&) {
      count(&JobCache::Stats::grid_file_errors);  // not kept; the run goes on
    }
  }
  return std::make_shared<const JobCache::Impl::Grid>(std::move(g));
}

/// Everything build_field_set depends on, as bytes.
/// The grid settings a distance grid depends on (shared by both keys below).
void key_grid_settings(std::string& k, const fields::SdfSettings& st) {
  key_num(k, st.voxel_mm);
  key_num(k, st.exterior_band_voxels);
  key_num(k, st.interior_band_voxels);
  k += st.fill_interior ? '1' : '0';
  k += st.exact_distances ? '1' : '0';
}

std::string field_set_key(const Job& job, const std::vector<PlacedPart>& parts,
                          const std::string& build_name, const fields::PlanarSections& sections) {
  std::string k;
  key_str(k, build_name);
  // Exact sections depend on the layer planes (the parts' bytes are keyed below).
  for (const auto& [name, layers] : sections.parts) key_str(k, name);
  key_bytes(k, &sections.to_slicing, sizeof sections.to_slicing);
  for (double z : sections.plane_z) key_num(k, z);
  key_grid_settings(k, job.sdf);
  for (const auto& [name, v] : job.sdf.mesh_voxel_mm) {
    key_str(k, name);
    key_num(k, v);
  }
  for (const fields::ChannelSpec& c : job.channels) {
    key_str(k, c.name);
    key_str(k, c.unit);
    key_num(k, c.nominal);
    k += static_cast<char>(c.resolve);
    key_num(k, c.tolerance);
    for (const fields::FieldSpec& f : c.fields) {
      key_str(k, f.name);
      k += static_cast<char>(f.kind.index());
      std::visit(
          [&k](const auto& spec) {
            using T = std::decay_t<decltype(spec)>;
            if constexpr (std::is_same_v<T, fields::RegionField>) {
              key_str(k, spec.mesh);
              key_num(k, spec.value);
              key_num(k, spec.blend_mm);
              k += static_cast<char>(spec.continuity);
            } else if constexpr (std::is_same_v<T, fields::RampField>) {
              key_str(k, spec.mesh);
              key_num(k, spec.d_from_mm);
              key_num(k, spec.d_to_mm);
              key_num(k, spec.value_from);
              key_num(k, spec.value_to);
              k += spec.clamp ? '1' : '0';
              k += static_cast<char>(spec.continuity);
            } else if constexpr (std::is_same_v<T, fields::ExpressionField>) {
              key_str(k, spec.expression);
              for (const auto& [name, value] : spec.constants) {
                key_str(k, name);
                key_num(k, value);
              }
            } else if constexpr (std::is_same_v<T, fields::VolumeField>) {
              key_str(k, spec.file.string());
              key_str(k, spec.grid);
              key_bytes(k, &spec.transform, sizeof spec.transform);
            } else {
              key_str(k, spec.file.string());
              key_vec(k, spec.origin);
              key_vec(k, spec.u_axis);
              key_vec(k, spec.v_axis);
              key_vec(k, spec.direction);
              key_num(k, spec.width_mm);
              key_num(k, spec.height_mm);
              key_num(k, spec.depth_mm);
              key_num(k, spec.value_black);
              key_num(k, spec.value_white);
            }
          },
          f.kind);
    }
    k += '|';
  }
  for (const PlacedPart& p : parts) key_mesh(k, p.name, p.mesh);
  return k;
}

/// A distance grid's cache key: the part's name and mesh bytes and the grid's settings.
std::string grid_key(const TriangleMesh& mesh, const fields::SdfSettings& st,
                     const std::string& name, const fields::VoxelBudget& budget) {
  std::string k;
  key_mesh(k, name, mesh);
  key_bytes(k, &budget.max_voxels, sizeof budget.max_voxels);
  key_bytes(k, &budget.max_bytes, sizeof budget.max_bytes);
  key_grid_settings(k, st);
  return k;
}

/// Warnings without the file name (the caller prefixes the path as the job spells it).
LoadedMesh read_and_check_mesh(const std::filesystem::path& path) {
  LoadedMesh m;
  MeshReadReport rr;
  m.mesh = read_mesh(path, &rr);
  m.warnings = rr.warnings;
  for (const std::string& w : describe_problems(analyze_mesh(m.mesh))) m.warnings.push_back(w);
  return m;
}

std::string mesh_key(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  return (ec ? path.lexically_normal() : p).string();
}

/// The slicing settings of a job's build part.
SliceOptions slice_options(const Job& job) {
  SliceOptions slice;
  slice.layers.layer_height_mm = job.process.layer_height_mm;
  slice.layers.first_layer_height_mm = job.process.first_layer_height_mm;
  slice.direction = job.process.slicing_direction;
  return slice;
}

}  // namespace

std::map<std::string, const TriangleMesh*> meshes_by_name(const std::vector<PlacedPart>& parts) {
  std::map<std::string, const TriangleMesh*> meshes;
  for (const PlacedPart& p : parts) meshes[p.name] = &p.mesh;
  return meshes;
}

std::vector<PlacedPart> load_and_place_parts(const Job& job, std::vector<std::string>* warnings,
                                             JobCache* cache) {
  std::vector<TriangleMesh> meshes(job.parts.size());
  for (std::size_t i = 0; i < job.parts.size(); ++i) {
    std::vector<std::string> mesh_warnings;
    if (cache) {
      JobCache::Impl& c = cache->impl();
      const auto loaded = cached<LoadedMesh>(
          c.mutex, c.meshes, mesh_key(job.parts[i].mesh), c.stats.mesh_hits, c.stats.mesh_loads,
          [&] {
            return std::make_shared<const LoadedMesh>(attributed(
                job, part_field(i, "mesh"), [&] { return read_and_check_mesh(job.parts[i].mesh); }));
          });
      meshes[i] = loaded->mesh;
      mesh_warnings = loaded->warnings;
    } else {
      LoadedMesh m = attributed(job, part_field(i, "mesh"),
                                [&] { return read_and_check_mesh(job.parts[i].mesh); });
      meshes[i] = std::move(m.mesh);
      mesh_warnings = std::move(m.warnings);
    }
    if (warnings)
      for (const std::string& w : mesh_warnings)
        warnings->push_back(job.parts[i].mesh.string() + ": " + w);
  }
  Placer placer(job, std::move(meshes), warnings);
  std::vector<PlacedPart> parts = placer.run();
  // A child or settings part that misses the build part can only be a mistake.
  const Part& build = job.build_part();
  const int b = job.find_part(build.name);
  const BBox3 build_box = parts[static_cast<std::size_t>(b)].mesh.bbox();
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].role != PartRole::Child && parts[i].role != PartRole::Settings) continue;
    if (!boxes_overlap(parts[i].mesh.bbox(), build_box))
      throw InputError(job.source.string(), part_field(i),
                       std::string(to_string(parts[i].role)) + " part '" + parts[i].name +
                           "' does not touch build part '" + build.name +
                           "' (their bounding boxes do not overlap); check its transform");
  }
  return parts;
}

void check_job(const Job& job, std::vector<std::string>* warnings) {
  const std::vector<PlacedPart> parts = load_and_place_parts(job, warnings);
  const std::size_t build_index = static_cast<std::size_t>(job.find_part(job.build_part().name));
  const PlacedPart& build = parts[build_index];
  const std::vector<Layer> plan =
      attributed(job, "process", [&] { return plan_mesh_layers(build.mesh, slice_options(job)); });
  if (plan.empty())
    throw InputError(job.source.string(), part_field(build_index, "mesh"),
                     "the build part gives no layers (flat or empty mesh?)");
  // A clipping part that misses the build part removes nothing (a run says so from its slices).
  for (const PlacedPart& p : parts)
    if (warnings && p.role == PartRole::Clipping &&
        !boxes_overlap(p.mesh.bbox(), build.mesh.bbox()))
      warnings->push_back("clipping part '" + p.name + "' removes nothing from build part '" +
                          build.name + "': their bounding boxes do not overlap (" +
                          box_text(p.mesh.bbox()) + " and " + box_text(build.mesh.bbox()) +
                          "); check its transform");
  // Fields: compiled, files read and the voxel budget checked, without building a grid.
  // Parts a run evaluates from exact sections need no grid (only their names are read here).
  attributed(job, "channels", [&] {
    const auto meshes = meshes_by_name(parts);
    fields::PlanarSections sections;
    for (const std::string& name : fields::parts_for_sections(job.channels, meshes, job.sdf, build.name))
      sections.parts[name];
    fields::FieldSetOptions options;
    options.sections = &sections;
    fields::check_field_set(job.channels, meshes, job.sdf, build.name, options, warnings);
    return 0;
  });
}

JobResult compute_job(const Job& job, const ProgressFn& progress, JobCache* cache) {
  JobResult result;
  RunSummary& summary = result.summary;
  auto t0 = Clock::now();
  result.parts = load_and_place_parts(job, &summary.warnings, cache);
  std::vector<PlacedPart>& parts = result.parts;
  const std::size_t build_index = static_cast<std::size_t>(job.find_part(job.build_part().name));
  result.build_index = build_index;
  const PlacedPart& build = parts[build_index];
  summary.timings.load_s = seconds_since(t0);

  // Slice.
  t0 = Clock::now();
  const SliceOptions slice = slice_options(job);
  result.stack = attributed(job, "process", [&] { return slice_mesh(build.mesh, slice, progress); });
  const LayerStack& stack = result.stack;
  if (stack.layers.empty())
    throw InputError(job.source.string(), part_field(build_index, "mesh"),
                     "the build part gives no layers (flat or empty mesh?)");
  if (stack.report.open_loops_closed + stack.report.open_loops_dropped > 0)
    summary.warnings.push_back("build part '" + build.name + "': " +
                               std::to_string(stack.report.open_loops_closed) +
                               " open loops closed, " +
                               std::to_string(stack.report.open_loops_dropped) + " dropped");
  // Clipping parts: their volume is removed from the build's layers before planning.
  std::vector<ClippingPart> clipping;
  for (const PlacedPart& p : parts)
    if (p.role == PartRole::Clipping)
      clipping.push_back(slice_clipping_part(p.name, p.mesh, stack, slice));
  result.clipping = clip_layers(result.stack, clipping);
  for (std::string& w : clipping_warnings(result.clipping, build.name))
    summary.warnings.push_back(std::move(w));
  if (auto w = clipped_distance_warning(job, build.name, result.clipping))
    summary.warnings.push_back(std::move(*w));
  if (stack.layers.empty())
    throw InputError(job.source.string(), "parts",
                     "the clipping parts remove all of build part '" + build.name + "'");
  summary.timings.slice_s = seconds_since(t0);

  // Channels: every job channel; ded-esp needs `esp` even when the job grades nothing.
  ChannelSchema schema;
  for (const fields::ChannelSpec& c : job.channels) schema.add(c.name, c.nominal);
  if (job.output.gcode.dialect == GcodeDialect::DedEsp && schema.index_of("esp") < 0)
    schema.add("esp", 1.0);

  // Plan.
  t0 = Clock::now();
  const RegionSettings region = region_settings_for(job);
  // Settings parts, in file order (the first wins where they overlap), cut at the build's layers.
  std::vector<SettingsRegion> settings_regions;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].role != PartRole::Settings) continue;
    SettingsRegion r;
    r.name = parts[i].name;
    for (Layer& l : slice_mesh_at_layers(parts[i].mesh, stack, slice).layers)
      r.layers.push_back(std::move(l.polygons));
    const RegionOverrides& o = job.parts[i].settings;
    r.overrides = {o.infill_density, o.infill_angle_deg, o.perimeters, o.infill.value_or(true)};
    settings_regions.push_back(std::move(r));
  }
  PlanReport& plan_report = result.plan;
  result.planned = plan_toolpaths(stack, region, settings_regions, schema, {}, &plan_report);
  const Toolpaths& planned = result.planned;
  summary.segments_planned = planned.segment_count();
  summary.timings.plan_s = seconds_since(t0);

  // Fields and grading.
  std::vector<std::size_t> graded_job_channels;
  for (std::size_t c = 0; c < job.channels.size(); ++c)
    if (!job.channels[c].fields.empty()) graded_job_channels.push_back(c);
  Toolpaths& graded = result.graded;
  GradeReport& grade_report = result.grade;
  std::shared_ptr<const fields::FieldSet> field_set;
  if (!graded_job_channels.empty()) {
    t0 = Clock::now();
    const auto meshes = meshes_by_name(parts);
    // Regions without a blend on closed parts are evaluated from exact cross-sections at the
    // planes the grader samples (each layer's mid-height), with no distance grid; ramps and
    // blends on such parts take the sign of their distance from them.
    fields::PlanarSections sections;
    const std::vector<std::string> sectioned =
        fields::parts_for_sections(job.channels, meshes, job.sdf, build.name);
    if (!sectioned.empty()) {
      sections.to_slicing = stack.to_machine.inverse();
      sections.plane_z.resize(stack.layers.size());
      for (const LayerToolpaths& l : planned.layers)
        sections.plane_z.at(static_cast<std::size_t>(l.index)) = l.z_mm - 0.5 * l.height_mm;
      for (const std::string& name : sectioned) sections.parts[name];  // cut when built
    }
    auto build_fields = [&] {
      for (const std::string& name : sectioned) {
        LayerStack cut = slice_mesh_at_layers(*meshes.at(name), stack, slice);
        std::vector<ExPolygons>& layers = sections.parts[name];
        for (Layer& l : cut.layers) layers.push_back(std::move(l.polygons));
      }
      fields::FieldSetOptions options;
      options.sections = &sections;
      if (cache) {
        JobCache::Impl& c = cache->impl();
        options.build_grid = [&c](const TriangleMesh& mesh, const fields::SdfSettings& st,
                                  const std::string& name, fields::SdfBuildReport* report,
                                  const ProgressFn& progress, const fields::VoxelBudget& budget) {
          const std::string key = grid_key(mesh, st, name, budget);
          const auto entry = cached<JobCache::Impl::Grid>(
              c.mutex, c.grids, key, c.stats.grid_hits, c.stats.grid_builds,
              [&] { return grid_from_file_or_built(c, key, mesh, st, name, progress, budget); },
              &c.grid_order, 2 * c.max_field_sets);
          if (report) *report = entry->report;
          return entry->grid;
        };
      }
      return std::make_shared<const fields::FieldSet>(attributed(job, "channels", [&] {
        return fields::build_field_set(job.channels, meshes, job.sdf, build.name, options,
                                       progress);
      }));
    };
    if (cache) {
      JobCache::Impl& c = cache->impl();
      field_set = cached<fields::FieldSet>(c.mutex, c.field_sets,
                                           field_set_key(job, parts, build.name, sections),
                                           c.stats.field_set_hits, c.stats.field_set_builds,
                                           build_fields, &c.field_set_order, c.max_field_sets);
    } else {
      field_set = build_fields();
    }
    for (const std::string& w : field_set->report().warnings) summary.warnings.push_back(w);
    result.fields = field_set;
    summary.timings.fields_s = seconds_since(t0);

    t0 = Clock::now();
    GradeOptions go;
    std::vector<std::size_t> map;
    for (std::size_t c : graded_job_channels) {
      GradedChannel gc;
      gc.schema_index = static_cast<std::size_t>(schema.index_of(job.channels[c].name));
      gc.tolerance = job.channels[c].tolerance;
      gc.lead_mm = job.process.lead_mm;
      gc.latency_s = job.process.latency_s;
      gc.ramp_mm = job.process.setpoint_ramp_mm;
      go.channels.push_back(gc);
      map.push_back(*field_set->find_channel(job.channels[c].name));
    }
    // Sampling resolves the finest grid built; sections need none (their jumps are exact).
    const double grid_voxel = field_set->finest_grid_voxel_mm();
    const double finest = grid_voxel > 0.0 ? grid_voxel : job.sdf.voxel_mm;
    go.sample_step_mm = std::max(1e-3, 0.5 * finest);
    go.min_segment_mm = job.process.min_segment_mm;
    go.locate_tolerance_mm = std::min(1e-3, 0.01 * finest);
    const fields::FieldSet& fs = *field_set;
    graded = grade_toolpaths(
        planned, go, [&fs, map] { return std::make_unique<FieldSetSampler>(fs, map); },
        &grade_report, progress);
    summary.timings.grade_s = seconds_since(t0);
  } else {
    graded = planned;
    grade_report.segments_in = grade_report.segments_out = planned.segment_count();
  }
  summary.layers = graded.layers.size();
  summary.segments_graded = graded.segment_count();
  summary.deposition_length_mm = graded.deposition_length_mm();
  // Deposition length where any graded channel is off its nominal value (the union over
  // channels, so two channels graded along the same stretch count it once).
  std::vector<std::pair<std::size_t, double>> graded_slots;
  for (std::size_t c : graded_job_channels)
    graded_slots.emplace_back(static_cast<std::size_t>(schema.index_of(job.channels[c].name)),
                              job.channels[c].nominal);
  for (const LayerToolpaths& l : graded.layers)
    for (const Path& p : l.paths) {
      if (p.kind == PathKind::Travel) continue;
      for (std::uint32_t k = 0; k + 1 < p.count; ++k) {
        const std::size_t i = p.first + k;
        const bool off = std::any_of(graded_slots.begin(), graded_slots.end(), [&](const auto& g) {
          return std::fabs(l.channel(i, g.first) - g.second) > 1e-9;
        });
        if (off) summary.modulated_length_mm += length(l.points[i + 1] - l.points[i]);
      }
    }
  for (std::size_t c : graded_job_channels) result.graded_channels.push_back(job.channels[c].name);
  return result;
}

void write_job_outputs(const Job& job, JobResult& result, const RunOptions& options) {
  RunSummary& summary = result.summary;
  const std::vector<PlacedPart>& parts = result.parts;
  const PlacedPart& build = parts[result.build_index];
  const LayerStack& stack = result.stack;
  const Toolpaths& graded = result.graded;
  const ChannelSchema& schema = graded.channels;
  // Render everything in memory first, then write: no partial output on failure. The files are
  // independent, so they are rendered in parallel, each into its own slot, the longest first
  // (an emboss map draws every segment of the part, then the G-code).
  auto t0 = Clock::now();
  struct Render {
    std::filesystem::path file;
    int cost = 0;  // 2 emboss maps, 1 the G-code, 0 the rest
    std::function<std::string()> bytes;
  };
  std::vector<Render> renders;
  const std::string base = job.name.empty() ? "job" : job.name;
  const std::string gcode_name =
      job.output.gcode_file.empty() ? base + ".gcode" : job.output.gcode_file;
  renders.push_back({gcode_name, 1, [&] { return gcode_to_string(graded, job.output.gcode); }});

  RunReportInput ri{job,         stack,        result.planned,   graded,
                    result.plan, result.grade, summary.warnings, result.graded_channels};
  if (result.fields) ri.fields = &result.fields->report();
  if (!result.clipping.parts.empty()) ri.clipping = &result.clipping;
  renders.push_back({"report.json", 0, [&, ri] { return run_report_json(ri); }});

  if (options.previews) {
    // Colour previews by the first graded channel, else by path kind.
    int colour_channel = -1;
    if (!result.graded_channels.empty())
      colour_channel = schema.index_of(result.graded_channels.front());
    const std::size_t n = graded.layers.size();
    const std::size_t count = std::min(options.max_layer_previews, n);
    std::set<std::size_t> picks;
    for (std::size_t k = 0; k < count; ++k)
      picks.insert(count == 1 ? 0 : (k * (n - 1)) / (count - 1));
    for (std::size_t layer : picks) {
      PreviewOptions po;
      po.channel = colour_channel;
      char name[64];
      std::snprintf(name, sizeof name, "previews/layer_%04zu.png", layer);
      renders.push_back({name, 0, [&graded, layer, po] {
                           return encode_png(render_layer_preview(graded, layer, po).image());
                         }});
    }
    if (colour_channel >= 0) {
      // One emboss map per child part (or one along -Y when grading has no child).
      const auto emboss_map = [&](const std::string& file, Vec3 u, Vec3 v, std::string title) {
        PreviewOptions po;
        po.width_px = 1100;
        po.height_px = 900;
        po.title = std::move(title);
        const auto channel = static_cast<std::size_t>(colour_channel);
        renders.push_back({file, 2, [&graded, channel, u, v, po] {
                             return encode_png(render_emboss_map(graded, channel, u, v, po).image());
                           }});
      };
      bool any = false;
      for (const PlacedPart& p : parts) {
        if (p.role != PartRole::Child) continue;
        any = true;
        const auto [u, v] =
            emboss_axes(p.mesh, build.mesh.bbox(), stack.to_machine.apply_linear({0, 0, 1}));
        emboss_map("previews/emboss_map_" + p.name + ".png", u, v, "EMBOSS MAP: " + p.name);
      }
      if (!any) emboss_map("previews/emboss_map.png", {1, 0, 0}, {0, 0, 1}, "");
    }
  }

  std::vector<std::pair<std::filesystem::path, std::string>> files(renders.size());
  std::vector<std::size_t> order(renders.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return renders[a].cost > renders[b].cost;
  });
  for_each_index(order.size(), [&](std::size_t k) {
    const Render& r = renders[order[k]];
    files[order[k]] = {r.file, r.bytes()};
  });

  std::error_code ec;
  std::filesystem::create_directories(options.output_dir / "previews", ec);
  if (ec)
    throw InputError(options.output_dir.string(), "", "cannot create the output folder: " +
                                                          ec.message());
  for (const auto& [rel, bytes] : files) {
    const auto path = options.output_dir / rel;
    write_file_atomically(path, bytes);
    summary.files.push_back(path);
  }
  if (options.export_meshes_dir) {
    std::filesystem::create_directories(*options.export_meshes_dir, ec);
    if (ec)
      throw InputError(options.export_meshes_dir->string(), "",
                       "cannot create the folder: " + ec.message());
    for (const PlacedPart& p : parts) {
      const auto path = *options.export_meshes_dir / (p.name + ".stl");
      write_binary_stl(path, p.mesh, "vgrade part " + p.name + " (machine frame, mm)");
      summary.files.push_back(path);
    }
  }
  summary.timings.write_s = seconds_since(t0);
}

RunSummary run_job(const Job& job, const RunOptions& options) {
  std::optional<JobCache> cache;
  if (!options.grid_cache_dir.empty()) cache.emplace(1, options.grid_cache_dir);
  JobResult result = compute_job(job, options.progress, cache ? &*cache : nullptr);
  if (cache) {
    const JobCache::Stats st = cache->stats();
    result.summary.grid_files_read = st.grid_file_reads;
    result.summary.grid_files_written = st.grid_file_writes;
    result.summary.grid_file_errors = st.grid_file_errors;
  }
  if (options.write_outputs) write_job_outputs(job, result, options);
  return result.summary;
}

}  // namespace vgrade::io
