#include <catch2/catch.hpp>

#include "core/transform.hpp"
#include "engine/placement.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

SurfacePlacementOptions embedded(double depth_mm) {
  SurfacePlacementOptions options;
  options.embed_depth_mm = depth_mm;
  return options;
}

}  // namespace

TEST_CASE("largest flat face of a thin plate is one of its big faces", "[engine][placement]") {
  const TriangleMesh plate = test::make_box({0, 0, 0}, {40, 30, 1});
  const FlatFace f = largest_flat_face(plate);
  CHECK(f.area_mm2 == Approx(1200.0));
  CHECK(std::fabs(f.normal.z) == Approx(1.0));
  CHECK(f.centroid.x == Approx(20.0));
  CHECK(f.centroid.y == Approx(15.0));
}

TEST_CASE("raycast and closest point find the wall's face", "[engine][placement]") {
  const TriangleMesh wall = test::make_box({0, 0, 0}, {175, 12, 150});
  const auto hit = raycast(wall, {80, -50, 70}, {0, 1, 0});
  REQUIRE(hit);
  CHECK(hit->point.y == Approx(0.0).margin(1e-9));
  CHECK(hit->normal.y == Approx(-1.0));
  CHECK(hit->distance == Approx(50.0));
  CHECK_FALSE(raycast(wall, {80, -50, 70}, {0, -1, 0}));
  const auto near = closest_point(wall, {80, -3, 70});
  REQUIRE(near);
  CHECK(near->distance == Approx(3.0));
  CHECK(near->normal.y == Approx(-1.0));
}

TEST_CASE("a child placed on a face lies flat against it, sunk by the embed depth",
          "[engine][placement]") {
  const TriangleMesh wall = test::make_box({0, 0, 0}, {175, 12, 150});
  const TriangleMesh leaf = test::make_box({0, 0, 0}, {40, 30, 2});
  const auto hit = raycast(wall, {80, -50, 70}, {0, 1, 0});
  REQUIRE(hit);
  const Affine3 xf = place_on_surface(leaf, *hit, embedded(1.5)).transform;
  const BBox3 box = transformed(leaf, xf).bbox();
  // Thickness (2 mm) now along y: from -0.5 (outside) to 1.5 (inside the wall).
  CHECK(box.min.y == Approx(-0.5).margin(1e-9));
  CHECK(box.max.y == Approx(1.5).margin(1e-9));
  CHECK((box.min.x + box.max.x) / 2 == Approx(80.0));
  CHECK((box.min.z + box.max.z) / 2 == Approx(70.0));
  CHECK(box.size().x * box.size().z == Approx(1200.0));
}

TEST_CASE("a placed child keeps its picture upright on a vertical face", "[engine][placement]") {
  const TriangleMesh wall = test::make_box({0, 0, 0}, {175, 12, 150});
  // An L-shaped marker: a tall bar at low x, so "up" is +Y of the child.
  TriangleMesh plate = test::make_box({0, 0, 0}, {10, 40, 1});
  const auto hit = raycast(wall, {80, -50, 70}, {0, 1, 0});
  REQUIRE(hit);
  const Affine3 xf = place_on_surface(plate, *hit, embedded(0.5)).transform;
  // The child's +Y axis maps onto the job's +Z.
  const Vec3 up = xf.apply_linear({0, 1, 0});
  CHECK(up.z == Approx(1.0).margin(1e-9));
  const BBox3 box = transformed(plate, xf).bbox();
  CHECK(box.size().z == Approx(40.0));
  CHECK(box.size().x == Approx(10.0));
  // An up along +X turns it on its side.
  SurfacePlacementOptions sideways = embedded(0.5);
  sideways.up = Vec3{1, 0, 0};
  const Affine3 side = place_on_surface(plate, *hit, sideways).transform;
  CHECK(transformed(plate, side).bbox().size().x == Approx(40.0));
}
