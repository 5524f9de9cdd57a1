// `vgrade slice ... -o out.gcode`: the machine-code path of the slice command, checked by
// re-parsing the written G-code (io::parse_gcode) against what the geometry demands.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/geometry.hpp"
#include "core/atomic_file.hpp"
#include <nlohmann/json.hpp>

#include "engine/polygon_ops.hpp"
#include "engine/slicer.hpp"
#include "io/gcode_reader.hpp"
#include "io/layers_json.hpp"
#include "io/gcode_writer.hpp"
#include "io/mesh_reader.hpp"
#include "io/mesh_writer.hpp"
#include "render/svg_writer.hpp"
#include "settings_samples.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

constexpr double kPi = 3.14159265358979323846;

using vgrade::test::quoted;

SliceOptions with_height(double h) {
  SliceOptions opt;
  opt.layers.layer_height_mm = h;
  return opt;
}

/// A 20 × 10 × 4 mm box as binary STL in a fresh folder.
std::filesystem::path write_box(const std::filesystem::path& dir) {
  const auto path = dir / "box.stl";
  io::write_binary_stl(path, test::make_box({0, 0, 0}, {20, 10, 4}));
  return path;
}

/// Every move of every layer lies in `box` grown by `tol_mm` (machine frame).
bool all_moves_inside(const io::GcodeProgram& program, const BBox3& box, double tol_mm) {
  auto inside = [&](Vec3 p) {
    return p.x >= box.min.x - tol_mm && p.x <= box.max.x + tol_mm && p.y >= box.min.y - tol_mm &&
           p.y <= box.max.y + tol_mm && p.z >= box.min.z - tol_mm && p.z <= box.max.z + tol_mm;
  };
  for (const io::GcodeLayer& l : program.layers)
    for (const io::GcodeMove& m : l.moves)
      if (!inside(m.start) || !inside(m.end)) return false;
  return true;
}

double layer_deposition_mm(const io::GcodeLayer& layer) {
  double sum = 0.0;
  for (const io::GcodeMove& m : layer.moves)
    if (m.deposition) sum += m.length_mm();
  return sum;
}

}  // namespace

TEST_CASE("slice -o marlin: layers, deposition length and filament of a box", "[tools][cli]") {
  const auto dir = test::scratch_dir("cli-slice-box");
  const auto mesh = write_box(dir);
  const auto gcode = dir / "box.gcode";
  // The job file's defaults are solid infill without skin; this is the common FDM setup.
  const std::string fdm = " --layer-height 0.2 --bead-width 0.45 --perimeters 2"
                          " --infill-density 20% --set top_solid_layers=3"
                          " --set bottom_solid_layers=3 --syntax marlin";
  const auto r = test::run_vgrade("slice " + quoted(mesh) + fdm + " -o " + quoted(gcode));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const io::GcodeProgram p = io::read_gcode_file(gcode);
  REQUIRE(io::layer_count(p) == 20);  // 4 mm / 0.2 mm
  for (std::size_t i = 0; i < p.layers.size(); ++i)
    CHECK(p.layers[i].z_mm == Approx(0.2 * (i + 1)).margin(1e-6));
  // Beads are centred half a width inside the walls, so the machine never leaves the box.
  BBox3 box;
  box.extend({0, 0, 0});
  box.extend({20, 10, 4});
  CHECK(all_moves_inside(p, box, 1e-3));

  const double w = 0.45;
  // A solid (bottom) layer covers the 200 mm² section with beads w apart: length ≈ area / w.
  const double solid = layer_deposition_mm(p.layers[0]);
  CHECK(solid * w == Approx(200.0).epsilon(0.12));
  // A sparse layer: two loops (centre lines at w/2 and 3w/2 in), then 20% of the core.
  const double loops = 2 * (20 - w + 10 - w) + 2 * (20 - 3 * w + 10 - 3 * w);
  const double core_mm2 = (20 - 4 * w) * (10 - 4 * w);
  const double sparse_expected = loops + 0.2 * core_mm2 / w;
  CHECK(layer_deposition_mm(p.layers[10]) == Approx(sparse_expected).epsilon(0.15));

  // E is the bead's stadium cross-section over the 1.75 mm filament's, move by move.
  const double filament_mm2 = kPi * 0.25 * 1.75 * 1.75;
  const double bead_mm2 = io::bead_area_mm2(w, 0.2, io::BeadArea::Stadium);
  const double length = io::deposition_length_mm(p);
  CHECK(io::deposition_extrusion_mm(p) == Approx(length * bead_mm2 / filament_mm2).epsilon(0.01));

  // --set reaches the writer: 2.85 mm filament needs (1.75 / 2.85)² of the filament length.
  const auto gcode285 = dir / "box285.gcode";
  const auto r285 = test::run_vgrade("slice " + quoted(mesh) + fdm +
                                     " --set filament_diameter_mm=2.85 -o " + quoted(gcode285));
  REQUIRE(r285.exit_code == 0);
  const io::GcodeProgram p285 = io::read_gcode_file(gcode285);
  CHECK(io::deposition_length_mm(p285) == Approx(length).epsilon(1e-6));
  CHECK(io::deposition_extrusion_mm(p285) ==
        Approx(io::deposition_extrusion_mm(p) * (1.75 * 1.75) / (2.85 * 2.85)).epsilon(1e-3));
  std::filesystem::remove_all(dir);
}

