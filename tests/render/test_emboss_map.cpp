// The view an emboss map is drawn from, and the round ticks of its axes and legend.
#include <catch2/catch.hpp>

#include <cmath>

#include "render/axes.hpp"
#include "render/emboss_map.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

bool near(Vec3 a, Vec3 b) { return length(a - b) < 1e-9; }

}  // namespace

TEST_CASE("nice_ticks gives round steps inside the range", "[render][axes]") {
  const render::Ticks a = render::nice_ticks(1.0, 1.5, 6);
  CHECK(a.step == Approx(0.1));
  CHECK(a.decimals == 1);
  REQUIRE(a.values.size() == 6);
  CHECK(a.values.front() == Approx(1.0));
  CHECK(a.values.back() == Approx(1.5));
  const render::Ticks b = render::nice_ticks(-3.7, 171.2, 6);
  CHECK(b.step == 50.0);
  CHECK(b.decimals == 0);
  CHECK(b.values == std::vector<double>{0, 50, 100, 150});
  const render::Ticks c = render::nice_ticks(1000, 1300, 5);
  CHECK(c.step == 100.0);
  CHECK(c.values.size() == 4);
  for (double lo : {-12.3, 0.0, 0.004, 7.0})
    for (double span : {0.01, 1.0, 37.0, 1e4})
      for (int target : {2, 5, 8}) {
        const render::Ticks t = render::nice_ticks(lo, lo + span, target);
        INFO(lo << " " << span << " " << target);
        CHECK(!t.values.empty());
        CHECK(static_cast<int>(t.values.size()) <= target);
        for (double v : t.values) {
          CHECK(v >= lo - 1e-9 * span);
          CHECK(v <= lo + span + 1e-9 * span);
          const double k = v / t.step;
          CHECK(std::fabs(k - std::round(k)) < 1e-6);
        }
      }
  const render::Ticks one = render::nice_ticks(1.5, 1.5);
  REQUIRE(one.values.size() == 1);
  CHECK(one.values[0] == 1.5);
}

TEST_CASE("side_name names axes and other directions", "[render][emboss]") {
  CHECK(render::side_name({1, 0, 0}) == "+X");
  CHECK(render::side_name({0, -1, 0}) == "-Y");
  CHECK(render::side_name({0, 0, -1}) == "-Z");
  CHECK(render::side_name(normalized({1, -1, 0})) == "(0.71, -0.71, 0.00)");
}

TEST_CASE("emboss_view looks at a child from outside its parent, un-mirrored",
          "[render][emboss]") {
  const TriangleMesh box = test::make_box({0, 0, 0}, {40, 20, 30});
  struct Case {
    TriangleMesh child;
    Vec3 normal, right, up;
  };
  const Case cases[] = {
      {test::make_box({39, 5, 5}, {41, 15, 25}), {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
      {test::make_box({-1, 5, 5}, {1, 15, 25}), {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}},
      {test::make_box({5, -1, 5}, {35, 1, 25}), {0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
      {test::make_box({5, 5, 29}, {35, 15, 31}), {0, 0, 1}, {1, 0, 0}, {0, 1, 0}},
      {test::make_box({5, 5, -1}, {35, 15, 1}), {0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
  };
  for (const Case& c : cases) {
    const render::EmbossView v = render::emboss_view(box, c.child, {0, 0, 1}, 1.0);
    INFO(render::side_name(v.normal));
    CHECK(near(v.normal, c.normal));
    CHECK(near(v.right, c.right));
    CHECK(near(v.up, c.up));
    CHECK(near(cross(v.right, v.up), v.normal));  // right-handed: seen from outside
    CHECK(v.near_depth_mm > dot(c.child.bbox().max, c.normal));
  }
  // On a sphere the view is along the surface normal under the child.
  const TriangleMesh ball = test::make_sphere(20, 48, 96);
  const Vec3 dir = normalized({1, -1, 0.5});
  const Vec3 at = dir * 20.0;
  const TriangleMesh patch = test::make_box(at - Vec3{1, 1, 1}, at + Vec3{1, 1, 1});
  const render::EmbossView v = render::emboss_view(ball, patch, {0, 0, 1}, 0.5);
  CHECK(dot(v.normal, dir) > 0.999);
}
