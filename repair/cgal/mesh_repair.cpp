// The CGAL module (repair/repair_module.hpp): repair_mesh over CGAL's Polygon Mesh Processing
// (5.5). Each step is counted where it
// happens; the faces' winding is compared with the input's at the end through a face property
// that remembers which input face each face came from.
#include "repair/mesh_repair.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <exception>
#include <iterator>
#include <numeric>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/format.hpp"
#include "repair/cgal/cgal_setup.hpp"

namespace vgrade::repair::cgal {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using FaceIndex = Mesh::Face_index;
using HalfedgeIndex = Mesh::Halfedge_index;
using VertexIndex = Mesh::Vertex_index;

constexpr const char* kOrigin = "f:vgrade_origin";  // face property: its input face, or -1

Vec3 to_vec(const Point& p) { return {p.x(), p.y(), p.z()}; }

Vec3 face_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return cross(b - a, c - a); }

// The input as a polygon soup without collapsed and duplicate faces; `origin` is each kept
// polygon's input face.
struct CleanSoup {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  std::vector<std::size_t> origin;
};

CleanSoup clean_soup(const TriangleMesh& mesh, RepairReport& r) {
  CleanSoup s;
  s.points.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) s.points.emplace_back(v.x, v.y, v.z);
  // Faces keyed by their sorted corners; the first of equal keys (lowest index) is kept.
  std::vector<std::pair<std::array<std::uint32_t, 3>, std::uint32_t>> keyed;
  keyed.reserve(mesh.faces.size());
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    std::array<std::uint32_t, 3> key = mesh.faces[f];
    if (key[0] == key[1] || key[1] == key[2] || key[0] == key[2]) {
      ++r.collapsed_faces_removed;
      continue;
    }
    std::sort(key.begin(), key.end());
    keyed.emplace_back(key, f);
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<char> keep(mesh.faces.size(), 0);
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    if (i > 0 && keyed[i].first == keyed[i - 1].first) {
      ++r.duplicate_faces_removed;
      continue;
    }
    keep[keyed[i].second] = 1;
  }
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep[f]) continue;
    const auto& face = mesh.faces[f];
    s.polygons.push_back({face[0], face[1], face[2]});
    s.origin.push_back(f);
  }
  return s;
}

// Fills the holes of up to `max_edges` edges, in the order CGAL lists the borders.
void fill_holes(Mesh& mesh, std::size_t max_edges, RepairReport& r) {
  std::vector<HalfedgeIndex> borders;
  PMP::extract_boundary_cycles(mesh, std::back_inserter(borders));
  for (const HalfedgeIndex h : borders) {
    std::size_t edges = 0;
    BBox3 box;
    for (const HalfedgeIndex e : CGAL::halfedges_around_face(h, mesh)) {
      ++edges;
      box.extend(to_vec(mesh.point(mesh.target(e))));
    }
    if (edges > max_edges) {
      ++r.holes_left_open;
      continue;
    }
    std::vector<FaceIndex> patch;
    std::vector<VertexIndex> added;
    PMP::triangulate_and_refine_hole(mesh, h, std::back_inserter(patch), std::back_inserter(added));
    if (patch.empty()) {
      ++r.holes_left_open;
      continue;
    }
    r.holes_filled.push_back({edges, patch.size(), length(box.size())});
  }
}

// Every closed shell outward (nested shells alternate, so a cavity faces inward); an open
// mesh's components each by their extreme vertex.
void orient_outward(Mesh& mesh) {
  if (CGAL::is_closed(mesh))
    PMP::orient_to_bound_a_volume(mesh);
  else
    PMP::orient(mesh);
}

// Runs `step` on `mesh`; when CGAL throws (a failed assertion or precondition: the mesh is
// beyond what the step handles) the mesh is put back as it was, the failure is listed in the
// report and false returned.
template <typename Step>
bool undoable_step(Mesh& mesh, const char* name, RepairReport& r, Step&& step) {
  Mesh kept = mesh;
  try {
    step();
    return true;
  } catch (const CGAL::Failure_exception& e) {
    mesh = std::move(kept);
    r.steps_failed.push_back(std::string(name) + ": CGAL gave up (" + e.expression() + ")");
    return false;
  }
}

std::size_t border_edge_count(const Mesh& mesh) {
  std::size_t n = 0;
  for (const HalfedgeIndex h : mesh.halfedges())
    if (mesh.is_border(h)) ++n;
  return n;
}

}  // namespace

namespace {

// The same triangle, its corners possibly starting elsewhere.
bool same_face(const std::array<std::uint32_t, 3>& a, const std::array<std::uint32_t, 3>& b) {
  for (int k = 0; k < 3; ++k)
    if (a[0] == b[k] && a[1] == b[(k + 1) % 3] && a[2] == b[(k + 2) % 3]) return true;
  return false;
}

bool same_mesh(const TriangleMesh& a, const TriangleMesh& b) {
  if (a.vertices != b.vertices || a.faces.size() != b.faces.size()) return false;
  for (std::size_t f = 0; f < a.faces.size(); ++f)
    if (!same_face(a.faces[f], b.faces[f])) return false;
  return true;
}

}  // namespace

