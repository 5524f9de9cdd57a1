// A clipping box cut out of 3DBenchy through a whole job: the area removed per layer against an
// independent computation (each layer's original section clipped against the box's rectangle by
// Sutherland–Hodgman here, areas by the shoelace formula), and no deposition of the re-parsed
// G-code inside the box beyond half a bead.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/slicer.hpp"
#include "io/gcode_reader.hpp"
#include "io/gcode_writer.hpp"
#include "io/job_file.hpp"
#include "pipeline/job_runner.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "test_support.hpp"

using namespace vgrade;
namespace fs = std::filesystem;

namespace {

struct Rect {
  double x0, y0, x1, y1;
};

/// `ring` ∩ `r` by Sutherland–Hodgman (one pass per side of the rectangle).
Polygon clip_ring_to_rect(const Polygon& ring, const Rect& r) {
  Polygon out = ring;
  // Side k keeps points with sign * (coordinate - bound) >= 0.
  const struct {
    bool x;
    double bound, sign;
  } sides[4] = {{true, r.x0, 1.0}, {true, r.x1, -1.0}, {false, r.y0, 1.0}, {false, r.y1, -1.0}};
  for (const auto& side : sides) {
    if (out.empty()) break;
    const Polygon in = std::move(out);
    out.clear();
    auto value = [&](Vec2 p) { return side.sign * ((side.x ? p.x : p.y) - side.bound); };
    for (std::size_t i = 0; i < in.size(); ++i) {
      const Vec2 a = in[i], b = in[(i + 1) % in.size()];
      const double va = value(a), vb = value(b);
      if (va >= 0.0) out.push_back(a);
      if ((va >= 0.0) != (vb >= 0.0)) out.push_back(a + (b - a) * (va / (va - vb)));
    }
  }
  return out;
}

double shoelace(const Polygon& ring) {
  double twice = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2 a = ring[i], b = ring[(i + 1) % ring.size()];
    twice += a.x * b.y - b.x * a.y;
  }
  return std::fabs(0.5 * twice);
}

/// Area of polygons with holes inside the rectangle (holes lie inside their contour).
double area_in_rect(const ExPolygons& polys, const Rect& r) {
  double a = 0.0;
  for (const ExPolygon& e : polys) {
    a += shoelace(clip_ring_to_rect(e.contour, r));
    for (const Polygon& h : e.holes) a -= shoelace(clip_ring_to_rect(h, r));
  }
  return a;
}

/// Whether segment ab passes through the open rectangle (Liang–Barsky).
bool segment_enters(Vec2 a, Vec2 b, const Rect& r) {
  double t0 = 0.0, t1 = 1.0;
  const Vec2 d = b - a;
  const double p[4] = {-d.x, d.x, -d.y, d.y};
  const double q[4] = {a.x - r.x0, r.x1 - a.x, a.y - r.y0, r.y1 - a.y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] <= 0.0) return false;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 >= t1) return false;
  }
  return true;
}

struct BoxCut {
  Vec3 min, max;
  Rect rect() const { return {min.x, min.y, max.x, max.y}; }
};

/// A job: Benchy as the build part, `box` (a clipping part, when given), default process.
io::Job benchy_job(const fs::path& dir, const std::optional<BoxCut>& box) {
  std::string parts = R"({"name": "benchy", "role": "build", "mesh": )" +
                      nlohmann::json(test::model_path("benchy_80k.stl").string()).dump() + "}";
  if (box) {
    io::write_binary_stl(dir / "box.stl", test::make_box(box->min, box->max), "clipping box");
    parts += R"(, {"name": "box", "role": "clipping", "mesh": "box.stl"})";
  }
  const fs::path file = dir / (box ? "clipped.json" : "whole.json");
  std::ofstream(file) << R"({"version": 1, "name": "benchy_clip", "parts": [)" << parts
                      << R"(], "process": {"layer_height_mm": 0.2, "bead_width_mm": 0.45,
      "perimeters": 2, "infill_density": 0.2, "top_solid_layers": 3, "bottom_solid_layers": 3}})";
  return io::load_job(file);
}

}  // namespace

