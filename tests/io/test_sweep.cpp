// Sweep files: parsing and validation, product / list expansion, ids, overrides → typed jobs.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "core/error.hpp"
#include "io/sweep.hpp"
#include "test_support.hpp"

using namespace vgrade;

namespace {

std::filesystem::path cube_folder() { return test::source_path("examples/graded-power"); }

io::Sweep sweep_of(const std::string& text) {
  return io::parse_sweep(text, "sweep.json", cube_folder());
}

/// The InputError's field of parsing `text`, or "<no error>".
std::string error_field(const std::string& text) {
  try {
    sweep_of(text);
  } catch (const InputError& e) {
    return e.field();
  }
  return "<no error>";
}

const char* kProduct = R"({
  "version": 1, "base_job": "job.json", "mode": "product",
  "axes": [
    {"path": "process.layer_height_mm", "values": [0.5, 1.0, 2.0]},
    {"path": "channels.power_w.fields[0].value_from", "range": {"from": 1200, "to": 1400, "step": 100}},
    {"path": "fields.voxel_mm", "range": {"from": 0.3, "to": 0.6, "step": 0.1}}
  ]
})";

}  // namespace

TEST_CASE("FNV-1a 64 matches the published test vectors", "[sweep]") {
  // From the FNV reference (Fowler, Noll, Vo): "" and "a" and "foobar".
  CHECK(io::hex64(io::fnv1a64("")) == "cbf29ce484222325");
  CHECK(io::hex64(io::fnv1a64("a")) == "af63dc4c8601ec8c");
  CHECK(io::hex64(io::fnv1a64("foobar")) == "85944171f73967e8");
  // Continuing a hash equals hashing the concatenation.
  CHECK(io::fnv1a64("bar", io::fnv1a64("foo")) == io::fnv1a64("foobar"));
  // mix64: MurmurHash3 fmix64 fixes 0; inputs one bit apart differ in about half the bits.
  CHECK(io::mix64(0) == 0);
  int total_flips = 0;
  for (int bit = 0; bit < 64; ++bit) {
    const std::uint64_t x = 0x0123456789abcdefull;
    total_flips += __builtin_popcountll(io::mix64(x) ^ io::mix64(x ^ (1ull << bit)));
  }
  CHECK(total_flips > 64 * 24);
  CHECK(total_flips < 64 * 40);
}

TEST_CASE("product sweeps expand to the Cartesian product, first axis slowest", "[sweep]") {
  const io::Sweep s = sweep_of(kProduct);
  REQUIRE(s.axes.size() == 3);
  CHECK(s.axes[0].values_json.size() == 3);
  // Integer range stays integral.
  CHECK(s.axes[1].values_json == std::vector<std::string>{"1200", "1300", "1400"});
  // Fractional range: 0.3 + k·0.1 rounded to 12 significant digits, the end included.
  CHECK(s.axes[2].values_json == std::vector<std::string>{"0.3", "0.4", "0.5", "0.6"});
  REQUIRE(s.variants.size() == 3u * 3u * 4u);
  // Mixed radix: index = ((a0 · 3) + a1) · 4 + a2.
  for (std::size_t i = 0; i < s.variants.size(); ++i) {
    const io::SweepVariant& v = s.variants[i];
    CHECK(v.index == i);
    REQUIRE(v.overrides.size() == 3);
    CHECK(v.overrides[0].value_json == s.axes[0].values_json[i / 12]);
    CHECK(v.overrides[1].value_json == s.axes[1].values_json[(i / 4) % 3]);
    CHECK(v.overrides[2].value_json == s.axes[2].values_json[i % 4]);
  }
  CHECK(s.base_job == (cube_folder() / "job.json").lexically_normal());
  CHECK(s.previews);
}

