#include <algorithm>
#include <cctype>
#include <optional>
#include <variant>

#include "core/error.hpp"
#include "core/format.hpp"
#include "engine/clipping.hpp"
#include "pipeline/stages.hpp"

namespace vgrade::pipeline {

namespace {

using io::Job;
using io::PartRole;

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

}  // namespace

ClippingReport clip_build(const Job& job, const std::vector<PlacedPart>& parts,
                          const std::string& build_name, LayerStack& stack,
                          std::vector<std::string>* warnings) {
  const SliceOptions slice = slice_options(job);
  std::vector<ClippingPart> clipping;
  for (const PlacedPart& p : parts)
    if (p.role == PartRole::Clipping)
      clipping.push_back(slice_clipping_part(p.name, p.mesh, stack, slice));
  ClippingReport report = clip_layers(stack, clipping);
  if (warnings) {
    for (std::string& w : clipping_warnings(report, build_name)) warnings->push_back(std::move(w));
    if (auto w = clipped_distance_warning(job, build_name, report))
      warnings->push_back(std::move(*w));
  }
  if (stack.layers.empty())
    throw InputError(job.source.string(), "parts",
                     "the clipping parts remove all of build part '" + build_name + "'");
  return report;
}

void check_clipping_parts(const std::vector<PlacedPart>& parts, const PlacedPart& build,
                          std::vector<std::string>* warnings) {
  // A clipping part that misses the build part removes nothing (a run says so from its slices).
  const BBox3 b = build.mesh.bbox();
  for (const PlacedPart& p : parts) {
    if (!warnings || p.role != PartRole::Clipping) continue;
    const BBox3 c = p.mesh.bbox();
    if (!c.overlaps(b))
      warnings->push_back("clipping part '" + p.name + "' removes nothing from build part '" +
                          build.name + "': their bounding boxes do not overlap (" +
                          box_text(c) + " and " + box_text(b) + "); check its transform");
  }
}

}  // namespace vgrade::pipeline
