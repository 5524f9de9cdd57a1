#pragma once
/// \file field_slice.hpp
/// Inspection of a job's fields on a plane: every parameter channel and every distance field
/// sampled on a regular grid of an axis-aligned plane, written as a float EXR (one named
/// channel each, `sdf.<part>` for distances), a PNG preview with colour maps and legends, and
/// the distance grids as a .vdb that OpenVDB's own tools read.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "core/progress.hpp"
#include "io/job_file.hpp"

namespace vgrade::pipeline {

/// An axis-aligned plane: `axis` 0 = x, 1 = y, 2 = z, at `value_mm`.
struct SlicePlane {
  int axis = 2;
  double value_mm = 0.0;
};

/// Parses "z=12.5", "x=0", "y=-3" (InputError naming `--plane` otherwise).
SlicePlane parse_slice_plane(const std::string& text);

struct FieldSliceOptions {
  SlicePlane plane;
  double resolution_mm = 0.0;        ///< pixel size; 0 = the job's voxel size
  double margin_mm = 2.0;            ///< around the build part's extent on the plane
  std::size_t max_pixels = 16u << 20;///< refuse larger images (say which resolution fits)
  ProgressFn progress;
};

/// The sampled plane. Pixel (i, j) (row j from the top) has its centre at
/// origin + (i + 0.5)·pixel·u − (j + 0.5)·pixel·v, u and v the plane's axes (right, up).
struct FieldSlice {
  int width = 0;
  int height = 0;
  double pixel_mm = 0.0;
  Vec3 origin{};      ///< the top-left corner of the image in the job frame
  Vec3 u_axis{};      ///< image right
  Vec3 v_axis{};      ///< image up
  int layer = 0;      ///< the build layer the plane's height falls in (for `layer` in formulas)
  std::vector<std::string> names;           ///< channel names, then "sdf.<part>"
  std::vector<std::vector<float>> values;   ///< per name, width·height, row-major from the top
  std::vector<bool> is_distance;            ///< per name
};

/// Builds the job's fields and samples them on the plane. Writes nothing.
FieldSlice slice_fields(const io::Job& job, const FieldSliceOptions& options);

/// Writes the slice as a float EXR with the plane's origin, axes and pixel size in the header
/// (attributes `vgrade.origin`, `vgrade.u_axis`, `vgrade.v_axis`, `vgrade.pixel_mm`,
/// `vgrade.plane`).
void write_field_slice_exr(const FieldSlice& slice, const std::filesystem::path& path,
                           const std::string& plane_text);

/// A PNG with one panel per channel (at most 6): viridis for parameters, a diverging map
/// centred on 0 for distances, each with a legend.
void write_field_slice_png(const FieldSlice& slice, const std::filesystem::path& path);

/// Builds the job's fields and writes every distance grid (named after its part) to a .vdb.
void write_job_grids_vdb(const io::Job& job, const std::filesystem::path& path,
                         const ProgressFn& progress = {});

}  // namespace vgrade::pipeline
