#include "pipeline/placement_report.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "io/job_file.hpp"
#include "pipeline/stages.hpp"

namespace vgrade::pipeline {

namespace {

using ordered_json = nlohmann::ordered_json;

double r6(double v) {
  const double r = std::nearbyint(v * 1e6) / 1e6;
  return r == 0.0 ? 0.0 : r;
}

ordered_json vec_json(Vec3 v) { return ordered_json::array({r6(v.x), r6(v.y), r6(v.z)}); }

ordered_json transform_json(const Affine3& a) {
  ordered_json rows = ordered_json::array();
  const double t[3] = {a.translation.x, a.translation.y, a.translation.z};
  for (int i = 0; i < 3; ++i)
    rows.push_back({r6(a.linear[3 * i]), r6(a.linear[3 * i + 1]), r6(a.linear[3 * i + 2]),
                    r6(t[i])});
  return rows;
}

}  // namespace

std::vector<PartPlacementReport> placement_reports(const io::Job& job,
                                                   const std::vector<PlacedPart>& parts) {
  std::vector<PartPlacementReport> reports;
  for (std::size_t i = 0; i < parts.size() && i < job.parts.size(); ++i) {
    if (!parts[i].placement || !job.parts[i].place) continue;
    PartPlacementReport r;
    r.part = parts[i].name;
    r.onto = job.parts[i].place->onto;
    r.face_requested = job.parts[i].place->face;
    r.embed_depth_mm = job.parts[i].place->embed_depth_mm;
    r.surface = *parts[i].placement;
    r.transform = parts[i].transform;
    reports.push_back(std::move(r));
  }
  return reports;
}

ordered_json placements_json(const std::vector<PartPlacementReport>& placements) {
  ordered_json list = ordered_json::array();
  for (const PartPlacementReport& p : placements) {
    const SurfacePlacementResult& s = p.surface;
    ordered_json j;
    j["part"] = p.part;
    j["onto"] = p.onto;
    j["face_requested"] = p.face_requested ? vec_json(*p.face_requested) : ordered_json("largest");
    j["face"] = vec_json(s.face.normal);
    j["face_area_mm2"] = r6(s.face.area_mm2);
    j["face_up"] = vec_json(s.child_up);
    j["contact_point"] = vec_json(s.contact_point);
    j["surface_normal"] = vec_json(s.surface_normal);
    j["up"] = vec_json(s.up);
    j["embed_depth_mm"] = r6(p.embed_depth_mm);
    j["mirrored"] = s.mirrored;
    j["transform"] = transform_json(p.transform);
    list.push_back(std::move(j));
  }
  return list;
}

}  // namespace vgrade::pipeline
