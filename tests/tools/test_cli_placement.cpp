// `vgrade run` with the placement helper's face, up and mirror: a letter F placed on a wall,
// report.json's "placements" block against the transform worked out by hand, and the keys'
// refusals, which validate and run give alike.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "io/mesh_writer.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::quoted;
using vgrade::test::read_bytes;
using Json = nlohmann::ordered_json;

namespace {

/// A 60 x 8 x 40 mm wall with the letter F (scaled 3x, 3 mm thick) placed on its front face
/// (y = 0, facing -y) by a ray at x 30, z 20, sunk 3 mm (so the front bead, at y = 2, crosses
/// it); `place` entries override the place object. ESP 1.5 inside the F.
Json f_on_wall_job(const fs::path& dir, const Json& place_overrides) {
  vgrade::io::write_binary_stl(dir / "wall.stl", vgrade::test::make_box({0, 0, 0}, {60, 8, 40}));
  vgrade::io::write_binary_stl(dir / "f.stl", vgrade::test::make_letter_f());
  Json place = {{"onto", "wall"},
                {"ray", {{"origin", {30, -50, 20}}, {"direction", {0, 1, 0}}}},
                {"embed_depth_mm", 3.0}};
  for (auto it = place_overrides.begin(); it != place_overrides.end(); ++it)
    place[it.key()] = it.value();
  return {{"version", 1},
          {"name", "f-on-wall"},
          {"parts",
           {{{"name", "wall"}, {"role", "build"}, {"mesh", "wall.stl"}},
            {{"name", "f"},
             {"role", "child"},
             {"mesh", "f.stl"},
             {"transform", {{"scale", 3.0}}},
             {"place", place}}}},
          {"process",
           {{"layer_height_mm", 2.0},
            {"bead_width_mm", 4.0},
            {"perimeters", 1},
            {"infill_density", 0.0},
            {"top_solid_layers", 0},
            {"bottom_solid_layers", 0}}},
          {"output", {{"dialect", "ded-esp"}}},
          {"fields", {{"voxel_mm", 0.5}}},
          {"channels",
           {{"esp",
             {{"unit", "ratio"},
              {"nominal", 1.0},
              {"tolerance", 0.01},
              {"fields", {{{"name", "f"}, {"type", "region"}, {"mesh", "f"}, {"value", 1.5}}}}}}}}};
}

fs::path write_job(const fs::path& dir, const Json& place_overrides) {
  fs::create_directories(dir);
  const fs::path file = dir / "job.json";
  std::ofstream(file) << f_on_wall_job(dir, place_overrides).dump(2);
  return file;
}

struct Run {
  vgrade::test::CommandResult result;
  Json report;
  std::string gcode;
};

Run run_job(const fs::path& job, const fs::path& out) {
  Run r;
  r.result = vgrade::test::run_vgrade("run " + quoted(job) + " -o " + quoted(out) +
                                      " --no-previews -q");
  if (r.result.exit_code == 0) {
    r.report = Json::parse(read_bytes(out / "report.json"));
    r.gcode = read_bytes(out / "f-on-wall.gcode");
  }
  return r;
}

void check_vec(const Json& j, vgrade::Vec3 want) {
  REQUIRE(j.is_array());
  REQUIRE(j.size() == 3);
  CHECK(j[0].get<double>() == Approx(want.x).margin(1e-6));
  CHECK(j[1].get<double>() == Approx(want.y).margin(1e-6));
  CHECK(j[2].get<double>() == Approx(want.z).margin(1e-6));
}

}  // namespace

