// Handedness of placed children: seen from outside the parent, a placed child must look exactly
// as it does in its own frame from its readable side (engine/placement.hpp defines this), never
// mirrored unless asked. Checked against the child's own projected outline on a flat wall, on
// Benchy's curved hull and on a face tilted two ways, with a letter F made here and the PLA
// recycling logo.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "core/transform.hpp"
#include "engine/part_placement.hpp"
#include "engine/placement.hpp"
#include "io/mesh_reader.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

/// The view of a reader of the child in its own frame: looking along `look` (the contact face's
/// normal, into the parent), `up` up, right = look × up.
struct View {
  Vec3 right, up;
  Vec2 of(Vec3 p) const { return {dot(p, right), dot(p, up)}; }
};

View own_view(Vec3 look, Vec3 up) { return {cross(look, up), up}; }

/// A viewer outside the parent looking along −normal, with `up` (in the surface plane) up.
View outside_view(Vec3 surface_normal, Vec3 up) {
  const Vec3 u = normalized(up - surface_normal * dot(up, surface_normal));
  return {cross(u, surface_normal), u};
}

Vec2 mean_view(const std::vector<Vec3>& points, const View& v) {
  Vec2 s{};
  for (const Vec3& p : points) s = s + v.of(p);
  return s * (1.0 / static_cast<double>(points.size()));
}

/// Signed area, in view `v`, of the child's triangles that face `facing` in the child's frame
/// (their own winding, vertices taken from `points`): the outline as the reader sees it.
double signed_area(const TriangleMesh& child, Vec3 facing, const std::vector<Vec3>& points,
                   const View& v) {
  double twice = 0.0;
  for (const auto& f : child.faces) {
    const Vec3 a = child.vertices[f[0]], b = child.vertices[f[1]], c = child.vertices[f[2]];
    const Vec3 n = cross(b - a, c - a);
    if (length(n) <= 0 || dot(normalized(n), facing) < 0.999) continue;
    twice += cross(v.of(points[f[1]]) - v.of(points[f[0]]), v.of(points[f[2]]) - v.of(points[f[0]]));
  }
  return 0.5 * twice;
}

struct Expectation {
  Vec3 look;       ///< contact face normal in the child's frame
  Vec3 child_up;   ///< the child's up in that face
  Vec3 normal;     ///< surface normal at the contact, job frame (known independently)
  Vec3 up;         ///< the job direction the child's up must point along (projected)
  bool mirrored = false;
};

/// Every vertex of the placed child sits, in the outside view, where the child's own view puts
/// it (relative to the vertex mean), or at the mirror image; the readable side's outline keeps
/// (or flips) the sign of its area; the contact face lies flat against the surface.
void check_handedness(const TriangleMesh& child, const Affine3& xf, const Expectation& e) {
  const View own = own_view(e.look, e.child_up);
  const View out = outside_view(e.normal, e.up);
  std::vector<Vec3> placed;
  for (const Vec3& p : child.vertices) placed.push_back(xf.apply(p));
  const Vec2 own_mean = mean_view(child.vertices, own), out_mean = mean_view(placed, out);
  const double size = length(child.bbox().size());
  double worst = 0.0;
  for (std::size_t i = 0; i < placed.size(); ++i) {
    Vec2 want = own.of(child.vertices[i]) - own_mean;
    if (e.mirrored) want.x = -want.x;
    worst = std::max(worst, length(out.of(placed[i]) - out_mean - want));
  }
  CHECK(worst < 1e-9 * size + 1e-9);
  const double own_area = signed_area(child, e.look * -1.0, child.vertices, own);
  const double out_area = signed_area(child, e.look * -1.0, placed, out);
  CHECK(own_area > 0.0);  // the readable side is counter-clockwise for its reader
  CHECK(out_area == Approx(e.mirrored ? -own_area : own_area).epsilon(1e-9));
  // The contact face now faces into the parent.
  CHECK(dot(normalized(xf.apply_linear(e.look)), e.normal) == Approx(-1.0).margin(1e-9));
  CHECK((xf.determinant() < 0) == e.mirrored);
}

