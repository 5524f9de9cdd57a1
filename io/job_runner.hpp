#pragma once
/// \file job_runner.hpp
/// Runs a whole job: load and place the parts, slice the build part, plan its toolpaths, build
/// the fields, grade the toolpaths and write the G-code, report.json and previews.
///
/// Everything is computed before the first file is written, and every file is written under a
/// temporary name and renamed, so a failing job leaves no partial output.

#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "core/transform.hpp"
#include "engine/clipping.hpp"
#include "engine/grading.hpp"
#include "engine/layer_stack.hpp"
#include "engine/path_planner.hpp"
#include "engine/toolpath.hpp"
#include "fields/field_set.hpp"
#include "io/job_file.hpp"

namespace vgrade::io {

struct RunOptions {
  std::filesystem::path output_dir;                      ///< created if missing
  /// Folder of distance grids kept between runs (see JobCache); empty = none.
  std::filesystem::path grid_cache_dir;
  bool previews = true;                                  ///< layer and emboss-map PNGs
  std::size_t max_layer_previews = 12;                   ///< evenly spread over the layers
  std::optional<std::filesystem::path> export_meshes_dir;///< placed parts as binary STL
  bool write_outputs = true;                             ///< false: compute only (validate)
  ProgressFn progress;
};

/// A part after loading and placement, in the job (machine) frame.
struct PlacedPart {
  std::string name;
  PartRole role = PartRole::Build;
  TriangleMesh mesh;
  Affine3 transform;  ///< file coordinates → job frame
};

/// Stage timings in seconds (wall clock; not written to any file, so outputs stay
/// byte-identical).
struct RunTimings {
  double load_s = 0, slice_s = 0, plan_s = 0, fields_s = 0, grade_s = 0, write_s = 0;
};

struct RunSummary {
  std::size_t layers = 0;
  std::size_t segments_planned = 0;
  std::size_t segments_graded = 0;
  double deposition_length_mm = 0.0;
  double modulated_length_mm = 0.0;
  std::vector<std::filesystem::path> files;  ///< written, in order
  std::vector<std::string> warnings;
  RunTimings timings;
  /// With RunOptions::grid_cache_dir: grids read from it, written to it, and failed writes.
  std::size_t grid_files_read = 0, grid_files_written = 0, grid_file_errors = 0;
};

/// Everything a job computes, before anything is written.
struct JobResult {
  std::vector<PlacedPart> parts;  ///< job order
  std::size_t build_index = 0;
  LayerStack stack;               ///< the build part's layers, clipping parts removed
  ClippingReport clipping;        ///< what the clipping parts removed (no parts: empty)
  Toolpaths planned;              ///< ungraded (nominal values)
  Toolpaths graded;
  PlanReport plan;
  GradeReport grade;
  std::vector<std::string> graded_channels;  ///< names, in GradeReport::channels order
  std::shared_ptr<const fields::FieldSet> fields;  ///< null when nothing is graded
  RunSummary summary;
};

/// Loaded meshes (keyed by file path), built field sets (keyed by the channels, the SDF
/// settings, the build part's name and the bytes of every placed part) and distance grids
/// (keyed by the part's name and bytes and the grid's settings, so field sets that differ only
/// in values share them; at most 2 × max_field_sets kept) shared between jobs,
/// e.g. the variants of a batch. Thread-safe: concurrent compute_job calls may share one cache;
/// a second caller asking for an entry being built waits for it. Entries live as long as the
/// cache, except that at most `max_field_sets` field sets are kept (the oldest is dropped first;
/// jobs still using it keep their copy). A failed build is remembered and rethrown. Results are
/// the same as without a cache.
class JobCache {
 public:
  struct Stats {
    std::size_t mesh_hits = 0, mesh_loads = 0;
    std::size_t field_set_hits = 0, field_set_builds = 0;
    std::size_t grid_hits = 0, grid_builds = 0;  ///< distance grids, shared between field sets
    /// With a grid folder: grids read from it instead of built, written to it, and writes
    /// that failed (the run goes on; the grid is just not kept).
    std::size_t grid_file_reads = 0, grid_file_writes = 0, grid_file_errors = 0;
  };
  struct Impl;

  /// With `grid_dir`, distance grids are also kept there as .vgrid files between processes (a
  /// grid cache: named by a hash of the part's bytes and the grid settings, read before a
  /// grid is built, written after; a spoiled file is built again and replaced). Outputs are
  /// byte-identical with or without it. Nothing removes old files: delete the folder to
  /// reclaim the space.
  explicit JobCache(std::size_t max_field_sets = 16, std::filesystem::path grid_dir = {});
  ~JobCache();
  JobCache(const JobCache&) = delete;
  JobCache& operator=(const JobCache&) = delete;

  Stats stats() const;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Runs the pure part of a job (load, place, slice, plan, fields, grade). Writes nothing.
/// With `cache`, meshes and field sets are taken from / added to it.
JobResult compute_job(const Job& job, const ProgressFn& progress = {}, JobCache* cache = nullptr);

/// Writes G-code, report.json, previews (and placed meshes) of a computed job.
void write_job_outputs(const Job& job, JobResult& result, const RunOptions& options);

/// Loads every part's mesh and places it (own transform, parent composition, placement helper).
/// Throws InputError naming the job file and the part's JSON path.
std::vector<PlacedPart> load_and_place_parts(const Job& job, std::vector<std::string>* warnings,
                                             JobCache* cache = nullptr);

/// Each placed part's mesh by part name (what build_field_set takes).
std::map<std::string, const TriangleMesh*> meshes_by_name(const std::vector<PlacedPart>& parts);

/// Everything a run checks before its heavy work, without slicing, building grids or writing:
/// meshes load and place, the layer count fits its limit, every channel's fields compile and
/// their grids fit the voxel budget. Throws InputError naming the job file and key.
void check_job(const Job& job, std::vector<std::string>* warnings);

/// Runs `job` and writes its outputs into options.output_dir.
RunSummary run_job(const Job& job, const RunOptions& options);

}  // namespace vgrade::io