TriangleMesh repair_mesh(const TriangleMesh& input, const RepairOptions& options,
                         RepairReport* report) {
  detail::quiet_cgal();
  check_faces(input, "mesh repair", "faces");
  RepairReport r;
  r.faces_in = input.faces.size();
  r.vertices_in = input.vertices.size();
  r.volume_in_mm3 = signed_volume_mm3(input);
  r.self_intersections_in = cgal::find_self_intersections(input).pairs;
  r.autorefine_asked = options.autorefine;

  CleanSoup soup = clean_soup(input, r);
  if (soup.polygons.empty())
    throw InputError("", "",
                     "nothing to repair: all " + std::to_string(input.faces.size()) +
                         " faces are collapsed (a repeated corner) or duplicates");

  TriangleMesh out;
  try {
    const std::size_t points_before = soup.points.size();
    PMP::orient_polygon_soup(soup.points, soup.polygons);
    r.vertices_split = soup.points.size() - points_before;
    if (!PMP::is_polygon_soup_a_polygon_mesh(soup.polygons))
      throw InternalError("mesh repair: the oriented soup is not a polygon mesh");

    Mesh mesh;
    PMP::polygon_soup_to_polygon_mesh(soup.points, soup.polygons, mesh);
    if (mesh.number_of_faces() != soup.polygons.size())
      throw InternalError("mesh repair: " + std::to_string(soup.polygons.size()) +
                          " polygons gave " + std::to_string(mesh.number_of_faces()) + " faces");
    // Faces are created in polygon order: face i is polygon i, from input face origin[i]. The
    // map is looked up again at the end: an undone step replaces the mesh and its properties.
    {
      auto origin = mesh.add_property_map<FaceIndex, std::int64_t>(kOrigin, -1).first;
      std::size_t i = 0;
      for (const FaceIndex f : mesh.faces())
        origin[f] = static_cast<std::int64_t>(soup.origin[i++]);
    }

    // Vertices no face uses (a punched hole's centre) go first: CGAL's orientation takes
    // the extreme vertex's faces and would find none.
    r.isolated_vertices_removed = PMP::remove_isolated_vertices(mesh);
    r.border_edges_stitched = PMP::stitch_borders(mesh);

    for (const FaceIndex f : mesh.faces())
      if (PMP::is_degenerate_triangle_face(f, mesh)) ++r.degenerate_faces_found;
    if (r.degenerate_faces_found > 0) {
      undoable_step(mesh, "zero-area face removal", r, [&] { PMP::remove_degenerate_faces(mesh); });
      std::size_t left = 0;
      for (const FaceIndex f : mesh.faces())
        if (PMP::is_degenerate_triangle_face(f, mesh)) ++left;
      r.degenerate_faces_removed =
          r.degenerate_faces_found - std::min(left, r.degenerate_faces_found);
    }

    if (options.max_hole_edges > 0) {
      const RepairReport before = r;
      if (!undoable_step(mesh, "hole filling", r,
                         [&] { fill_holes(mesh, options.max_hole_edges, r); })) {
        r.holes_filled = before.holes_filled;
        r.holes_left_open = before.holes_left_open;
      }
    }
    undoable_step(mesh, "outward orientation", r, [&] { orient_outward(mesh); });

    if (options.autorefine)
      undoable_step(mesh, "autorefinement", r, [&] {
        r.autorefine_complete = PMP::experimental::autorefine_and_remove_self_intersections(mesh);
        orient_outward(mesh);
      });

    r.isolated_vertices_removed += PMP::remove_isolated_vertices(mesh);
    r.boundary_edges_left = border_edge_count(mesh);
    mesh.collect_garbage();

    const auto [origin, found] = mesh.property_map<FaceIndex, std::int64_t>(kOrigin);
    if (!found) throw InternalError("mesh repair: lost the faces' origins");
    // The mesh as vertices and faces in CGAL's index order (deterministic for the same input).
    out.vertices.reserve(mesh.number_of_vertices());
    for (const VertexIndex v : mesh.vertices()) out.vertices.push_back(to_vec(mesh.point(v)));
    out.faces.reserve(mesh.number_of_faces());
    for (const FaceIndex f : mesh.faces()) {
      std::array<std::uint32_t, 3> face{};
      int k = 0;
      for (const VertexIndex v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
        if (k == 3) throw InternalError("mesh repair: a face with more than three corners");
        face[k++] = static_cast<std::uint32_t>(v.idx());
      }
      if (k != 3) throw InternalError("mesh repair: a face with fewer than three corners");
      out.faces.push_back(face);
      // A face from the input is reversed when its normal now points the other way.
      const std::int64_t from = origin[f];
      if (from < 0) continue;
      const auto& in_face = input.faces[static_cast<std::size_t>(from)];
      const Vec3 n_in = face_normal(input.vertices[in_face[0]], input.vertices[in_face[1]],
                                    input.vertices[in_face[2]]);
      const Vec3 n_out =
          face_normal(out.vertices[face[0]], out.vertices[face[1]], out.vertices[face[2]]);
      if (dot(n_in, n_out) < 0.0) ++r.faces_reversed;
    }
  } catch (const CGAL::Failure_exception& e) {
    throw InputError("", "", std::string("mesh repair failed inside CGAL: ") + e.what());
  }

  r.changed = !same_mesh(input, out);
  r.faces_out = out.faces.size();
  r.vertices_out = out.vertices.size();
  r.volume_out_mm3 = signed_volume_mm3(out);
  r.self_intersections_out = cgal::find_self_intersections(out).pairs;
  if (report) *report = std::move(r);
  return out;
}

}  // namespace vgrade::repair::cgal
