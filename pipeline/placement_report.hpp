#pragma once
/// \file placement_report.hpp
/// report.json's "placements": for every part placed onto another part's surface, what the
/// placement helper chose (contact face, up, contact point, handedness) and the transform it
/// gave the part, taken from the placement that was run.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/transform.hpp"
#include "engine/placement.hpp"

namespace vgrade::io {
struct Job;
}

namespace vgrade::pipeline {

struct PlacedPart;

/// One placed part's placement.
struct PartPlacementReport {
  std::string part;
  std::string onto;
  std::optional<Vec3> face_requested;  ///< unit, the part's frame; unset = "largest"
  double embed_depth_mm = 0.0;
  SurfacePlacementResult surface;  ///< what place_on_surface chose (the part's frame → job)
  Affine3 transform;               ///< the part's file coordinates → job frame, as used
};

/// The placements of `parts` (index-aligned with job.parts), in part order; parts without a
/// surface placement are left out.
std::vector<PartPlacementReport> placement_reports(const io::Job& job,
                                                   const std::vector<PlacedPart>& parts);

/// The "placements" array of report.json (numbers rounded to 6 decimals; the transform as 3 rows
/// of [r0, r1, r2, t], file coordinates → job frame).
nlohmann::ordered_json placements_json(const std::vector<PartPlacementReport>& placements);

}  // namespace vgrade::pipeline