TEST_CASE("a box cut out of Benchy: areas per layer from an independent clip, no G-code inside",
          "[io][run][clipping][slow]") {
  const fs::path dir = test::scratch_dir("clip-benchy");
  const BBox3 bb = io::read_mesh(test::model_path("benchy_80k.stl")).bbox();
  const Vec3 s = bb.size();
  // Through the cabin and the hull, reaching out of the hull's -y side and off the layer planes.
  const BoxCut box{{bb.min.x + 0.35 * s.x, bb.min.y - 5.0, bb.min.z + 0.3 * s.z + 0.037},
                   {bb.min.x + 0.65 * s.x, bb.min.y + 0.55 * s.y, bb.min.z + 0.6 * s.z + 0.037}};
  const io::Job job = benchy_job(dir, box);
  const auto t0 = std::chrono::steady_clock::now();
  const pipeline::JobResult r = pipeline::compute_job(job);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const ClippingReport& c = r.clipping;
  REQUIRE(c.parts.size() == 1);
  REQUIRE(c.top_layers_removed == 0);
  REQUIRE(r.stack.layers.size() == c.layers.size());

  // The original sections at the same planes, from the build part's mesh.
  const LayerStack original = slice_mesh_at_layers(r.parts[r.build_index].mesh, r.stack);
  double expected_total = 0.0, expected_volume = 0.0;
  std::size_t expected_layers = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < r.stack.layers.size(); ++i) {
    const Layer& l = r.stack.layers[i];
    const bool in_box = l.z_slice > box.min.z && l.z_slice < box.max.z;
    const double expected = in_box ? area_in_rect(original.layers[i].polygons, box.rect()) : 0.0;
    expected_total += expected;
    expected_volume += expected * l.height();
    if (expected > 0.0) ++expected_layers;
    INFO("layer " << i << " z " << l.z_slice);
    CHECK(c.parts[0].area_removed_mm2_by_layer[i] == Approx(expected).margin(2e-3));
    CHECK(c.layers[i].area_removed_mm2 == Approx(expected).margin(2e-3));
    CHECK(area(l.polygons) == Approx(area(original.layers[i].polygons) - expected).margin(2e-3));
    worst = std::max(worst, std::fabs(c.parts[0].area_removed_mm2_by_layer[i] - expected));
  }
  CHECK(expected_total > 1000.0);  // the cut is substantial
  CHECK(c.parts[0].area_removed_mm2 == Approx(expected_total).epsilon(1e-6));
  CHECK(c.parts[0].volume_removed_mm3 == Approx(expected_volume).epsilon(1e-6));
  CHECK(c.parts[0].layers_touched == expected_layers);
  WARN("Benchy box cut: " << expected_layers << " layers, " << expected_total << " mm², "
                          << c.parts[0].volume_removed_mm3 << " mm³, worst layer error " << worst
                          << " mm²; compute_job " << seconds << " s");

  // No deposition inside the box beyond half a bead, in the re-parsed G-code.
  const double tol = 0.5 * job.process.bead_width_mm;
  const Rect inner{box.min.x + tol, box.min.y + tol, box.max.x - tol, box.max.y - tol};
  auto count_inside = [&](const pipeline::JobResult& result, std::size_t* in_box_moves) {
    const io::GcodeProgram g = io::parse_gcode(gcode_to_string(result.graded, job.output.gcode));
    std::size_t inside = 0;
    for (const io::GcodeLayer& layer : g.layers) {
      const double z_slice = layer.z_mm - 0.5 * layer.height_mm;
      if (!(z_slice > box.min.z && z_slice < box.max.z)) continue;
      for (const io::GcodeMove& m : layer.moves) {
        if (!m.deposition) continue;
        if (in_box_moves) ++*in_box_moves;
        if (segment_enters({m.start.x, m.start.y}, {m.end.x, m.end.y}, inner)) ++inside;
      }
    }
    return inside;
  };
  std::size_t moves = 0;
  CHECK(count_inside(r, &moves) == 0);
  CHECK(moves > 1000);  // the layers the box crosses are still printed around it
  // The check has teeth: without the clipping part, Benchy is printed inside the box.
  const pipeline::JobResult whole = pipeline::compute_job(benchy_job(dir, std::nullopt));
  CHECK(count_inside(whole, nullptr) > 1000);
  CHECK(whole.stack.layers.size() == r.stack.layers.size());
}

TEST_CASE("clipping follows a tilted slicing direction: the volume removed is the box's",
          "[io][run][clipping]") {
  // A 10 mm box inside the 20 mm cube, sliced along (1, 0, 1) at 0.25 mm: Σ area × height is
  // the box's 1000 mm³ up to the layers' discretisation, and every layer lost material only
  // where its plane crosses the box.
  const fs::path dir = test::scratch_dir("clip-tilted");
  io::write_binary_stl(dir / "pocket.stl", test::make_box({5, 5, 5}, {15, 15, 15}), "pocket");
  const std::string cube =
      test::source_path("examples/graded-power/box_20mm_cube.obj").string();
  std::ofstream(dir / "job.json")
      << R"({"version": 1, "name": "tilted", "parts": [{"name": "cube", "role": "build", "mesh": )"
      << nlohmann::json(cube).dump()
      << R"(}, {"name": "pocket", "role": "clipping", "mesh": "pocket.stl"}],
      "process": {"layer_height_mm": 0.25, "bead_width_mm": 0.5, "slicing_direction": [1, 0, 1]}})";
  const pipeline::JobResult r = pipeline::compute_job(io::load_job(dir / "job.json"));
  const ClippingReport& c = r.clipping;
  REQUIRE(c.parts.size() == 1);
  CHECK(c.parts[0].volume_removed_mm3 == Approx(1000.0).epsilon(0.01));
  CHECK(c.volume_removed_mm3 == Approx(c.parts[0].volume_removed_mm3));
  CHECK(c.layers_emptied == 0);
  // The pocket spans 10·√2 mm along the direction: about 56 of the 0.25 mm layers.
  CHECK(c.parts[0].layers_touched >= 55);
  CHECK(c.parts[0].layers_touched <= 58);
  // The layers it touches hold holes now (the pocket is inside the cube).
  std::size_t holed = 0;
  for (std::size_t i = 0; i < r.stack.layers.size(); ++i)
    if (c.layers[i].area_removed_mm2 > 0.0)
      for (const ExPolygon& e : r.stack.layers[i].polygons) holed += e.holes.size();
  CHECK(holed >= c.parts[0].layers_touched);
}