TEST_CASE("ids are stable, distinct, and depend only on the overrides", "[sweep]") {
  const io::Sweep a = sweep_of(kProduct);
  const io::Sweep b = sweep_of(kProduct);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < a.variants.size(); ++i) {
    CHECK(a.variants[i].id == b.variants[i].id);
    CHECK(a.variants[i].id.size() == 12);
    CHECK(a.variants[i].id.find_first_not_of("0123456789abcdef") == std::string::npos);
    ids.insert(a.variants[i].id);
    // The id is the mixed FNV-1a of the canonical overrides JSON.
    CHECK(a.variants[i].id ==
          io::hex64(io::mix64(io::fnv1a64(io::overrides_json(a.variants[i].overrides))))
              .substr(0, 12));
  }
  CHECK(ids.size() == a.variants.size());

  // Order of overrides does not matter; canonical JSON has sorted keys.
  std::vector<io::SweepOverride> o1{{"process.lead_mm", "1.5"}, {"fields.voxel_mm", "0.4"}};
  std::vector<io::SweepOverride> o2{{"fields.voxel_mm", "0.4"}, {"process.lead_mm", "1.5"}};
  CHECK(io::variant_id(o1) == io::variant_id(o2));
  CHECK(io::overrides_json(o1) == R"({"fields.voxel_mm":0.4,"process.lead_mm":1.5})");
  std::vector<io::SweepOverride> o3{{"fields.voxel_mm", "0.4"}, {"process.lead_mm", "1.25"}};
  CHECK(io::variant_id(o1) != io::variant_id(o3));
}

TEST_CASE("list sweeps: one variant per object; duplicates are refused", "[sweep]") {
  const io::Sweep s = sweep_of(R"({
    "version": 1, "base_job": "job.json", "mode": "list", "previews": false,
    "variants": [
      {"process.layer_height_mm": 1.0},
      {"process.layer_height_mm": 2.0, "process.perimeters": 1},
      {"output.dialect": "fdm"}
    ]
  })");
  REQUIRE(s.variants.size() == 3);
  CHECK_FALSE(s.previews);
  CHECK(s.variants[1].overrides.size() == 2);
  CHECK(s.variants[2].overrides[0].value_json == "\"fdm\"");
  CHECK(error_field(R"({"version": 1, "base_job": "job.json", "mode": "list",
    "variants": [{"process.perimeters": 1}, {"process.perimeters": 1}]})") == "variants[1]");
}

TEST_CASE("a number too large for a double is an input error, not a crash", "[sweep]") {
  // Found by fuzz_sweep: nlohmann throws out_of_range (not parse_error) for 74899e193360.
  CHECK(error_field(R"({"version": 1, "description": 74899e193360})") == "");
  CHECK_THROWS_WITH(sweep_of(R"({"version": 1, "description": 1e999})"),
                    Catch::Contains("number overflow"));
}

TEST_CASE("bad sweep files name the JSON path", "[sweep]") {
  const std::string head = R"({"version": 1, "base_job": "job.json", "mode": "product", )";
  CHECK(
      error_field(head + R"("axes": [{"path": "process.lead_mm", "values": [1]}], "extra": 1})") ==
      "extra");
  CHECK(error_field(head + R"("axes": [{"path": "process.lead_mm", "value": [1]}]})") ==
        "axes[0].value");
  CHECK(error_field(head + R"("axes": [{"path": "process..lead_mm", "values": [1]}]})") ==
        "axes[0].path");
  CHECK(error_field(head + R"("axes": [{"path": "parts[7].mesh", "values": ["x.stl"]}]})") ==
        "axes[0].path");
  CHECK(error_field(head + R"("axes": [{"path": "name[0]", "values": [1]}]})") == "axes[0].path");
  CHECK(error_field(head + R"("axes": [{"path": "process.lead_mm", "values": [1, 1]}]})") ==
        "axes[0].values[1]");
  CHECK(
      error_field(
          head +
          R"("axes": [{"path": "process.lead_mm", "range": {"from": 0, "to": 1, "step": 0}}]})") ==
      "axes[0].range.step");
  CHECK(error_field(head +
                    R"("axes": [{"path": "process.lead_mm", "range": {"from": 0, "to": 1}}]})") ==
        "axes[0].range");
  CHECK(
      error_field(
          head +
          R"("axes": [{"path": "process.lead_mm", "values": [1], "range": {"from": 0, "to": 1, "step": 1}}]})") ==
      "axes[0]");
  CHECK(error_field(head + R"("axes": []})") == "axes");
  CHECK(
      error_field(R"({"version": 2, "base_job": "job.json", "mode": "list", "variants": [{}]})") ==
      "version");
  CHECK(
      error_field(R"({"version": 1, "base_job": "nope.json", "mode": "list", "variants": [{}]})") ==
      "base_job");
  CHECK(error_field(R"({"version": 1, "base_job": "job.json", "mode": "zip", "variants": [{}]})") ==
        "mode");
  // Too many variants.
  io::SweepParseOptions small;
  small.max_variants = 10;
  CHECK_THROWS_AS(
      io::parse_sweep(
          head +
              R"("axes": [{"path": "process.lead_mm", "range": {"from": 0, "to": 1, "step": 0.01}}]})",
          "sweep.json", cube_folder(), small),
      InputError);
}

