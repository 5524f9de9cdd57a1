#include "pipeline/job_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/atomic_folder.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/hash.hpp"
#include "core/parallel.hpp"
#include "engine/grading.hpp"
#include "engine/path_planner.hpp"
#include "engine/slicer.hpp"
#include "fields/field_set.hpp"
#include "io/settings_table.hpp"
#include "pipeline/attribution.hpp"
#include "pipeline/lpbf_outputs.hpp"

namespace vgrade::pipeline {

namespace {

using io::Job;
using io::PartRole;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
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

/// Everything build_field_set depends on: the build part's name, the sections' planes, the
/// field settings, every channel spec and every placed part's bytes.
std::string field_set_key(const Job& job, const std::vector<PlacedPart>& parts,
                          const std::string& build_name, const fields::PlanarSections& sections) {
  KeyWriter k;
  k.text(build_name);
  // Exact sections depend on the layer planes (the parts' bytes are keyed below).
  for (const auto& [name, layers] : sections.parts) k.text(name);
  k.bytes(&sections.to_slicing, sizeof sections.to_slicing);
  for (double z : sections.plane_z) k.number(z);
  fields::append_key(k, job.sdf);
  for (const fields::ChannelSpec& c : job.channels) fields::append_key(k, c);
  for (const PlacedPart& p : parts) append_key(k, p.name, p.mesh);
  return k.release();
}

std::size_t build_index_of(const Job& job) {
  return static_cast<std::size_t>(job.find_part(job.build_part().name));
}

}  // namespace

SliceOptions slice_options(const Job& job) {
  SliceOptions slice;
  slice.layers.layer_height_mm = job.process.layer_height_mm;
  slice.layers.first_layer_height_mm = job.process.first_layer_height_mm;
  slice.direction = job.process.slicing_direction;
  slice.close_gap_mm = job.process.close_gap_mm;
  return slice;
}

LayerStack slice_build(const Job& job, const PlacedPart& build,
                       std::vector<std::string>* warnings, const ProgressFn& progress) {
  LayerStack stack =
      attributed(job, "process", [&] { return slice_mesh(build.mesh, slice_options(job), progress); });
  if (stack.layers.empty())
    throw InputError(job.source.string(), part_field(build_index_of(job), "mesh"),
                     "the build part gives no layers (flat or empty mesh?)");
  if (warnings && stack.report.open_loops_closed + stack.report.open_loops_dropped > 0)
    warnings->push_back("build part '" + build.name + "': " +
                        std::to_string(stack.report.open_loops_closed) + " open loops closed, " +
                        std::to_string(stack.report.open_loops_dropped) + " dropped");
  return stack;
}

ChannelSchema channel_schema(const Job& job) {
  ChannelSchema schema;
  for (const fields::ChannelSpec& c : job.channels) schema.add(c.name, c.nominal);
  if (job.output.gcode.dialect == io::GcodeDialect::DedEsp && schema.index_of("esp") < 0)
    schema.add("esp", 1.0);
  return schema;
}

Toolpaths plan_build(const Job& job, const std::vector<PlacedPart>& parts,
                     const LayerStack& stack, const ChannelSchema& schema, PlanReport* report,
                     const LayerSink* sink) {
  if (job.lpbf) {
    if (sink) throw InternalError("plan_build: scan vectors are not planned layer by layer");
    ScanReport scan;
    Toolpaths planned = attributed(
        job, "lpbf", [&] { return plan_scan_vectors(stack, job.lpbf->scan, schema, &scan); });
    if (report) {
      *report = {};
      report->layers = scan.layers;
      report->outer_loops = scan.contours;
      report->infill_paths = scan.hatches;
      report->dropped_paths = scan.dropped_vectors;
    }
    return planned;
  }
  const RegionSettings region = io::region_settings_for(job);
  const SliceOptions slice = slice_options(job);
  std::vector<SettingsRegion> settings_regions;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].role != PartRole::Settings) continue;
    SettingsRegion r;
    r.name = parts[i].name;
    for (Layer& l : slice_mesh_at_layers(parts[i].mesh, stack, slice).layers)
      r.layers.push_back(std::move(l.polygons));
    const io::RegionOverrides& o = job.parts[i].settings;
    r.overrides = {o.infill_density, o.infill_angle_deg, o.perimeters, o.infill.value_or(true)};
    settings_regions.push_back(std::move(r));
  }
  if (sink) return plan_toolpaths_streamed(stack, region, settings_regions, schema, *sink, {}, report);
  return plan_toolpaths(stack, region, settings_regions, schema, {}, report);
}

