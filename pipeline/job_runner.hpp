#pragma once
/// \file job_runner.hpp
/// Runs a whole job through its stages (stages.hpp): load and place the parts, slice the build
/// part, plan its toolpaths, build the fields, grade the toolpaths and write the G-code,
/// report.json and previews.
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
#include "engine/grading.hpp"
#include "engine/layer_stack.hpp"
#include "engine/path_planner.hpp"
#include "engine/per_vector.hpp"
#include "engine/toolpath.hpp"
#include "fields/field_set.hpp"
#include "io/cli_writer.hpp"
#include "io/job_file.hpp"
#include "pipeline/grade_checks.hpp"
#include "pipeline/job_cache.hpp"
#include "pipeline/stages.hpp"
#include "render/figure.hpp"

namespace vgrade::pipeline {

struct RunOptions {
  /// Created if missing. Replaced as a whole (core/atomic_folder.hpp): it must be new, empty
  /// or the output folder of an earlier run.
  std::filesystem::path output_dir;
  /// Folder of distance grids kept between runs (see JobCache); empty = none.
  std::filesystem::path grid_cache_dir;
  bool previews = true;  ///< layer previews, the overview and emboss maps in previews/
  /// view.html: the 3-D viewer page of the written G-code (pipeline/view_page.hpp).
  bool view = false;
  std::size_t max_layer_previews = 12;                   ///< evenly spread over the layers
  render::FigureFormat picture_format = render::FigureFormat::Png;  ///< of the previews
  /// Placed parts as binary STL (a folder inside output_dir is part of its set; one outside
  /// is a set of its own, replaced as a whole like output_dir).
  std::optional<std::filesystem::path> export_meshes_dir;
  /// More files of the output set, relative to output_dir (a batch variant's input hash).
  std::vector<std::pair<std::filesystem::path, std::string>> extra_files;
  bool write_outputs = true;                             ///< false: compute only (validate)
  /// Refuse a job that gives any warning (InputError naming the job and every warning),
  /// before anything is written.
  bool strict = false;
  ProgressFn progress;
};

/// Stage timings in seconds (wall clock; not written to any file, so outputs stay
/// byte-identical). A graded job builds its fields while it plans: plan_s and fields_s overlap.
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
  std::vector<ChildCoverage> children;  ///< per child part a graded channel reads
  std::optional<io::CliProgram> cli;    ///< an lpbf job's scan vectors (pipeline/lpbf_outputs.hpp)
  /// lpbf.power_mode per_vector: what one value per vector cost, per graded channel.
  std::vector<std::pair<std::string, PerVectorChannelReport>> per_vector;
  RunSummary summary;
};

/// A job refused under RunOptions::strict (or BatchOptions::strict) for its warnings.
class StrictRefusal : public InputError {
 public:
  using InputError::InputError;
};

/// Throws StrictRefusal naming the job file and listing `warnings`, when there are any.
void check_strict(const io::Job& job, const std::vector<std::string>& warnings);

/// Runs the pure part of a job (load, place, slice, plan, fields, grade). Writes nothing.
/// With `cache`, meshes and field sets are taken from / added to it.
JobResult compute_job(const io::Job& job, const ProgressFn& progress = {}, JobCache* cache = nullptr);

/// Most field evaluations a grade may need (samples along the paths × fields of each sampled
/// channel), estimated before the first sample: past it the job is refused naming `channels`
/// (10⁹ is ~40 s of sampling on one core: 4 channels × 256 expressions on the 20 mm cube
/// sampled 2.5·10⁷ field values per second).
inline constexpr double kMaxFieldEvaluations = 1e9;

/// Output files rendered in memory: (path inside the output folder, bytes).
using OutputFiles = std::vector<std::pair<std::filesystem::path, std::string>>;

/// Checks every graded value (io::check_gcode_values with the job's ranges) and renders the
/// G-code, report.json and previews (when options.previews) of a computed job, in memory:
/// everything write_job_outputs writes except exported meshes. `validate --dry-run` stops here.
OutputFiles render_job_outputs(const io::Job& job, const JobResult& result,
                               const RunOptions& options);

/// Renders (render_job_outputs) and writes a computed job's outputs, with placed meshes, as one
/// set into options.output_dir (core/atomic_folder.hpp).
void write_job_outputs(const io::Job& job, JobResult& result, const RunOptions& options);

/// The G-code a computed job writes, in memory (the bytes write_job_outputs writes). Throws
/// InputError when a graded value is outside its channel's range or not writable.
std::string job_gcode_text(const io::Job& job, const JobResult& result);

/// The report.json a computed job writes, in memory (the bytes write_job_outputs writes).
std::string job_report_json(const io::Job& job, const JobResult& result);

/// Everything a run checks before its heavy work, without slicing, building grids or writing:
/// meshes load and place, the layer count fits its limit, every channel's fields compile and
/// their grids fit the voxel budget. Throws InputError naming the job file and key.
void check_job(const io::Job& job, std::vector<std::string>* warnings);

/// Runs `job` and writes its outputs into options.output_dir.
RunSummary run_job(const io::Job& job, const RunOptions& options);

/// run_job, keeping what the job computed (`summary` lists the files written).
JobResult run_job_result(const io::Job& job, const RunOptions& options);

}  // namespace vgrade::pipeline