/// Where the outside viewer sees the F's stem (left of its bars, or right when mirrored or read
/// from behind) and that its top bar is above its middle bar (stem: child x < 1; bars: x > 4).
void check_f_reads(const TriangleMesh& f, const Affine3& xf, const View& out, bool stem_on_right) {
  double stem_x = 0, bars_x = 0, top_y = 0, middle_y = 0;
  int stem = 0, bars = 0, tops = 0, middles = 0;
  for (const Vec3& v : f.vertices) {
    const Vec2 p = out.of(xf.apply(v));
    if (v.x < 1) stem_x += p.x, ++stem;
    if (v.x > 4) bars_x += p.x, ++bars;
    if (v.x > 4 && v.y > 7) top_y += p.y, ++tops;
    if (v.x > 4 && v.y < 7) middle_y += p.y, ++middles;
  }
  REQUIRE((stem > 0 && bars > 0 && tops > 0 && middles > 0));
  if (stem_on_right)
    CHECK(stem_x / stem > bars_x / bars);
  else
    CHECK(stem_x / stem < bars_x / bars);
  CHECK(top_y / tops > middle_y / middles);
}

/// A box tilted about X by 30° (its front face leans back) and then turned 25° about Z.
TriangleMesh tilted_block() {
  const Affine3 tilt = Affine3::rotate({0, 0, 1}, 25 * M_PI / 180) *
                       Affine3::rotate({1, 0, 0}, -30 * M_PI / 180);
  return transformed(test::make_box({-40, 0, -30}, {40, 20, 30}), tilt);
}
Vec3 tilted_front_normal() {
  const Affine3 tilt = Affine3::rotate({0, 0, 1}, 25 * M_PI / 180) *
                       Affine3::rotate({1, 0, 0}, -30 * M_PI / 180);
  return tilt.apply_linear({0, -1, 0});
}

struct Surface {
  const char* name;
  TriangleMesh mesh;
  Vec3 origin, direction;
};

std::vector<Surface> surfaces() {
  std::vector<Surface> s;
  s.push_back({"emboss-wall's wall",
               io::read_mesh(test::source_path("examples/emboss-wall/wall_175x12x150.stl")),
               {87.5, -100, 75}, {0, 1, 0}});
  s.push_back({"Benchy's hull",
               io::read_mesh(test::source_path("examples/emboss-benchy/benchy_80k.stl")),
               {22, -50, 8}, {0, 1, 0}});
  const Vec3 n = tilted_front_normal();
  s.push_back({"a face tilted 30 and turned 25 degrees", tilted_block(), n * 60.0, n * -1.0});
  return s;
}

}  // namespace

TEST_CASE("the letter F is a closed, outward mesh whose largest face is its bottom",
          "[engine][placement]") {
  const TriangleMesh f = test::make_letter_f();
  CHECK(test::mesh_volume(f) == Approx((2 * 10 + 5 * 2 + 3 * 2) * 1.0));
  const FlatFace face = largest_flat_face(f);
  CHECK(face.area_mm2 == Approx(36.0));
  CHECK(face.normal.z == Approx(-1.0));  // the tie goes to the bottom: the top stays readable
}