fields::PlanarSections section_planes(const Job& job, const std::vector<PlacedPart>& parts,
                                      const std::string& build_name, const LayerStack& stack) {
  fields::PlanarSections sections;
  const std::vector<std::string> sectioned =
      fields::parts_for_sections(job.channels, meshes_by_name(parts), job.sdf, build_name);
  if (sectioned.empty()) return sections;
  sections.to_slicing = stack.to_machine.inverse();
  sections.plane_z.resize(stack.layers.size());
  // A layer's paths are at its top (LayerToolpaths::z_mm) and indexed by its position.
  for (std::size_t i = 0; i < stack.layers.size(); ++i)
    sections.plane_z[i] = stack.layers[i].z_top - 0.5 * stack.layers[i].height();
  for (const std::string& name : sectioned) sections.parts[name];  // cut by cut_sections
  return sections;
}

void cut_sections(const Job& job, const std::vector<PlacedPart>& parts, const LayerStack& stack,
                  fields::PlanarSections& sections) {
  const auto meshes = meshes_by_name(parts);
  const SliceOptions slice = slice_options(job);
  for (auto& [name, layers] : sections.parts) {
    layers.clear();
    for (Layer& l : slice_mesh_at_layers(*meshes.at(name), stack, slice).layers)
      layers.push_back(std::move(l.polygons));
  }
}

std::shared_ptr<const fields::FieldSet> build_fields(const Job& job,
                                                     const std::vector<PlacedPart>& parts,
                                                     const std::string& build_name,
                                                     const LayerStack& stack,
                                                     const fields::PlanarSections& planes,
                                                     JobCache* cache, const ProgressFn& progress) {
  const auto meshes = meshes_by_name(parts);
  const auto build = [&] {
    fields::PlanarSections sections = planes;
    cut_sections(job, parts, stack, sections);
    fields::FieldSetOptions options;
    options.sections = &sections;
    if (cache) options.build_grid = cache->grid_builder();
    return attributed(job, "channels", [&] {
      return fields::build_field_set(job.channels, meshes, job.sdf, build_name, options,
                                     progress);
    });
  };
  if (!cache) return std::make_shared<const fields::FieldSet>(build());
  // The key needs only the planes and the parts' bytes: a cached set skips the cutting.
  return cache->field_set(field_set_key(job, parts, build_name, planes), build);
}

std::vector<std::size_t> graded_job_channels(const Job& job) {
  std::vector<std::size_t> graded;
  for (std::size_t c = 0; c < job.channels.size(); ++c)
    if (!job.channels[c].fields.empty()) graded.push_back(c);
  return graded;
}

/// Refuses, before the first sample, a grade whose field evaluations alone would run for many
/// minutes (64 channels of 256 expressions each): every channel not made only of exact sections
/// is sampled along all deposition paths every `step_mm`, and each sample evaluates each of its
/// fields (refinement near jumps adds more, so this is a lower bound).
void check_sampling_budget(const Job& job, const Toolpaths& planned,
                           const fields::FieldSet& field_set, const std::vector<std::size_t>& map,
                           double step_mm) {
  const double length_mm = planned.deposition_length_mm();
  const double samples = length_mm / step_mm;
  double evaluations = 0.0;
  std::size_t sampled = 0, fields_sampled = 0;
  const std::vector<std::size_t> graded = graded_job_channels(job);
  for (std::size_t k = 0; k < graded.size(); ++k) {
    if (field_set.piecewise_constant(map[k])) continue;
    const std::size_t n = job.channels[graded[k]].fields.size();
    evaluations += samples * static_cast<double>(n);
    ++sampled;
    fields_sampled += n;
  }
  if (evaluations <= kMaxFieldEvaluations) return;
  throw InputError(job.source.string(), "channels",
                   "grading would evaluate at least " + format_g(evaluations, 3) +
                       " field values (" + std::to_string(sampled) + " sampled channels with " +
                       std::to_string(fields_sampled) + " fields in all, over " +
                       format_fixed(length_mm / 1000.0, 1) + " m of paths every " +
                       format_fixed(step_mm, 3) + " mm), more than the limit of " +
                       format_g(kMaxFieldEvaluations, 3) +
                       ": combine fields (one expression can do what many do), grade fewer "
                       "channels, or sample more coarsely (the step is half the finest grid's "
                       "voxel, fields.voxel_mm)");
}

