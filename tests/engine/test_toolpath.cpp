#include <catch2/catch.hpp>

#include <vector>

#include "engine/toolpath.hpp"

using namespace vgrade;

namespace {

LayerToolpaths two_paths_and_a_travel() {
  LayerToolpaths l;
  const std::vector<Vec2> square{{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const std::vector<Vec2> hop{{0, 0}, {5, 0}};
  const std::vector<Vec2> line{{5, 0}, {5, 3}, {9, 3}};
  l.add_path(PathKind::OuterPerimeter, true, square, 0.4f, 30.0f, {});
  l.add_path(PathKind::Travel, false, hop, 0.0f, 150.0f, {});
  l.add_path(PathKind::Infill, false, line, 0.5f, 40.0f, {});
  return l;
}

}  // namespace

TEST_CASE("segments of a path are its point pairs in order, indexed like its values",
          "[engine][toolpath]") {
  const LayerToolpaths l = two_paths_and_a_travel();
  const Path& square = l.paths[0];
  REQUIRE(square.count == 5);  // closed: the first point repeated
  std::vector<std::size_t> starts;
  double total = 0.0;
  for (const Segment& s : segments(l, square)) {
    CHECK(&s.path == &square);
    CHECK(s.i == square.first + s.k);
    CHECK(s.a.x == l.points[s.i].x);
    CHECK(s.b.y == l.points[s.i + 1].y);
    starts.push_back(s.i);
    total += s.length_mm();
  }
  CHECK(starts == std::vector<std::size_t>{0, 1, 2, 3});
  CHECK(segments(l, square).size() == 4);
  CHECK(total == 8.0);
  CHECK(path_length_mm(l, square) == 8.0);
  const Path empty{};
  CHECK(segments(l, empty).begin() == segments(l, empty).end());
}

TEST_CASE("for_each_segment visits the paths its filter keeps, in print order",
          "[engine][toolpath]") {
  const LayerToolpaths l = two_paths_and_a_travel();
  std::vector<PathKind> deposited;
  double length = 0.0;
  for_each_segment(l, deposition_paths, [&](const Segment& s) {
    deposited.push_back(s.path.kind);
    length += s.length_mm();
  });
  CHECK(deposited.size() == 6);
  CHECK(deposited.front() == PathKind::OuterPerimeter);
  CHECK(deposited.back() == PathKind::Infill);
  CHECK(length == l.deposition_length_mm());
  std::size_t all = 0;
  for_each_segment(l, all_paths, [&](const Segment&) { ++all; });
  CHECK(all == l.segment_count());
  std::size_t infill = 0;
  for_each_segment(l, [](const Path& p) { return p.kind == PathKind::Infill; },
                   [&](const Segment& s) { infill += s.k == 0 ? 1 : 0; });
  CHECK(infill == 1);
}
