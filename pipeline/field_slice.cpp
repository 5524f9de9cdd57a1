#include "pipeline/field_slice.hpp"

#include <openvdb/io/File.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "core/format.hpp"
#include "engine/layer_plan.hpp"
#include "fields/field_set.hpp"
#include "fields/sdf_grid.hpp"
#include "fields/vdb_access.hpp"
#include "core/atomic_file.hpp"
#include "io/exr_io.hpp"
#include "pipeline/job_runner.hpp"
#include "render/field_panels.hpp"

namespace vgrade::pipeline {

// The job and sweep types of the file formats this stage reads.
using namespace vgrade::io;

namespace {

struct BuiltFields {
  std::vector<PlacedPart> parts;
  std::size_t build_index = 0;
  std::shared_ptr<const fields::FieldSet> set;
  /// Distance grids of parts no channel refers to (the set holds the others).
  std::map<std::string, fields::SdfGrid> extra;
};

/// Every part gets a distance grid: referenced ones from the field set, the rest built here.
BuiltFields build_all_fields(const Job& job, std::vector<PlacedPart> parts,
                             const ProgressFn& progress) {
  BuiltFields b;
  b.parts = std::move(parts);
  b.build_index = static_cast<std::size_t>(job.find_part(job.build_part().name));
  // The fields stage of a run, on distance grids only (a slice plane is not a layer plane, so
  // there are no exact sections to evaluate).
  b.set = build_fields(job, b.parts, b.parts[b.build_index].name, LayerStack{}, {}, nullptr,
                       progress);
  const std::vector<std::string> have = b.set->sdf_names();
  for (const PlacedPart& p : b.parts)
    if (std::find(have.begin(), have.end(), p.name) == have.end())
      b.extra.emplace(p.name, fields::build_sdf(p.mesh, job.sdf, p.name, nullptr, progress));
  return b;
}

}  // namespace

SlicePlane parse_slice_plane(const std::string& text) {
  SlicePlane plane;
  const auto eq = text.find('=');
  if (eq != 1 || text.size() < 3 || (text[0] != 'x' && text[0] != 'y' && text[0] != 'z'))
    throw InputError("--plane", "", "expected x=VALUE, y=VALUE or z=VALUE, got '" + text + "'");
  plane.axis = text[0] - 'x';
  const char* first = text.data() + 2;
  const char* last = text.data() + text.size();
  const auto res = std::from_chars(first, last, plane.value_mm);
  if (res.ec != std::errc() || res.ptr != last || !std::isfinite(plane.value_mm))
    throw InputError("--plane", "", "'" + text.substr(2) + "' is not a number");
  return plane;
}

namespace {

/// The picture's frame around the build part's box (plus the margin) on the plane: axes,
/// origin (top left) and size in pixels, no values. Too many pixels is an input error.
FieldSlice framed_slice(const BBox3& box, const FieldSliceOptions& options, double pixel) {
  FieldSlice s;
  s.pixel_mm = pixel;
  const int axis = options.plane.axis;
  // Right and up of the picture, seen from the positive side for z, from -y for y, +x for x.
  if (axis == 2) {
    s.u_axis = {1, 0, 0};
    s.v_axis = {0, 1, 0};
  } else if (axis == 1) {
    s.u_axis = {1, 0, 0};
    s.v_axis = {0, 0, 1};
  } else {
    s.u_axis = {0, 1, 0};
    s.v_axis = {0, 0, 1};
  }
  const double lo_u = dot(box.min, s.u_axis) - options.margin_mm;
  const double hi_u = dot(box.max, s.u_axis) + options.margin_mm;
  const double lo_v = dot(box.min, s.v_axis) - options.margin_mm;
  const double hi_v = dot(box.max, s.v_axis) + options.margin_mm;
  // Counted in double first: a tiny pixel gives counts far past int (the cast was undefined
  // and wrapped to a 1 x 1 picture).
  const double w = std::max(1.0, std::ceil((hi_u - lo_u) / pixel));
  const double h = std::max(1.0, std::ceil((hi_v - lo_v) / pixel));
  if (!(w * h <= static_cast<double>(options.max_pixels))) {
    const double fits = pixel * std::sqrt(w * h / static_cast<double>(options.max_pixels));
    throw InputError(Param::SliceResolution, "",
                     format_g(w) + " x " + format_g(h) + " pixels is too many (limit " +
                         std::to_string(options.max_pixels) + "); use a resolution of " +
                         format_fixed(fits * 1.01, 3) + " mm or coarser");
  }
  s.width = static_cast<int>(w);
  s.height = static_cast<int>(h);
  Vec3 normal{};
  (axis == 0 ? normal.x : axis == 1 ? normal.y : normal.z) = 1.0;
  s.origin = s.u_axis * lo_u + s.v_axis * hi_v + normal * options.plane.value_mm;

  return s;
}

}  // namespace

FieldSlice slice_fields(const Job& job, const FieldSliceOptions& options) {
  // 0 means the finest voxel size; anything else must be a positive finite length.
  const double pixel =
      options.resolution_mm == 0.0 ? job.sdf.finest_voxel_mm() : options.resolution_mm;
  if (!(pixel > 0) || !std::isfinite(pixel))
    throw InputError(Param::SliceResolution, "",
                     "must be a positive number of millimetres, got " + format_g(pixel));
  // The picture's frame (and its pixel limit) from the placed parts, before any grid is built.
  std::vector<PlacedPart> parts = load_and_place_parts(job, nullptr);
  const auto build = static_cast<std::size_t>(job.find_part(job.build_part().name));
  const BBox3 box = parts[build].mesh.bbox();
  FieldSlice s = framed_slice(box, options, pixel);
  BuiltFields built = build_all_fields(job, std::move(parts), options.progress);
  const std::size_t pixels = static_cast<std::size_t>(s.width) * s.height;

  // Layer index of each row (formulas may use `layer`), from the build part's layer plan.
  LayerPlanOptions lp;
  lp.layer_height_mm = job.process.layer_height_mm;
  lp.first_layer_height_mm = job.process.first_layer_height_mm;
  const std::vector<Layer> layers = plan_layers(box.min.z, box.max.z, lp);
  auto layer_at = [&](double z) {
    for (const Layer& l : layers)
      if (z < l.z_top) return l.index;
    return layers.empty() ? 0 : layers.back().index;
  };

  const std::size_t channels = built.set->channel_count();
  for (std::size_t c = 0; c < channels; ++c) {
    s.names.push_back(built.set->channel(c).name);
    s.is_distance.push_back(false);
  }
  std::vector<std::string> sdf_parts;
  for (const PlacedPart& p : built.parts) sdf_parts.push_back(p.name);
  for (const std::string& name : sdf_parts) {
    s.names.push_back("sdf." + name);
    s.is_distance.push_back(true);
  }
  s.values.assign(s.names.size(), std::vector<float>(pixels));
  s.layer = layer_at(s.origin.z);

  std::vector<Vec3> row(static_cast<std::size_t>(s.width));
  std::vector<double> out(row.size());
  fields::Sampler sampler(*built.set);
  for (int j = 0; j < s.height; ++j) {
    for (int i = 0; i < s.width; ++i)
      row[static_cast<std::size_t>(i)] =
          s.origin + s.u_axis * ((i + 0.5) * pixel) - s.v_axis * ((j + 0.5) * pixel);
    const int layer = layer_at(row[0].z);
    const std::size_t base = static_cast<std::size_t>(j) * s.width;
    for (std::size_t c = 0; c < channels; ++c) {
      built.set->sample(c, row, layer, out, sampler);
      std::copy(out.begin(), out.end(), s.values[c].begin() + base);
    }
    for (std::size_t k = 0; k < sdf_parts.size(); ++k) {
      const auto it = built.extra.find(sdf_parts[k]);
      if (it != built.extra.end())
        it->second.accessor().distance(row, out);  // as the field set reads its own grids
      else
        built.set->sample_sdf(sdf_parts[k], row, out, sampler);
      std::copy(out.begin(), out.end(), s.values[channels + k].begin() + base);
    }
    if (!report_progress(options.progress, "sampling plane", (j + 1.0) / s.height))
      throw Cancelled("fields slice");
  }
  return s;
}

void write_field_slice_exr(const FieldSlice& slice, const std::filesystem::path& path,
                           const std::string& plane_text) {
  std::vector<ExrChannel> channels;
  for (std::size_t c = 0; c < slice.names.size(); ++c)
    channels.push_back({slice.names[c], slice.values[c]});
  ExrAttributes attrs;
  attrs["vgrade.origin"] = slice.origin;
  attrs["vgrade.u_axis"] = slice.u_axis;
  attrs["vgrade.v_axis"] = slice.v_axis;
  attrs["vgrade.pixel_mm"] = slice.pixel_mm;
  attrs["vgrade.plane"] = plane_text;
  attrs["vgrade.layer"] = slice.layer;
  write_exr(path, slice.width, slice.height, channels, attrs);
}

void write_field_slice_png(const FieldSlice& slice, const std::filesystem::path& path) {
  std::vector<render::FieldPanel> panels;
  for (std::size_t c = 0; c < slice.names.size(); ++c)
    panels.push_back({slice.names[c], slice.values[c], slice.is_distance[c]});
  render::render_field_panels(panels, slice.width, slice.height).write_png(path);
}

void write_job_grids_vdb(const Job& job, const std::filesystem::path& path,
                         const ProgressFn& progress) {
  BuiltFields built = build_all_fields(job, load_and_place_parts(job, nullptr), progress);
  openvdb::GridPtrVec grids;
  for (const PlacedPart& p : built.parts) {
    const auto it = built.extra.find(p.name);
    openvdb::FloatGrid::ConstPtr grid = it != built.extra.end()
                                            ? fields::openvdb_grid(it->second)
                                            : fields::openvdb_grid(*built.set, p.name);
    openvdb::FloatGrid::Ptr copy = grid->deepCopy();
    copy->setName("sdf." + p.name);
    copy->setGridClass(openvdb::GRID_LEVEL_SET);
    grids.push_back(copy);
  }
  openvdb::initialize();
  // OpenVDB writes to a file name: a unique temporary next to the target, then renamed.
  AtomicPath tmp(path);
  try {
    openvdb::io::File file(tmp.path().string());
    file.write(grids);
    file.close();
  } catch (const std::exception& e) {
    throw InputError(path.string(), "", std::string("cannot write the grids: ") + e.what());
  }
  tmp.commit();
}

}  // namespace vgrade::pipeline
