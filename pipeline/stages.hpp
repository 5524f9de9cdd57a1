#pragma once
/// \file stages.hpp
/// The stages of a job, each a function of its inputs (plus a progress hook): place, slice,
/// clip, plan, sections, fields, grade; outputs are in job_runner.hpp. compute_job chains them;
/// `vgrade run`, `slice`, `fields slice`, `batch` and the tests call the same functions.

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
#include "engine/placement.hpp"
#include "engine/slicer.hpp"
#include "engine/toolpath.hpp"
#include "fields/field_set.hpp"
#include "io/job_file.hpp"
#include "pipeline/job_cache.hpp"

namespace vgrade::pipeline {

/// A part after loading and placement, in the job (machine) frame.
struct PlacedPart {
  std::string name;
  io::PartRole role = io::PartRole::Build;
  TriangleMesh mesh;
  Affine3 transform;  ///< file coordinates → job frame
  /// What the placement helper chose for a part placed onto a surface (report.json's
  /// "placements"); unset for other parts.
  std::optional<SurfacePlacementResult> placement;
  /// What `repair` changed in the part's mesh (report.json's "repairs"); unset when the part
  /// does not ask for a repair.
  std::optional<repair::RepairReport> repair;
};

/// Place: loads every part's mesh and places it (own transform, parent composition, placement
/// helper). Throws InputError naming the job file and the part's JSON path. With `cache`,
/// meshes are shared through it.
std::vector<PlacedPart> load_and_place_parts(const io::Job& job,
                                             std::vector<std::string>* warnings,
                                             JobCache* cache = nullptr);

/// Each placed part's mesh by part name (what build_field_set takes).
std::map<std::string, const TriangleMesh*> meshes_by_name(const std::vector<PlacedPart>& parts);

/// The slicing settings of a job's build part.
SliceOptions slice_options(const io::Job& job);

/// Slice: the build part's layers. Throws InputError when it gives none.
LayerStack slice_build(const io::Job& job, const PlacedPart& build,
                       std::vector<std::string>* warnings, const ProgressFn& progress = {});

/// Clip: removes the clipping parts' volume from the build's layers (cut at the same planes)
/// before planning; warns when one removes nothing or fields read the uncut part's distance.
/// Throws InputError when nothing of the build part is left.
ClippingReport clip_build(const io::Job& job, const std::vector<PlacedPart>& parts,
                          const std::string& build_name, LayerStack& stack,
                          std::vector<std::string>* warnings);

/// The cheap form of clip_build's check for validate: a warning for each clipping part whose
/// bounding box misses the build part's.
void check_clipping_parts(const std::vector<PlacedPart>& parts, const PlacedPart& build,
                          std::vector<std::string>* warnings);

/// The job's channels: every job channel, and `esp` for ded-esp even when nothing grades it.
ChannelSchema channel_schema(const io::Job& job);

/// Plan: the build part's toolpaths with nominal channel values, shaped by the settings parts
/// (cut at the build's layers; the first listed wins where they overlap).
/// With `sink`, each layer goes to it in order as it is planned (plan_toolpaths_streamed) and
/// the result holds none; powder-bed scan vectors are not planned that way (InternalError).
Toolpaths plan_build(const io::Job& job, const std::vector<PlacedPart>& parts,
                     const LayerStack& stack, const ChannelSchema& schema, PlanReport* report,
                     const LayerSink* sink = nullptr);

/// Sections: the parts a job evaluates from exact cross-sections (regions without a blend on
/// closed parts) and the planes the grader samples them at (each layer's mid-height), not yet
/// cut (empty layer lists). Needs no paths, so the fields can be built while planning.
fields::PlanarSections section_planes(const io::Job& job, const std::vector<PlacedPart>& parts,
                                      const std::string& build_name, const LayerStack& stack);

/// Cuts every part named in `sections` at the build's layers (fills its layer list).
void cut_sections(const io::Job& job, const std::vector<PlacedPart>& parts,
                  const LayerStack& stack, fields::PlanarSections& sections);

/// Fields: the job's field set over the placed parts, with the sections of `planes` cut
/// (cut_sections) when the set is built. With `cache`, shared through it (grids too); a set
/// found there is not cut again.
std::shared_ptr<const fields::FieldSet> build_fields(const io::Job& job,
                                                     const std::vector<PlacedPart>& parts,
                                                     const std::string& build_name,
                                                     const LayerStack& stack,
                                                     const fields::PlanarSections& planes,
                                                     JobCache* cache,
                                                     const ProgressFn& progress = {});

/// The job channels that have fields (indices into job.channels), in job order.
std::vector<std::size_t> graded_job_channels(const io::Job& job);

/// Grade: splits and values the planned toolpaths from the field set.
Toolpaths grade_build(const io::Job& job, const Toolpaths& planned,
                      const fields::FieldSet& field_set, GradeReport* report,
                      const ProgressFn& progress = {});

/// Deposition length where any graded channel is off its nominal value (the union over
/// channels, so two channels graded along the same stretch count it once), mm.
double modulated_length_mm(const io::Job& job, const Toolpaths& graded);

}  // namespace vgrade::pipeline
