// Self-intersecting face pairs of a face soup. CGAL 5.5 tests only polygon meshes
// (PMP::self_intersections needs a halfedge structure, which a non-manifold or inconsistently
// wound mesh does not have), so the pairs come from box_self_intersection_d and the same
// case analysis as PMP's do_faces_intersect, with adjacency taken from shared vertex indices.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/assertions_behaviour.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

#include "repair/cgal/cgal_setup.hpp"
#include "repair/mesh_repair.hpp"

namespace vgrade::repair::cgal {

namespace detail {

void quiet_cgal() {
  static std::once_flag once;
  std::call_once(once, [] {
    CGAL::set_error_behaviour(CGAL::THROW_EXCEPTION);
    CGAL::set_error_handler([](const char*, const char*, const char*, int, const char*) {});
    CGAL::set_warning_behaviour(CGAL::CONTINUE);
    CGAL::set_warning_handler([](const char*, const char*, const char*, int, const char*) {});
  });
}

}  // namespace detail

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

struct Soup {
  std::vector<Point> points;
  const std::vector<std::array<std::uint32_t, 3>>* faces = nullptr;

  Point at(std::uint32_t f, int k) const { return points[(*faces)[f][k]]; }
};

// True when faces f and g intersect other than along the edge or at the vertex they share.
bool faces_intersect(const Soup& soup, std::uint32_t f, std::uint32_t g) {
  const auto& a = (*soup.faces)[f];
  const auto& b = (*soup.faces)[g];
  int shared = 0, ia = -1, ib = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        ++shared;
        ia = i;
        ib = j;
      }
  if (shared == 3) return true;  // the same face twice
  if (shared == 2) {
    // A shared edge: they overlap only if coplanar with their third corners on the same side.
    int pa = 0, pb = 0;
    while (std::find(b.begin(), b.end(), a[pa]) != b.end()) ++pa;
    while (std::find(a.begin(), a.end(), b[pb]) != a.end()) ++pb;
    const Point p = soup.at(f, pa), q = soup.at(g, pb);
    const Point e0 = soup.at(f, (pa + 1) % 3), e1 = soup.at(f, (pa + 2) % 3);
    return CGAL::coplanar(e0, e1, p, q) &&
           CGAL::coplanar_orientation(e0, e1, p, q) == CGAL::POSITIVE;
  }
  const Kernel::Triangle_3 ta(soup.at(f, 0), soup.at(f, 1), soup.at(f, 2));
  const Kernel::Triangle_3 tb(soup.at(g, 0), soup.at(g, 1), soup.at(g, 2));
  if (shared == 1) {
    // A shared vertex: they intersect if either's opposite edge meets the other face.
    const Kernel::Segment_3 sa(soup.at(f, (ia + 1) % 3), soup.at(f, (ia + 2) % 3));
    const Kernel::Segment_3 sb(soup.at(g, (ib + 1) % 3), soup.at(g, (ib + 2) % 3));
    return CGAL::do_intersect(ta, sb) || CGAL::do_intersect(tb, sa);
  }
  return CGAL::do_intersect(ta, tb);
}

}  // namespace

SelfIntersections find_self_intersections(const TriangleMesh& mesh) {
  detail::quiet_cgal();
  check_faces(mesh, "self-intersection search", "faces");
  SelfIntersections out;
  Soup soup;
  soup.faces = &mesh.faces;
  soup.points.reserve(mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) soup.points.emplace_back(v.x, v.y, v.z);

  std::vector<Box> boxes;
  boxes.reserve(mesh.faces.size());
  for (std::uint32_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    const Point &p = soup.points[face[0]], &q = soup.points[face[1]], &r = soup.points[face[2]];
    // Degenerate triangles are outside the predicates' preconditions (and have no inside).
    if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2] ||
        CGAL::collinear(p, q, r)) {
      ++out.degenerate_faces_skipped;
      continue;
    }
    boxes.emplace_back(p.bbox() + q.bbox() + r.bbox(), f);
  }

  // The box algorithm reports each overlapping pair once, in an order that depends on box ids
  // (a process-wide counter): the pairs are sorted before anything is reported.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> hits;
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& x, const Box& y) {
    if (faces_intersect(soup, x.info(), y.info()))
      hits.emplace_back(std::min(x.info(), y.info()), std::max(x.info(), y.info()));
  });
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  out.pairs = hits.size();
  std::vector<std::uint32_t> faces;
  faces.reserve(2 * hits.size());
  for (const auto& [f, g] : hits) {
    faces.push_back(f);
    faces.push_back(g);
  }
  std::sort(faces.begin(), faces.end());
  out.faces = static_cast<std::size_t>(std::unique(faces.begin(), faces.end()) - faces.begin());
  return out;
}

}  // namespace vgrade::repair::cgal
