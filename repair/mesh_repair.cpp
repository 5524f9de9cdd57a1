// repair/mesh_repair.hpp: the repair and the self-intersection search are the CGAL module's
// (repair/repair_module.hpp), loaded on first use; what a repair did is described here.
#include "repair/mesh_repair.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "core/format.hpp"
#include "core/module_loader.hpp"
#include "repair/repair_module.hpp"

#ifndef VGRADE_VERSION
#error "VGRADE_VERSION must be defined (repair/CMakeLists.txt)"
#endif

namespace vgrade::repair {

namespace {

#ifdef VGRADE_CGAL_LINKED

const RepairModule* load_module() { return vgrade_cgal_module(); }

#else

const RepairModule* load_module() {
  return static_cast<const RepairModule*>(load_vgrade_module(
      VGRADE_MODULE_SPEC(VGRADE_CGAL, "CGAL module", "vgrade_cgal_module",
                         "mesh repair and the self-intersection search need",
                         &repair_module_loaded)));
}

#endif

LazyModule<RepairModule> g_module{load_module};

}  // namespace

bool repair_module_loaded() { return g_module.loaded(); }

TriangleMesh repair_mesh(const TriangleMesh& mesh, const RepairOptions& options,
                         RepairReport* report) {
  return g_module.get().repair(mesh, options, report);
}

SelfIntersections find_self_intersections(const TriangleMesh& mesh) {
  return g_module.get().self_intersections(mesh);
}

std::size_t RepairReport::hole_faces_added() const {
  std::size_t n = 0;
  for (const FilledHole& h : holes_filled) n += h.faces_added;
  return n;
}

std::vector<std::string> describe_repair(const RepairReport& r) {
  std::vector<std::string> out;
  const auto n = [](std::size_t v) { return std::to_string(v); };
  if (r.collapsed_faces_removed > 0)
    out.push_back(n(r.collapsed_faces_removed) + " collapsed faces (a repeated corner) removed");
  if (r.duplicate_faces_removed > 0)
    out.push_back(n(r.duplicate_faces_removed) +
                  " duplicate faces removed (a duplicated shell or faces written twice)");
  if (r.faces_reversed > 0)
    out.push_back(n(r.faces_reversed) +
                  " faces reversed to agree with their neighbours and face outward");
  if (r.vertices_split > 0) out.push_back(n(r.vertices_split) + " non-manifold vertices split");
  if (r.border_edges_stitched > 0)
    out.push_back(n(r.border_edges_stitched) + " pairs of coincident border edges stitched");
  if (r.degenerate_faces_found > 0)
    out.push_back(n(r.degenerate_faces_found) + " zero-area faces found, " +
                  n(r.degenerate_faces_removed) + " removed (edges collapsed or flipped)");
  if (!r.holes_filled.empty()) {
    double widest = 0.0;
    std::size_t edges = 0;
    for (const FilledHole& h : r.holes_filled) {
      widest = std::max(widest, h.width_mm);
      edges += h.boundary_edges;
    }
    out.push_back(n(r.holes_filled.size()) + " holes filled (" + n(edges) + " border edges) with " +
                  n(r.hole_faces_added()) + " faces, widest " + format_fixed(widest, 3) + " mm");
  }
  if (r.holes_left_open > 0)
    out.push_back(n(r.holes_left_open) + " holes left open (" + n(r.boundary_edges_left) +
                  " border edges remain)");
  if (r.isolated_vertices_removed > 0)
    out.push_back(n(r.isolated_vertices_removed) + " unused vertices removed");
  const bool autorefine_failed =
      std::any_of(r.steps_failed.begin(), r.steps_failed.end(),
                  [](const std::string& s) { return s.rfind("autorefinement", 0) == 0; });
  if (r.autorefine_asked && !autorefine_failed)
    out.push_back(std::string("self-intersections autorefined: ") +
                  (r.autorefine_complete ? "complete" : "not complete, CGAL left some"));
  for (const std::string& step : r.steps_failed) out.push_back("not done: " + step);
  if (r.self_intersections_in > 0 || r.self_intersections_out > 0)
    out.push_back("self-intersecting face pairs: " + n(r.self_intersections_in) + " before, " +
                  n(r.self_intersections_out) + " after");
  return out;
}

}  // namespace vgrade::repair