TEST_CASE("a placed F reads the right way round from outside on the wall, the hull and a "
          "tilted face",
          "[engine][placement][handedness]") {
  const TriangleMesh f = test::make_letter_f();
  for (const Surface& s : surfaces()) {
    for (const bool mirror : {false, true}) {
      INFO(s.name << (mirror ? ", mirrored" : ""));
      const auto hit = raycast(s.mesh, s.origin, s.direction);
      REQUIRE(hit);
      SurfacePlacementOptions options;
      options.mirror = mirror;
      options.embed_depth_mm = 0.3;
      const SurfacePlacementResult r = place_on_surface(f, *hit, options);
      REQUIRE(r.fault == SurfacePlacementFault::None);
      // The tilted face's normal is known; the wall's and the hull's come from the hit.
      if (std::string(s.name).find("tilted") != std::string::npos)
        CHECK(length(hit->normal - tilted_front_normal()) < 1e-9);
      const Vec3 normal = hit->normal;
      CHECK(r.face.normal.z == Approx(-1.0));
      CHECK(r.mirrored == mirror);
      check_handedness(f, r.transform, {{0, 0, -1}, {0, 1, 0}, normal, {0, 0, 1}, mirror});
      check_f_reads(f, r.transform, outside_view(normal, {0, 0, 1}), mirror);
      // The bottom (contact face) is sunk 0.3 mm, the top stands 0.7 mm out of the surface.
      double lo = INFINITY, hi = -INFINITY;
      for (const Vec3& v : f.vertices) {
        const double d = dot(r.transform.apply(v) - hit->point, normal);
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      CHECK(lo == Approx(-0.3).margin(1e-9));
      CHECK(hi == Approx(0.7).margin(1e-9));
      CHECK(length(r.contact_point - hit->point) == 0.0);
    }
  }
}

TEST_CASE("up turns the child's up towards a job direction; an up along the normal is refused",
          "[engine][placement][handedness]") {
  const TriangleMesh f = test::make_letter_f();
  const TriangleMesh block = tilted_block();
  const Vec3 n = tilted_front_normal();
  const auto hit = raycast(block, n * 60.0, n * -1.0);
  REQUIRE(hit);
  for (const Vec3 up : {Vec3{1, 0, 0}, Vec3{0, 0, -1}, Vec3{1, 2, 3}}) {
    INFO("up " << up.x << " " << up.y << " " << up.z);
    SurfacePlacementOptions options;
    options.up = up;
    const SurfacePlacementResult r = place_on_surface(f, *hit, options);
    REQUIRE(r.fault == SurfacePlacementFault::None);
    check_handedness(f, r.transform, {{0, 0, -1}, {0, 1, 0}, n, up, false});
    check_f_reads(f, r.transform, outside_view(n, up), false);
    // The F's own up (+Y) lands on the requested direction projected onto the face.
    const Vec3 want = normalized(up - n * dot(up, n));
    CHECK(length(normalized(r.transform.apply_linear({0, 1, 0})) - want) < 1e-9);
  }
  SurfacePlacementOptions along;
  along.up = n * -2.0;
  CHECK(place_on_surface(f, *hit, along).fault == SurfacePlacementFault::UpAlongNormal);
}

TEST_CASE("face picks the contact face by direction in the child's frame",
          "[engine][placement][handedness]") {
  const TriangleMesh f = test::make_letter_f();
  const TriangleMesh wall = test::make_box({0, 0, 0}, {175, 12, 150});
  const auto hit = raycast(wall, {80, -50, 70}, {0, 1, 0});
  REQUIRE(hit);
  SECTION("+z: the F's top goes against the wall; it is read from below, its -X to the right") {
    SurfacePlacementOptions options;
    options.face = Vec3{0, 0, 1};
    const SurfacePlacementResult r = place_on_surface(f, *hit, options);
    REQUIRE(r.fault == SurfacePlacementFault::None);
    CHECK(r.face.normal.z == Approx(1.0));
    check_handedness(f, r.transform, {{0, 0, 1}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, false});
    // Read from below, the F's stem is on the right.
    check_f_reads(f, r.transform, outside_view({0, -1, 0}, {0, 0, 1}), true);
  }
  SECTION("+x: the largest face pointing +x (the stem's right side, 6 mm2); up is the F's +Z") {
    SurfacePlacementOptions options;
    options.face = Vec3{1, 0, 0};
    const SurfacePlacementResult r = place_on_surface(f, *hit, options);
    REQUIRE(r.fault == SurfacePlacementFault::None);
    CHECK(r.face.normal.x == Approx(1.0));
    CHECK(r.face.area_mm2 == Approx(6.0));
    CHECK(r.face.centroid.x == Approx(2.0));
    CHECK(length(r.child_up - Vec3{0, 0, 1}) < 1e-12);
    check_handedness(f, r.transform, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, 1}, false});
  }
  SECTION("a direction no flat face points along is refused") {
    SurfacePlacementOptions options;
    options.face = Vec3{1, 1, 0};
    CHECK(place_on_surface(f, *hit, options).fault == SurfacePlacementFault::NoFaceTowards);
  }
}