TEST_CASE("slice -o: ded-esp writes ESP, laser-power writes S, both settable", "[tools][cli]") {
  const auto dir = test::scratch_dir("cli-slice-channels");
  const auto mesh = write_box(dir);
  const std::string base = "slice " + quoted(mesh) + " --layer-height 0.5 ";

  const auto esp_path = dir / "esp.gcode";
  const auto esp = test::run_vgrade(base + "-o " + quoted(esp_path));  // ded-esp is the default
  INFO(esp.output);
  REQUIRE(esp.exit_code == 0);
  const io::GcodeProgram pe = io::read_gcode_file(esp_path);
  CHECK(io::layer_count(pe) == 8);
  const io::WordRange er = io::word_range(pe, "ESP");
  CHECK(er.count == io::deposition_move_count(pe));
  CHECK(er.count > 0);
  CHECK(er.min == 1.0);
  CHECK(er.max == 1.0);
  CHECK(pe.word_index("S") < 0);

  const auto esp2_path = dir / "esp2.gcode";
  REQUIRE(test::run_vgrade(base + "--set channels.esp.nominal=1.25 -o " + quoted(esp2_path)).exit_code == 0);
  const io::WordRange er2 = io::word_range(io::read_gcode_file(esp2_path), "ESP");
  CHECK(er2.min == 1.25);
  CHECK(er2.max == 1.25);

  const auto power_path = dir / "power.gcode";
  const auto power = test::run_vgrade(base + "--syntax laser-power --set channels.power_w.nominal=1500 -o " +
                                      quoted(power_path));
  INFO(power.output);
  REQUIRE(power.exit_code == 0);
  const io::GcodeProgram pp = io::read_gcode_file(power_path);
  const io::WordRange pr = io::word_range(pp, "S");
  CHECK(pr.count == io::deposition_move_count(pp));
  CHECK(pr.min == 1500.0);
  CHECK(pr.max == 1500.0);
  CHECK(pp.word_index("ESP") < 0);

  const auto marlin_path = dir / "marlin.gcode";
  REQUIRE(test::run_vgrade(base + "--syntax marlin -o " + quoted(marlin_path)).exit_code == 0);
  const io::GcodeProgram pm = io::read_gcode_file(marlin_path);
  CHECK(pm.word_index("ESP") < 0);
  CHECK(pm.word_index("S") < 0);
  CHECK(io::deposition_extrusion_mm(pm) > 0.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("slice --set infill_angle_deg reaches the planner", "[tools][cli]") {
  const auto dir = test::scratch_dir("cli-slice-angle");
  const auto mesh = write_box(dir);
  for (const double angle : {0.0, 90.0}) {
    const auto path = dir / "a.gcode";
    const auto r = test::run_vgrade(
        "slice " + quoted(mesh) + " --layer-height 0.25 --syntax marlin --set infill_angle_deg=" +
        std::to_string(static_cast<int>(angle)) +
        " --set alternate_angle=false --set zigzag=false -o " + quoted(path));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    const io::GcodeProgram p = io::read_gcode_file(path);
    // The 10 middle layers (no skin): every infill move longer than 1 mm runs along the angle.
    std::size_t checked = 0;
    for (std::size_t i = 3; i + 3 < p.layers.size(); ++i)
      for (const io::GcodeMove& m : p.layers[i].moves) {
        if (!m.deposition || m.kind != PathKind::Infill || m.length_mm() < 1.0) continue;
        const Vec3 d = m.end - m.start;
        const double across = angle == 0.0 ? std::abs(d.y) : std::abs(d.x);
        CHECK(across < 1e-3);
        ++checked;
      }
    CHECK(checked > 30);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("slice -o rejects bad settings with exit code 2", "[tools][cli]") {
  const auto dir = test::scratch_dir("cli-slice-bad");
  const auto mesh = write_box(dir);
  const auto out = dir / "bad.gcode";
  const std::string base = "slice " + quoted(mesh) + " --layer-height 0.5 -o " + quoted(out) + " ";

  const auto unknown = test::run_vgrade(base + "--set infill_angle=30");
  CHECK(unknown.exit_code == 2);
  CHECK(unknown.output.find("--set") != std::string::npos);
  CHECK(unknown.output.find("infill_angle") != std::string::npos);
  // The message lists the valid keys.
  CHECK(unknown.output.find("infill_angle_deg") != std::string::npos);
  CHECK(unknown.output.find("filament_diameter_mm") != std::string::npos);

  const auto not_number = test::run_vgrade(base + "--set bead_width_mm=wide");
  CHECK(not_number.exit_code == 2);
  CHECK(not_number.output.find("bead_width_mm") != std::string::npos);

  const auto no_equals = test::run_vgrade(base + "--set perimeters");
  CHECK(no_equals.exit_code == 2);

  const auto syntax = test::run_vgrade(base + "--syntax rs274");
  CHECK(syntax.exit_code == 2);
  CHECK(syntax.output.find("--syntax") != std::string::npos);

  // One unit for a fraction everywhere: 20 is not 20 % (say 0.2 or 20%).
  const auto density = test::run_vgrade(base + "--infill-density 20");
  CHECK(density.exit_code == 2);
  CHECK(density.output.find("--infill-density") != std::string::npos);
  CHECK(density.output.find("must be in [0, 1], got 20") != std::string::npos);
  const auto percent = test::run_vgrade(base + "--infill-density 150%");
  CHECK(percent.exit_code == 2);

  // The job file's names, not the C++ members; keys a slice cannot honour are refused.
  const auto old_name = test::run_vgrade(base + "--set perimeter_speed_mm_s=20");
  CHECK(old_name.exit_code == 2);
  CHECK(old_name.output.find("speeds.perimeter_mm_s") != std::string::npos);
  const auto grading = test::run_vgrade(base + "--set lead_mm=1");
  CHECK(grading.exit_code == 2);
  CHECK(grading.output.find("grades no channels") != std::string::npos);
  const auto concentric = test::run_vgrade(base + "--set infill_pattern=concentric");
  CHECK(concentric.exit_code == 2);
  CHECK(concentric.output.find("not supported yet") != std::string::npos);

  const auto pattern = test::run_vgrade(base + "--set infill_pattern=honeycomb");
  CHECK(pattern.exit_code == 2);
  // G-code options are range-checked with the other settings, before slicing: exit 2, no file.
  const auto decimals = test::run_vgrade(base + "--set coordinate_decimals=12");
  CHECK(decimals.exit_code == 2);
  CHECK(decimals.output.find("coordinate_decimals") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(out));
  std::filesystem::remove_all(dir);
}

TEST_CASE("slice -o marlin on Benchy: 240 layers inside the mesh's box", "[tools][cli][slow]") {
  const auto dir = test::scratch_dir("cli-slice-benchy");
  const auto mesh_path = test::model_path("benchy_80k.stl");
  const auto gcode = dir / "benchy.gcode";
  const auto r = test::run_vgrade("slice " + quoted(mesh_path) +
                                  " --layer-height 0.2 --bead-width 0.45 --perimeters 2"
                                  " --infill-density 20% --syntax marlin -o " +
                                  quoted(gcode));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const io::GcodeProgram p = io::read_gcode_file(gcode);
  const BBox3 box = io::read_mesh(mesh_path).bbox();
  // 48.000 mm tall at 0.2 mm: PrusaSlicer and CuraEngine also give 240.
  CHECK(io::layer_count(p) == static_cast<std::size_t>(std::lround(box.size().z / 0.2)));
  CHECK(p.declared_layer_count == static_cast<int>(io::layer_count(p)));
  CHECK(all_moves_inside(p, box, 1e-3));
  for (const io::GcodeLayer& l : p.layers) CHECK(layer_deposition_mm(l) > 0.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("layers JSON and SVG describe the stack", "[engine][slicer][io]") {
  const LayerStack stack =
      slice_mesh(test::make_torus(10.0, 3.0, 48, 20, {0, 0, 3}), with_height(0.5));
  io::LayersJsonOptions jopt;
  jopt.include_polygons = true;
  const auto j = nlohmann::json::parse(io::layers_json(stack, jopt));
  REQUIRE(j["layer_count"].get<std::size_t>() == stack.layers.size());
  REQUIRE(j["layers"].size() == stack.layers.size());
  double volume = 0.0;
  for (std::size_t i = 0; i < stack.layers.size(); ++i) {
    const auto& jl = j["layers"][i];
    const Layer& l = stack.layers[i];
    CHECK(jl["z_slice"].get<double>() == Approx(l.z_slice).margin(1e-6));
    CHECK(jl["area_mm2"].get<double>() == Approx(area(l.polygons)).margin(1e-4));
    CHECK(jl["outer_loops"].get<std::size_t>() == l.polygons.size());
    CHECK(jl["holes"].get<std::size_t>() == count_rings(l.polygons).holes);
    CHECK(jl["polygons"].size() == l.polygons.size());
    volume += jl["area_mm2"].get<double>() * jl["height"].get<double>();
  }
  CHECK(j["volume_mm3"].get<double>() == Approx(volume).margin(1e-2));
  CHECK(j["report"]["open_loops_dropped"].get<std::size_t>() == 0);

  const auto dir = vgrade::test::scratch_dir("slicer-svg");
  render::write_layer_svgs(dir / "svg", stack);
  const std::string mid = vgrade::read_file(dir / "svg" / "layer_0006.svg");
  CHECK(mid.find("fill-rule=\"evenodd\"") != std::string::npos);
  // One path per ExPolygon, holes as extra subpaths: a torus layer has 2 'M' commands.
  CHECK(std::count(mid.begin(), mid.end(), 'M') == 2);
  char last[32];
  std::snprintf(last, sizeof last, "layer_%04zu.svg", stack.layers.size() - 1);
  CHECK(std::filesystem::exists(dir / "svg" / last));
  std::filesystem::remove_all(dir);
}

TEST_CASE("vgrade slice writes layers JSON and SVGs, rejects bad options",
          "[engine][slicer][cli]") {
  const auto dir = vgrade::test::scratch_dir("slicer-cli");
  const std::string mesh = vgrade::test::model_path("box_20mm_cube.obj").string();
  const auto ok = vgrade::test::run_vgrade(
      "slice '" + mesh + "' --layer-height 0.5 --direction 0,1,0 --layers-json '" +
      (dir / "l.json").string() + "' --svg '" + (dir / "svg").string() + "' --threads 1");
  INFO(ok.output);
  REQUIRE(ok.exit_code == 0);
  const auto j = nlohmann::json::parse(vgrade::read_file(dir / "l.json"));
  REQUIRE(j["layer_count"].get<int>() == 40);
  for (const auto& l : j["layers"]) CHECK(l["area_mm2"].get<double>() == Approx(400.0));
  CHECK(std::filesystem::exists(dir / "svg" / "layer_0039.svg"));

  const auto bad = vgrade::test::run_vgrade("slice '" + mesh + "' --layer-height 0");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("--layer-height") != std::string::npos);
  const auto bad_dir =
      vgrade::test::run_vgrade("slice '" + mesh + "' --layer-height 0.2 --direction 0,0");
  CHECK(bad_dir.exit_code == 2);
  CHECK(bad_dir.output.find("--direction") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("slice --set: every process and output key changes the G-code or is refused",
          "[tools][cli][settings]") {
  const auto dir = test::scratch_dir("cli-slice-set-walk");
  const auto mesh = dir / "walk.stl";
  io::write_binary_stl(mesh, test::walk_build_mesh());
  // The --set text of a sample: strings bare, a code block's lines joined by \n, JSON else.
  auto set_text = [](const io::SettingInfo& s, const std::string& sample) {
    const auto j = nlohmann::json::parse(sample);
    if (j.is_string()) return j.get<std::string>();
    if (s.type == io::SettingType::CodeBlock) {
      std::string lines;
      for (const auto& line : j) lines += (lines.empty() ? "" : "\\n") + line.get<std::string>();
      return lines;
    }
    return j.dump();
  };
  std::map<std::string, std::string> base_gcode;  // by base command
  std::size_t changed = 0, refused = 0;
  for (const io::SettingInfo& s : io::settings_table()) {
    if (s.group != io::SettingGroup::Process && s.group != io::SettingGroup::Output) continue;
    const auto it = test::samples().find(test::key_id(s));
    REQUIRE(it != test::samples().end());
    const test::KeySample& sample = it->second;
    std::string base = "slice " + quoted(mesh) + " --layer-height 1 --bead-width 1" +
                       " --infill-density 0.5 --set top_solid_layers=1 --set bottom_solid_layers=1" +
                       " --syntax " + sample.dialect;
    for (const auto& [k, v] : sample.base_output) base += " --set " + k + "=" + v;
    const std::string assignment = s.key + "=" + set_text(s, sample.value);
    INFO("--set " << assignment << " (" << sample.dialect << ")");
    const auto out = dir / "out.gcode";
    if (!s.slice_refusal.empty()) {
      const auto r = test::run_vgrade(base + " --set " + test::quoted(std::filesystem::path(assignment)) + " -o " + quoted(out));
      CHECK(r.exit_code == 2);
      CHECK(r.output.find("not taken here") != std::string::npos);
      ++refused;
      continue;
    }
    if (!base_gcode.count(base)) {
      const auto r = test::run_vgrade(base + " -o " + quoted(out));
      REQUIRE(r.exit_code == 0);
      base_gcode[base] = test::read_bytes(out);
    }
    const auto r = test::run_vgrade(base + " --set " + test::quoted(std::filesystem::path(assignment)) + " -o " + quoted(out));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(test::read_bytes(out) != base_gcode[base]);
    ++changed;
  }
  CHECK(changed > 40);
  CHECK(refused == 8);  // layer heights, direction, the four grading keys, gcode_file
  std::filesystem::remove_all(dir);
}