TEST_CASE("run: report.json gives the placement used, and mirror flips the F", "[tools][cli][placement]") {
  const fs::path root = vgrade::test::scratch_dir("cli-placement");
  const Run plain = run_job(write_job(root / "plain", {{"face", "-z"}, {"up", "+z"}}),
                            root / "out-plain");
  const Run mirrored = run_job(write_job(root / "mirrored", {{"mirror", true}}), root / "out-mirrored");
  INFO(plain.result.output << "\n" << mirrored.result.output);
  REQUIRE(plain.result.exit_code == 0);
  REQUIRE(mirrored.result.exit_code == 0);

  // By hand: seen from the front (looking along +y), the F's +x goes right (+x), its +y up
  // (+z), its readable +z side out (-y): linear part 3 · (x, -z, y). The bottom face's
  // centroid (the F's area centroid, 86/36 and 220/36 before scaling) lands 3 mm into the
  // wall at the hit point (30, 0, 20).
  const double cx = 86.0 / 36.0, cy = 220.0 / 36.0;
  for (const Run* run : {&plain, &mirrored}) {
    const bool mirror = run == &mirrored;
    INFO((mirror ? "mirrored" : "plain"));
    REQUIRE(run->report.contains("placements"));
    const Json& p = run->report["placements"];
    REQUIRE(p.size() == 1);
    const Json& f = p[0];
    CHECK(f["part"] == "f");
    CHECK(f["onto"] == "wall");
    if (mirror)
      CHECK(f["face_requested"] == "largest");
    else
      check_vec(f["face_requested"], {0, 0, -1});
    check_vec(f["face"], {0, 0, -1});
    CHECK(f["face_area_mm2"].get<double>() == Approx(36.0 * 9));
    check_vec(f["face_up"], {0, 1, 0});
    check_vec(f["contact_point"], {30, 0, 20});
    check_vec(f["surface_normal"], {0, -1, 0});
    check_vec(f["up"], {0, 0, 1});
    CHECK(f["mirrored"] == mirror);
    const Json& t = f["transform"];
    REQUIRE(t.size() == 3);
    const double sx = mirror ? -3.0 : 3.0;
    const double want[3][3] = {{sx, 0, 0}, {0, 0, -3}, {0, 3, 0}};
    double det = 0.0;
    for (int i = 0; i < 3; ++i) {
      REQUIRE(t[i].size() == 4);
      for (int k = 0; k < 3; ++k) CHECK(t[i][k].get<double>() == Approx(want[i][k]).margin(1e-6));
    }
    for (int i = 0; i < 3; ++i)
      det += want[0][i] * (want[1][(i + 1) % 3] * want[2][(i + 2) % 3] -
                           want[1][(i + 2) % 3] * want[2][(i + 1) % 3]);
    CHECK((det < 0) == mirror);
    const double centre[3] = {cx, cy, 0};
    const double hit[3] = {30, 3, 20};
    for (int i = 0; i < 3; ++i) {
      double v = t[i][3].get<double>();
      for (int k = 0; k < 3; ++k) v += t[i][k].get<double>() * centre[k];
      CHECK(v == Approx(hit[i]).margin(1e-5));
    }
  }
  // The F is embossed, and the mirrored F elsewhere on the wall, so the G-code differs.
  CHECK(plain.gcode.find("ESP1.50") != std::string::npos);
  CHECK(plain.gcode != mirrored.gcode);
  fs::remove_all(root);
}

TEST_CASE("validate and run refuse bad face, up and mirror values alike, naming the key",
          "[tools][cli][placement]") {
  const fs::path root = vgrade::test::scratch_dir("cli-placement-bad");
  struct Bad {
    const char* name;
    Json place;
    const char* key;
    const char* message;
  };
  const Bad bads[] = {
      {"up-along-normal", {{"up", "-y"}}, "parts[1].place.up", "along the surface normal"},
      {"up-zero", {{"up", {0, 0, 0}}}, "parts[1].place.up", "zero vector"},
      {"up-word", {{"up", "upwards"}}, "parts[1].place.up", "is not one of"},
      {"face-word", {{"face", "bottom"}}, "parts[1].place.face", "is not one of"},
      {"face-none", {{"face", {1, 1, 0}}}, "parts[1].place.face", "no flat face"},
      {"face-type", {{"face", 3}}, "parts[1].place.face", "expected one of"},
      {"mirror-type", {{"mirror", "yes"}}, "parts[1].place.mirror", "expected true or false"},
  };
  for (const Bad& bad : bads) {
    INFO(bad.name);
    const fs::path job = write_job(root / bad.name, bad.place);
    const auto v = vgrade::test::run_vgrade("validate " + quoted(job));
    const Run r = run_job(job, root / bad.name / "out");
    INFO(v.output << "\n" << r.result.output);
    CHECK(v.exit_code == 2);
    CHECK(r.result.exit_code == 2);
    for (const std::string& out : {v.output, r.result.output}) {
      CHECK(out.find(bad.key) != std::string::npos);
      CHECK(out.find(bad.message) != std::string::npos);
    }
  }
  fs::remove_all(root);
}