TEST_CASE("the PLA recycling logo, made to be read from below, reads right with face +z",
          "[engine][placement][handedness]") {
  // PrusaSlicer's shape is modelled mirrored for a bottom face: it reads right seen from -Z.
  const TriangleMesh logo = io::read_mesh(test::model_path("logo_PLA_recycling_symbol.stl"));
  for (const Surface& s : surfaces()) {
    INFO(s.name);
    const auto hit = raycast(s.mesh, s.origin, s.direction);
    REQUIRE(hit);
    // By default its bottom (-Z) goes against the surface and its +Z side (mirror writing) shows.
    const SurfacePlacementResult plain = place_on_surface(logo, *hit);
    REQUIRE(plain.fault == SurfacePlacementFault::None);
    CHECK(plain.face.normal.z == Approx(-1.0));
    check_handedness(logo, plain.transform, {{0, 0, -1}, {0, 1, 0}, hit->normal, {0, 0, 1}, false});
    // face +z shows its -Z side: read from below, with the logo's -X to the viewer's right.
    SurfacePlacementOptions options;
    options.face = Vec3{0, 0, 1};
    const SurfacePlacementResult r = place_on_surface(logo, *hit, options);
    REQUIRE(r.fault == SurfacePlacementFault::None);
    CHECK(r.face.normal.z == Approx(1.0));
    check_handedness(logo, r.transform, {{0, 0, 1}, {0, 1, 0}, hit->normal, {0, 0, 1}, false});
    // The old workaround (turn the logo over, rotate_deg [0, 180, 0], and take the largest face)
    // gives the same placement.
    const Affine3 flip = Affine3::rotate({0, 1, 0}, M_PI);
    const Affine3 old = place_on_surface(transformed(logo, flip), *hit).transform * flip;
    double worst = 0.0;
    for (const Vec3& v : logo.vertices)
      worst = std::max(worst, length(old.apply(v) - r.transform.apply(v)));
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("place_parts carries the placement it used and names faults by part",
          "[engine][placement][handedness]") {
  const TriangleMesh wall = test::make_box({0, 0, 0}, {175, 12, 150});
  const TriangleMesh f = test::make_letter_f();
  std::vector<PlacementRequest> requests(2);
  requests[0].mesh = &wall;
  requests[1].mesh = &f;
  requests[1].shape = Affine3::scale({2, 2, 2});
  SurfacePlacement on;
  on.target = 0;
  on.ray_origin = Vec3{80, -50, 70};
  on.ray_direction = Vec3{0, 1, 0};
  on.mirror = true;
  requests[1].onto = on;
  const std::vector<PlacedMesh> placed = place_parts(requests);
  REQUIRE(placed[1].surface);
  CHECK_FALSE(placed[0].surface);
  const SurfacePlacementResult& r = *placed[1].surface;
  CHECK(r.mirrored);
  CHECK(r.face.area_mm2 == Approx(36.0 * 4));
  CHECK(length(r.contact_point - Vec3{80, 0, 70}) < 1e-9);
  // The part's transform is the placement after its own shape, and its mesh is that image.
  const Affine3 want = r.transform * requests[1].shape;
  for (std::size_t i = 0; i < f.vertices.size(); ++i)
    CHECK(length(placed[1].mesh.vertices[i] - want.apply(f.vertices[i])) < 1e-12);
  check_handedness(transformed(f, requests[1].shape), r.transform,
                   {{0, 0, -1}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, true});

  requests[1].onto->mirror = false;
  requests[1].onto->up = Vec3{0, 1, 0};
  try {
    place_parts(requests);
    FAIL("an up along the wall's normal was accepted");
  } catch (const PlacementError& e) {
    CHECK(e.part() == 1);
    CHECK(e.fault() == PlacementFault::UpAlongNormal);
  }
  requests[1].onto->up.reset();
  requests[1].onto->face = Vec3{0, 1, 1};
  try {
    place_parts(requests);
    FAIL("a face direction no face points along was accepted");
  } catch (const PlacementError& e) {
    CHECK(e.part() == 1);
    CHECK(e.fault() == PlacementFault::NoFaceTowards);
  }
}
