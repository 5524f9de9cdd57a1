#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "io/gcode_reader.hpp"

using namespace vgrade;

TEST_CASE("reader: layers from Prusa and Cura markers, merged when written together",
          "[io][gcode]") {
  const std::string text =
      "; header comment\n"
      ";LAYER_COUNT:3\n"
      "G28\n"
      "G0 X1 Y1 Z0.2\n"  // before any layer marker: prelude
      "\n"
      ";LAYER_CHANGE\n"
      ";Z:0.2\n"
      ";HEIGHT:0.2\n"
      ";LAYER:0\n"
      "G1 X2 Y1 E0.5\n"
      ";LAYER:1\n"  // Cura only
      "G1 X3 Y1 E1.0\n"
      ";LAYER_CHANGE\n"  // Prusa only
      ";Z:0.6\n"
      "G1 X4 Y1 E1.5\n";
  const io::GcodeProgram p = io::parse_gcode(text);
  CHECK(p.declared_layer_count == 3);
  REQUIRE(io::layer_count(p) == 3);
  CHECK(p.prelude.moves.size() == 1);
  CHECK(p.layers[0].index == 0);
  CHECK(p.layers[0].z_mm == 0.2);
  CHECK(p.layers[0].height_mm == 0.2);
  CHECK(p.layers[1].index == 1);
  CHECK(std::isnan(p.layers[1].z_mm));
  CHECK(p.layers[2].index == -1);
  CHECK(p.layers[2].z_mm == 0.6);
  // Absolute E by default: deltas of 0.5 each.
  CHECK(io::net_extrusion_mm(p) == Approx(1.5));
  CHECK(io::deposition_move_count(p) == 3);
  CHECK(io::deposition_length_mm(p) == Approx(3.0));
}

TEST_CASE("reader: E modes, G92, G91 and retractions", "[io][gcode]") {
  const std::string text =
      ";LAYER:0\n"
      "G1 X0 Y0 Z0.3 F1200\n"
      "M83\n"
      "G1 X10 E0.4\n"
      "G1 E-0.8 F2100\n"  // retract: no motion
      "G0 X20 Y5\n"
      "G1 E0.8\n"
      "G1 X30 E0.4 F1200\n"
      "M82\n"
      "G92 E0\n"
      "G1 X40 E0.4\n"
      "G91\n"
      "G1 X5 Y5 E0.1\n"
      "G90\n"
      "G1 X40 Y10\n";
  const io::GcodeProgram p = io::parse_gcode(text);
  REQUIRE(p.layers.size() == 1);
  const auto& m = p.layers[0].moves;
  REQUIRE(m.size() == 9);
  CHECK_FALSE(m[0].deposition);  // no E, process off
  CHECK(m[1].deposition);
  CHECK(m[1].e_delta_mm == Approx(0.4));
  CHECK_FALSE(m[2].deposition);
  CHECK(m[2].e_delta_mm == Approx(-0.8));
  CHECK(m[2].feed_mm_min == 2100);
  CHECK(m[3].rapid);
  CHECK(m[3].feed_mm_min == 2100);  // F is modal across G0 and G1
  CHECK_FALSE(m[4].deposition);      // unretract in place
  CHECK(m[5].e_delta_mm == Approx(0.4));
  CHECK(m[6].e_delta_mm == Approx(0.4));  // absolute after G92 E0
  CHECK(m[7].end.x == Approx(45));
  CHECK(m[7].end.y == Approx(10));
  CHECK(m[7].e_delta_mm == Approx(0.1));
  CHECK(m[8].end.x == 40);
  CHECK_FALSE(m[8].deposition);
  CHECK(io::deposition_extrusion_mm(p) == Approx(1.3));
  CHECK(io::net_extrusion_mm(p) == Approx(1.3));
  CHECK(io::deposition_move_count(p) == 4);
  CHECK(io::travel_move_count(p) == 3);
  CHECK(p.relative_extrusion == false);
}

TEST_CASE("reader: extra words, process codes, types, widths and tolerance", "[io][gcode]") {
  const std::string text =
      "G21\r\n"
      "  ; indented comment\r\n"
      ";TYPE:WALL-OUTER\r\n"
      ";WIDTH:1.2\r\n"
      "G0 X0 Y0 Z1\r\n"
      "M3 ; on\r\n"
      "G1 X1 Y0 Z1 F600 ESP1.25\r\n"
      "G1X2Y0Z1ESP1.50 (compact, with a CNC comment)\r\n"
      ";TYPE:Internal infill\r\n"
      ";WIDTH:0.9\r\n"
      "g1 x3 y0 z1 s200 ; lower case, new word\r\n"
      "M5\r\n"
      "G1 X4\r\n"
      "M30\r\n";
  const io::GcodeProgram p = io::parse_gcode(text);
  REQUIRE(p.prelude.moves.size() == 5);
  const auto& m = p.prelude.moves;
  CHECK(p.words == std::vector<std::string>{"ESP", "S"});
  CHECK(m[1].process_on);
  CHECK(m[1].deposition);
  CHECK(m[1].kind == PathKind::OuterPerimeter);
  CHECK(m[1].width_mm == Approx(1.2f));
  CHECK(m[1].values[0] == 1.25);
  CHECK(m[1].has(0));
  CHECK(m[2].values[0] == 1.5);
  CHECK(m[2].end.x == 2);
  CHECK(m[3].kind == PathKind::Infill);
  CHECK(m[3].width_mm == Approx(0.9f));
  CHECK_FALSE(m[3].has(0));
  CHECK(m[3].values[0] == 1.5);  // modal
  CHECK(m[3].values[1] == 200);
  CHECK(m[3].line == 11);
  CHECK_FALSE(m[4].process_on);  // M30 is not M3
  CHECK_FALSE(m[4].deposition);
  // Summaries count layers only; this file has none.
  CHECK(io::layer_count(p) == 0);
  CHECK(io::word_values(p, "ESP").empty());
}

TEST_CASE("reader: malformed input names the line", "[io][gcode]") {
  try {
    io::parse_gcode("G1 X1\nG1 X1..2\n", {}, "part.gcode");
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(e.source() == "part.gcode");
    CHECK(e.field() == "line 2");
  }
  CHECK_THROWS_AS(io::parse_gcode("G20\n"), InputError);
  CHECK_THROWS_AS(io::parse_gcode("G1 X\n"), InputError);
  CHECK_THROWS_AS(io::parse_gcode("G1 *12\n"), InputError);
  CHECK_THROWS_AS(io::read_gcode_file("/nonexistent/x.gcode"), InputError);
}

TEST_CASE("reader: word ranges over deposition moves", "[io][gcode]") {
  std::string text = ";LAYER:0\nG0 X0 Y0 Z1\nM3\n";
  for (int i = 1; i <= 10; ++i)
    text += "G1 X" + std::to_string(i) + " Y0 Z1 ESP" + std::to_string(1.0 + 0.1 * i) + "\n";
  text += "M5\nG0 X0 Y0 Z1\n";
  const io::GcodeProgram p = io::parse_gcode(text);
  const io::WordRange r = io::word_range(p, "ESP");
  CHECK(r.count == 10);
  CHECK(r.min == Approx(1.1));
  CHECK(r.max == Approx(2.0));
  CHECK(io::word_values(p, "ESP").size() == 10);
  CHECK(io::word_range(p, "S").count == 0);
  CHECK(io::travel_length_mm(p) == Approx(11.0));  // 1 mm up from home, 10 mm back
}