Toolpaths grade_build(const Job& job, const Toolpaths& planned,
                      const fields::FieldSet& field_set, GradeReport* report,
                      const ProgressFn& progress) {
  const ChannelSchema& schema = planned.channels;
  GradeOptions go;
  std::vector<std::size_t> map;
  const bool per_vector = job.lpbf && job.lpbf->power_mode == io::PowerMode::PerVector;
  for (std::size_t c : graded_job_channels(job)) {
    GradedChannel gc;
    gc.schema_index = static_cast<std::size_t>(schema.index_of(job.channels[c].name));
    gc.tolerance = job.channels[c].tolerance;
    // The build styles' quantisation takes the rest (pipeline/lpbf_outputs.hpp).
    if (job.lpbf) gc.tolerance *= kLpbfGradingShare;
    gc.lead_mm = job.process.lead_mm;
    gc.latency_s = job.process.latency_s;
    gc.ramp_mm = job.process.setpoint_ramp_mm;
    if (per_vector) {
      // The reference pieces one value per vector is measured against (lpbf_outputs.hpp).
      gc.tolerance = job.channels[c].tolerance * kPerVectorReferenceShare;
      gc.lead_mm = gc.latency_s = gc.ramp_mm = 0.0;
    }
    gc.quantum = written_quantum(job, job.channels[c].name);
    go.channels.push_back(gc);
    map.push_back(*field_set.find_channel(job.channels[c].name));
  }
  // Sampling resolves the finest grid built; sections need none (their jumps are exact).
  const double grid_voxel = field_set.finest_grid_voxel_mm();
  const double finest = grid_voxel > 0.0 ? grid_voxel : job.sdf.voxel_mm;
  go.sample_step_mm = std::max(1e-3, 0.5 * finest);
  go.min_segment_mm = per_vector ? 0.0 : job.process.min_segment_mm;
  go.locate_tolerance_mm = std::min(1e-3, 0.01 * finest);
  check_sampling_budget(job, planned, field_set, map, go.sample_step_mm);
  try {
    return grade_toolpaths(
        planned, go,
        [&field_set, map] { return std::make_unique<FieldSetSampler>(field_set, map); }, report,
        progress);
  } catch (const GradeBudgetExceeded& e) {
    const std::size_t c = graded_job_channels(job).at(e.channel());
    const fields::ChannelSpec& spec = job.channels[c];
    throw InputError(job.source.string(), "channels." + spec.name + ".tolerance",
                     "grading channel '" + spec.name + "' would make more than " +
                         std::to_string(e.limit()) + " constant pieces (tolerance " +
                         format_fixed(spec.tolerance, 9) + ", process.min_segment_mm " +
                         format_fixed(job.process.min_segment_mm, 9) +
                         ", process.setpoint_ramp_mm " +
                         format_fixed(job.process.setpoint_ramp_mm, 3) +
                         "): raise the tolerance or min_segment_mm (each piece becomes a point "
                         "of the G-code)");
  }
}

double modulated_length_mm(const Job& job, const Toolpaths& graded) {
  const ChannelSchema& schema = graded.channels;
  std::vector<std::size_t> graded_slots;
  for (std::size_t c : graded_job_channels(job))
    graded_slots.push_back(static_cast<std::size_t>(schema.index_of(job.channels[c].name)));
  double length_mm = 0.0;
  for (const LayerToolpaths& l : graded.layers)
    for_each_segment(l, deposition_paths, [&](const Segment& s) {
      const bool off = std::any_of(graded_slots.begin(), graded_slots.end(), [&](std::size_t g) {
        return schema.off_nominal(g, l.channel(s.i, g));
      });
      if (off) length_mm += s.length_mm();
    });
  return length_mm;
}

