#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <set>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "engine/placement.hpp"
#include "io/gcode_writer.hpp"
#include "io/mesh_writer.hpp"
#include "pipeline/job_runner.hpp"
#include "pipeline/run_report.hpp"
#include "render/png_writer.hpp"
#include "render/toolpath_preview.hpp"

namespace vgrade::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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

/// One output file, rendered in memory.
struct Render {
  std::filesystem::path file;  ///< relative to the output folder
  int cost = 0;                ///< 2 emboss maps, 1 the G-code, 0 the rest
  std::function<std::string()> bytes;
};

/// Layer previews (evenly spread, coloured by the first graded channel, else by path kind) and
/// one emboss map per child part (or one along -Y when grading has no child).
void add_preview_renders(const JobResult& result, const RunOptions& options,
                         std::vector<Render>& renders) {
  const Toolpaths& graded = result.graded;
  const std::vector<PlacedPart>& parts = result.parts;
  const PlacedPart& build = parts[result.build_index];
  int colour_channel = -1;
  if (!result.graded_channels.empty())
    colour_channel = graded.channels.index_of(result.graded_channels.front());
  const std::size_t n = graded.layers.size();
  const std::size_t count = std::min(options.max_layer_previews, n);
  std::set<std::size_t> picks;
  for (std::size_t k = 0; k < count; ++k)
    picks.insert(count == 1 ? 0 : (k * (n - 1)) / (count - 1));
  for (std::size_t layer : picks) {
    render::PreviewOptions po;
    po.channel = colour_channel;
    char name[64];
    std::snprintf(name, sizeof name, "previews/layer_%04zu.png", layer);
    renders.push_back({name, 0, [&graded, layer, po] {
                         return render::encode_png(
                             render::render_layer_preview(graded, layer, po).image());
                       }});
  }
  if (colour_channel < 0) return;
  const auto emboss_map = [&](const std::string& file, Vec3 u, Vec3 v, std::string title) {
    render::PreviewOptions po;
    po.width_px = 1100;
    po.height_px = 900;
    po.title = std::move(title);
    const auto channel = static_cast<std::size_t>(colour_channel);
    renders.push_back({file, 2, [&graded, channel, u, v, po] {
                         return render::encode_png(
                             render::render_emboss_map(graded, channel, u, v, po).image());
                       }});
  };
  bool any = false;
  for (const PlacedPart& p : parts) {
    if (p.role != io::PartRole::Child) continue;
    any = true;
    const auto [u, v] =
        emboss_axes(p.mesh, build.mesh.bbox(), result.stack.to_machine.apply_linear({0, 0, 1}));
    emboss_map("previews/emboss_map_" + p.name + ".png", u, v, "EMBOSS MAP: " + p.name);
  }
  if (!any) emboss_map("previews/emboss_map.png", {1, 0, 0}, {0, 0, 1}, "");
}

/// Renders every file in parallel, each into its own slot, the costliest first.
std::vector<std::pair<std::filesystem::path, std::string>> render_all(
    const std::vector<Render>& renders) {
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
  return files;
}

/// The placed parts as binary STL files in `dir` (machine frame).
void export_meshes(const std::vector<PlacedPart>& parts, const std::filesystem::path& dir,
                   RunSummary& summary) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), "", "cannot create the folder: " + ec.message());
  for (const PlacedPart& p : parts) {
    const auto path = dir / (p.name + ".stl");
    io::write_binary_stl(path, p.mesh, "vgrade part " + p.name + " (machine frame, mm)");
    summary.files.push_back(path);
  }
}

}  // namespace

void write_job_outputs(const io::Job& job, JobResult& result, const RunOptions& options) {
  RunSummary& summary = result.summary;
  const Toolpaths& graded = result.graded;
  // Render everything in memory first, then write: no partial output on failure. The files are
  // independent, so they are rendered in parallel, the longest first (an emboss map draws every
  // segment of the part, then the G-code).
  auto t0 = Clock::now();
  std::vector<Render> renders;
  const std::string base = job.name.empty() ? "job" : job.name;
  const std::string gcode_name =
      job.output.gcode_file.empty() ? base + ".gcode" : job.output.gcode_file;
  renders.push_back({gcode_name, 1, [&] { return io::gcode_to_string(graded, job.output.gcode); }});

  RunReportInput ri{job,         result.stack, result.planned,   graded,
                    result.plan, result.grade, summary.warnings, result.graded_channels};
  if (result.fields) ri.fields = &result.fields->report();
  if (!result.clipping.parts.empty()) ri.clipping = &result.clipping;
  ri.placements = placement_reports(job, result.parts);
  renders.push_back({"report.json", 0, [&, ri] { return run_report_json(ri); }});
  if (options.previews) add_preview_renders(result, options, renders);
  const auto files = render_all(renders);

  std::error_code ec;
  std::filesystem::create_directories(options.output_dir / "previews", ec);
  if (ec)
    throw InputError(options.output_dir.string(), "", "cannot create the output folder: " +
                                                          ec.message());
  // Temporaries a killed run left (their writer is gone) are removed, not kept for ever.
  remove_stale_temporaries(options.output_dir);
  remove_stale_temporaries(options.output_dir / "previews");
  for (const auto& [rel, bytes] : files) {
    const auto path = options.output_dir / rel;
    write_file_atomically(path, bytes);
    summary.files.push_back(path);
  }
  if (options.export_meshes_dir) export_meshes(result.parts, *options.export_meshes_dir, summary);
  summary.timings.write_s = seconds_since(t0);
}

}  // namespace vgrade::pipeline