TEST_CASE("overrides reach the typed job; an invalid value fails only that variant", "[sweep]") {
  const io::Sweep s = sweep_of(R"({
    "version": 1, "base_job": "job.json", "mode": "list",
    "variants": [
      {"process.lead_mm": 0.75, "process.first_layer_height_mm": 0.3,
       "channels.power_w.fields[0].value_from": 1350, "fields.voxel_mm": 0.4},
      {"parts[0].transform.scale": 0}
    ]
  })");
  const io::Job job = io::variant_job(s, s.variants[0]);
  CHECK(job.process.lead_mm == 0.75);
  REQUIRE(job.process.first_layer_height_mm.has_value());  // a key the base job lacks
  CHECK(*job.process.first_layer_height_mm == 0.3);
  CHECK(job.sdf.voxel_mm == 0.4);
  REQUIRE(job.channels.size() == 1);
  CHECK(std::get<fields::RampField>(job.channels[0].fields[0].kind).value_from == 1350);
  // Relative mesh paths still resolve against the base job's folder.
  CHECK(std::filesystem::exists(job.parts[0].mesh));
  // The base job's untouched values survive.
  const io::Job base = io::load_job(cube_folder() / "job.json");
  CHECK(job.process.layer_height_mm == base.process.layer_height_mm);
  CHECK(job.name == base.name);

  try {
    io::variant_job(s, s.variants[1]);
    FAIL("scale 0 was accepted");
  } catch (const InputError& e) {
    CHECK(e.field() == "parts[0].transform.scale");
    CHECK(e.source().find(s.variants[1].id) != std::string::npos);
  }
}

TEST_CASE("apply_overrides walks objects and arrays and refuses what does not fit", "[sweep]") {
  const std::string job = R"({"a": {"b": [1, {"c": 2}]}, "d": 3})";
  CHECK(io::apply_overrides(job, {{"a.b[1].c", "5"}}, "j").find("\"c\": 5") != std::string::npos);
  CHECK(io::apply_overrides(job, {{"e.f", "true"}}, "j").find("\"f\": true") != std::string::npos);
  CHECK_THROWS_AS(io::apply_overrides(job, {{"a.b[2]", "1"}}, "j"), InputError);
  CHECK_THROWS_AS(io::apply_overrides(job, {{"d.x", "1"}}, "j"), InputError);
  CHECK_THROWS_AS(io::apply_overrides(job, {{"a[0]", "1"}}, "j"), InputError);
  CHECK_THROWS_AS(io::apply_overrides(job, {{"g[0]", "1"}}, "j"), InputError);
  CHECK_THROWS_AS(io::apply_overrides(job, {{"a.b]", "1"}}, "j"), InputError);
}

TEST_CASE("the base job is read with the job reader's JSON limits", "[sweep]") {
  // A key given twice behind an escape in the base job: the merged variant kept the last value
  // and parse_job never saw the duplicate.
  const std::filesystem::path dir = test::scratch_dir("sweep-base");
  std::filesystem::copy_file(cube_folder() / "box_20mm_cube.obj", dir / "box_20mm_cube.obj");
  {
    std::ofstream(dir / "job.json")
        << R"({"version": 1, "name": "b", "parts": [{"name": "cube", "role": "build", "mesh": )"
        << R"("box_20mm_cube.obj"}], "process": {"bead_width_mm": 1, "bead_width_m\u006d": 9}})";
  }
  const std::string text = R"({"version": 1, "base_job": "job.json", "mode": "product",
    "axes": [{"path": "process.layer_height_mm", "values": [0.5, 1.0]}]})";
  try {
    io::parse_sweep(text, "sweep.json", dir);
    FAIL("the duplicate was accepted");
  } catch (const InputError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(e.source() == "sweep.json");
    CHECK(e.field() == "base_job");
    CHECK(what.find("process.bead_width_mm") != std::string::npos);
    CHECK(what.find("key given twice") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}