void check_job(const Job& job, std::vector<std::string>* warnings) {
  const std::vector<PlacedPart> parts = load_and_place_parts(job, warnings);
  const std::size_t build_index = build_index_of(job);
  const PlacedPart& build = parts[build_index];
  const std::vector<Layer> plan =
      attributed(job, "process", [&] { return plan_mesh_layers(build.mesh, slice_options(job)); });
  if (plan.empty())
    throw InputError(job.source.string(), part_field(build_index, "mesh"),
                     "the build part gives no layers (flat or empty mesh?)");
  check_clipping_parts(parts, build, warnings);
  check_children(job, parts, build, warnings);
  // The planner's settings, as a run maps them (a pattern the planner lacks fails here).
  io::region_settings_for(job);
  // Fields: compiled, files read and the voxel budget checked, without building a grid.
  // Parts a run evaluates from exact sections need no grid (only their names are read here).
  attributed(job, "channels", [&] {
    const auto meshes = meshes_by_name(parts);
    fields::PlanarSections sections;
    for (const std::string& name :
         fields::parts_for_sections(job.channels, meshes, job.sdf, build.name))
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
  const std::vector<PlacedPart>& parts = result.parts;
  result.build_index = build_index_of(job);
  const PlacedPart& build = parts[result.build_index];
  summary.timings.load_s = seconds_since(t0);

  t0 = Clock::now();
  result.stack = slice_build(job, build, &summary.warnings, progress);
  result.clipping = clip_build(job, parts, build.name, result.stack, &summary.warnings);
  summary.timings.slice_s = seconds_since(t0);

  // The fields do not depend on the paths: they are built while the layers are planned (the
  // OpenVDB module's loading and meshToVolume's serial stretches then overlap planning).
  const bool grading = !graded_job_channels(job).empty();
  const auto plan_paths = [&] {
    const auto t = Clock::now();
    result.planned = plan_build(job, parts, result.stack, channel_schema(job), &result.plan);
    summary.timings.plan_s = seconds_since(t);
  };
  const auto make_fields = [&] {
    const auto t = Clock::now();
    const fields::PlanarSections planes = section_planes(job, parts, build.name, result.stack);
    result.fields = build_fields(job, parts, build.name, result.stack, planes, cache, progress);
    summary.timings.fields_s = seconds_since(t);
  };
  if (grading)
    run_both(plan_paths, make_fields);
  else
    plan_paths();
  summary.segments_planned = result.planned.segment_count();

  if (grading) {
    for (const std::string& w : result.fields->report().warnings) summary.warnings.push_back(w);

    t0 = Clock::now();
    result.graded = grade_build(job, result.planned, *result.fields, &result.grade, progress);
    if (job.lpbf && job.lpbf->power_mode == io::PowerMode::PerVector) {
      std::vector<std::string> names;
      for (std::size_t c : graded_job_channels(job)) names.push_back(job.channels[c].name);
      result.graded = per_vector_values(job, result.planned, result.graded, names, result.grade,
                                        result.per_vector, &summary.warnings);
    }
    summary.timings.grade_s = seconds_since(t0);
  } else {
    result.graded = result.planned;
    result.grade.segments_in = result.grade.segments_out = result.planned.segment_count();
  }
  const Toolpaths& graded = result.graded;
  summary.layers = graded.layers.size();
  summary.segments_graded = graded.segment_count();
  summary.deposition_length_mm = graded.deposition_length_mm();
  summary.modulated_length_mm = modulated_length_mm(job, graded);
  for (std::size_t c : graded_job_channels(job))
    result.graded_channels.push_back(job.channels[c].name);
  if (!result.graded_channels.empty()) {
    result.children = child_coverage(job, result);
    grading_warnings(job, result, summary.warnings);
  }
  if (job.lpbf) result.cli = scan_program(job, graded, &summary.warnings);
  return result;
}

void check_strict(const Job& job, const std::vector<std::string>& warnings) {
  if (warnings.empty()) return;
  std::string list;
  for (const std::string& w : warnings) list += "\n  warning: " + w;
  throw StrictRefusal(job.source.string(), "",
                      "refused under --strict: " + std::to_string(warnings.size()) +
                          " warning(s), nothing written" + list);
}

RunSummary run_job(const Job& job, const RunOptions& options) {
  return run_job_result(job, options).summary;
}

JobResult run_job_result(const Job& job, const RunOptions& options) {
  // An output folder that cannot be one, or that holds what vgrade did not write, fails now,
  // not after the whole job was computed.
  if (options.write_outputs) {
    std::error_code ec;
    for (std::filesystem::path p = options.output_dir; !p.empty(); p = p.parent_path()) {
      if (std::filesystem::exists(p, ec)) {
        if (!std::filesystem::is_directory(p, ec))
          throw InputError(options.output_dir.string(), "",
                           "cannot create the output folder: " + p.string() +
                               " is a file, not a folder");
        break;
      }
      if (p == p.parent_path()) break;
    }
    check_replaceable_folder(options.output_dir);
    if (options.export_meshes_dir && !path_inside(*options.export_meshes_dir, options.output_dir))
      check_replaceable_folder(*options.export_meshes_dir);
  }
  std::optional<JobCache> cache;
  if (!options.grid_cache_dir.empty()) cache.emplace(1, options.grid_cache_dir);
  JobResult result = compute_job(job, options.progress, cache ? &*cache : nullptr);
  if (cache) {
    const JobCache::Stats st = cache->stats();
    result.summary.grid_files_read = st.grid_file_reads;
    result.summary.grid_files_written = st.grid_file_writes;
    result.summary.grid_file_errors = st.grid_file_errors;
  }
  if (options.strict) check_strict(job, result.summary.warnings);
  if (options.write_outputs) write_job_outputs(job, result, options);
  return result;
}

}  // namespace vgrade::pipeline
