// The viewer page in headless Chromium (WebGL on SwiftShader): it opens without a console
// error, the oak leaf on the wall shows in ESP 1.5's colour where the leaf's segments are seen
// from the front, a click picks the segment under it and the page shows its values, and the
// layer range, path-type colours and lines mode draw what they say. Label `browser`;
// scripts/setup.sh installs chromium, so in CI these run (without it they print why they pass).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "support/chromium.hpp"
#include "support/view_browser.hpp"
#include "support/view_decode.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using vgrade::test::Chromium;
using vgrade::test::classify;
using vgrade::test::Shade;
using vgrade::test::tally_front;
using vgrade::test::have_chromium;
using vgrade::test::open_view_page;
using vgrade::test::page_url;
using vgrade::test::project_points;
using vgrade::test::quoted;
using vgrade::test::read_bytes;
using vgrade::test::RgbImage;

namespace {

/// The emboss-wall example run once with --view.
const fs::path& wall_page() {
  static const fs::path page = vgrade::test::example_view_page("emboss-wall", "browser-view");
  return page;
}

constexpr int kWidth = vgrade::test::kViewWidth, kHeight = vgrade::test::kViewHeight;

struct FrontSample {
  std::size_t segment;
  vgrade::Vec3 point;  ///< on the front face of the front bead, mid-segment, mid-layer
  bool leaf;           ///< ESP 1.5
};

/// Deposition segments of the bead nearest the viewer from the front (-Y), longer than 3 mm,
/// with a point on their outer face.
std::vector<FrontSample> front_samples(const vgrade::test::DecodedView& v) {
  const int esp = v.channel("esp"), width = v.channel("width");
  REQUIRE(esp >= 0);
  REQUIRE(width >= 0);
  double front_y = 1e300;
  for (std::size_t s = 0; s < v.segment_count(); ++s)
    if (v.flags[s] & 1) front_y = std::min({front_y, v.start[s].y, v.end[s].y});
  std::vector<FrontSample> out;
  std::size_t layer = 0;
  for (std::size_t s = 0; s < v.segment_count(); ++s) {
    while (v.layer_first[layer + 1] <= s) ++layer;
    if (!(v.flags[s] & 1)) continue;
    if (std::abs(v.start[s].y - front_y) > 1e-6 || std::abs(v.end[s].y - front_y) > 1e-6) continue;
    if (std::abs(v.end[s].x - v.start[s].x) < 3.0) continue;
    const double h = v.meta["layers"]["height_mm"][layer];
    const double w = v.channels[width][s];
    out.push_back({s,
                   {0.5 * (v.start[s].x + v.end[s].x), front_y - 0.5 * w, v.end[s].z - 0.5 * h},
                   v.channels[esp][s] == 1.5f});
  }
  return out;
}

}  // namespace

TEST_CASE("the wall's page shows the leaf in ESP 1.5's colour on the wall's face",
          "[browser][view]") {
  if (!have_chromium()) return;
  const fs::path& page = wall_page();
  const auto v = vgrade::test::decode_view_html(read_bytes(page));
  Chromium browser(kWidth, kHeight);
  const auto info =
      open_view_page(browser, page_url(page, "camera=front&meshes=0&panel=0&channel=esp"));
  CHECK(info["segments"] == v.segment_count());
  std::cout << "wall page: first frame " << info["timing"]["first_frame_ms"] << " ms after "
            << "navigation (decoded at " << info["timing"]["decoded_ms"] << " ms)\n";

  const std::vector<FrontSample> samples = front_samples(v);
  std::vector<vgrade::Vec3> points;
  for (const auto& s : samples) points.push_back(s.point);
  const nlohmann::json pixels = project_points(browser, points);
  const RgbImage shot = vgrade::test::decode_png(browser.screenshot_png());
  REQUIRE(shot.width == kWidth);
  REQUIRE(shot.height == kHeight);

  // Each front-bead segment shows its own value's colour at its middle.
  std::vector<bool> is_leaf;
  for (const auto& s : samples) is_leaf.push_back(s.leaf);
  const auto [leaf, leaf_warm, plain, plain_neutral] = tally_front(shot, pixels, is_leaf);
  INFO("leaf segments " << leaf << " (" << leaf_warm << " warm), others " << plain << " ("
                        << plain_neutral << " neutral)");
  REQUIRE(leaf > 50);
  REQUIRE(plain > 50);
  CHECK(leaf_warm >= 0.95 * leaf);
  CHECK(plain_neutral >= 0.95 * plain);

  // The warm region has the leaf's area: the ESP 1.5 length on the front bead times the layer
  // height, in pixels at the face's scale.
  const nlohmann::json scale_points =
      project_points(browser, {{0, samples[0].point.y, 75}, {100, samples[0].point.y, 75}});
  const double px_per_mm =
      std::abs(scale_points[1][0].get<double>() - scale_points[0][0].get<double>()) / 100.0;
  double leaf_area_mm2 = 0;
  std::size_t layer = 0;
  for (std::size_t s = 0; s < v.segment_count(); ++s) {
    while (v.layer_first[layer + 1] <= s) ++layer;
    if (!(v.flags[s] & 1) || v.channels[v.channel("esp")][s] != 1.5f) continue;
    if (std::abs(v.start[s].y - samples[0].point.y - 0.5 * v.channels[v.channel("width")][s]) >
        1e-6)
      continue;
    leaf_area_mm2 +=
        std::abs(v.end[s].x - v.start[s].x) * v.meta["layers"]["height_mm"][layer].get<double>();
  }
  std::size_t warm_pixels = 0;
  for (int y = 0; y < shot.height; ++y)
    for (int x = 0; x < shot.width; ++x) warm_pixels += classify(shot.at(x, y)) == Shade::Warm;
  const double expected = leaf_area_mm2 * px_per_mm * px_per_mm;
  INFO("warm pixels " << warm_pixels << ", the leaf's ESP 1.5 area " << leaf_area_mm2
                      << " mm² = " << expected << " px at " << px_per_mm << " px/mm");
  CHECK(leaf_area_mm2 > 1000);
  CHECK(warm_pixels > 0.85 * expected);
  CHECK(warm_pixels < 1.15 * expected);
}

TEST_CASE("a click on a segment picks it and the page shows its values", "[browser][view]") {
  if (!have_chromium()) return;
  const fs::path& page = wall_page();
  const auto v = vgrade::test::decode_view_html(read_bytes(page));
  Chromium browser(kWidth, kHeight);
  open_view_page(browser, page_url(page, "camera=front&panel=0"));
  // The README's segment: layer 34, x 45.701 → 59.612 on the front bead, ESP 1.50.
  const std::vector<FrontSample> samples = front_samples(v);
  const FrontSample* known = nullptr;
  for (const auto& s : samples)
    if (std::abs(v.start[s.segment].x - 45.701) < 1e-6 &&
        std::abs(v.end[s.segment].x - 59.612) < 1e-6 && std::abs(v.end[s.segment].z - 56.0) < 1e-6)
      known = &s;
  REQUIRE(known != nullptr);
  const nlohmann::json at = project_points(browser, {known->point});
  const double x = at[0][0], y = at[0][1];
  const nlohmann::json picked = browser.evaluate(
      "(() => { const p = vgradeView.pick(" + std::to_string(x) + ", " + std::to_string(y) +
      "); const cell = (k) => { const td = document.querySelector("
      "'#vg-pick-table tr[data-key=\"' + k + '\"] td'); return td ? td.textContent : null; };"
      " return {segment: p && p.segment, esp: p && p.values.esp, layer: p && p.layer,"
      " dom_esp: cell('channel:esp'), dom_layer: cell('layer'), dom_line: cell('line'),"
      " dom_width: cell('channel:width'), dom_to: cell('to')}; })()");
  INFO(picked.dump(1));
  CHECK(picked["segment"] == known->segment);
  CHECK(picked["esp"] == 1.5);
  CHECK(picked["layer"] == 34);
  CHECK(picked["dom_esp"] == "1.50 ratio");  // as the G-code writes it, with the job's unit
  CHECK(picked["dom_layer"].get<std::string>().rfind("34 (z 56.000 mm)", 0) == 0);
  CHECK(picked["dom_line"] == std::to_string(v.line[known->segment]) + " (G1)");
  CHECK(picked["dom_width"] == "6.000 mm");  // as `;WIDTH:` writes it
  CHECK(picked["dom_to"] == "(59.612, 3.000, 56.000) mm");
  // Again with the marker drawn over it: the marker is not pickable.
  CHECK(browser.evaluate("vgradeView.pick(" + std::to_string(x) + ", " + std::to_string(y) +
                         ").segment") == known->segment);
  // A real click (the browser's own mouse input) picks the same segment.
  browser.evaluate("vgradeView.pickSegment(-1); 0");
  browser.click(x, y);
  const nlohmann::json clicked = browser.evaluate(
      "new Promise(r => requestAnimationFrame(() => r(vgradeView.picked && "
      "vgradeView.picked.segment)))");
  CHECK(clicked == known->segment);
  // Empty background picks nothing.
  const nlohmann::json nothing = browser.evaluate("vgradeView.pick(3, 3)");
  CHECK(nothing.is_null());
  CHECK(browser.evaluate("document.getElementById('vg-pick').textContent") == "Nothing there.");
  CHECK(browser.console_errors().empty());
}

TEST_CASE("the layer range, path-type colours and lines draw what they say", "[browser][view]") {
  if (!have_chromium()) return;
  const fs::path& page = wall_page();
  const auto v = vgrade::test::decode_view_html(read_bytes(page));
  Chromium browser(kWidth, kHeight);
  open_view_page(browser, page_url(page, "camera=front&panel=0&meshes=0&layers=34"));
  // One layer: drawn pixels only in the rows of that layer's beads (x 0..175, y 0..12, z 54.4
  // ..56; from the front camera, above the layer, its top shows too).
  std::vector<vgrade::Vec3> corners;
  for (int c = 0; c < 8; ++c)
    corners.push_back({c & 1 ? 175.0 : 0.0, c & 2 ? 12.0 : 0.0, c & 4 ? 56.0 : 54.4});
  const nlohmann::json band = project_points(browser, corners);
  double top = 1e9, bottom = -1e9;
  for (const auto& p : band) {
    top = std::min(top, p[1].get<double>());
    bottom = std::max(bottom, p[1].get<double>());
  }
  RgbImage shot = vgrade::test::decode_png(browser.screenshot_png());
  std::size_t inside = 0, outside = 0;
  for (int y = 0; y < shot.height; ++y)
    for (int x = 0; x < shot.width; ++x) {
      if (classify(shot.at(x, y)) == Shade::Background) continue;
      (y >= top - 3 && y <= bottom + 3 ? inside : outside) += 1;
    }
  INFO("rows " << top << " .. " << bottom << ": " << inside << " drawn inside, " << outside
               << " outside");
  CHECK(inside > 1000);
  CHECK(outside == 0);

  // All layers by path type: the front bead in its type's colour.
  browser.evaluate(
      "vgradeView.setLayers(0, 1000); vgradeView.setChannel('type'); "
      "vgradeView.setCamera('front'); 0");
  shot = vgrade::test::decode_png(browser.screenshot_png());
  const std::vector<FrontSample> samples = front_samples(v);
  std::vector<vgrade::Vec3> points;
  for (const auto& s : samples) points.push_back(s.point);
  const nlohmann::json pixels = project_points(browser, points);
  std::size_t matching = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const int px = static_cast<int>(pixels[k][0].get<double>());
    const int py = static_cast<int>(pixels[k][1].get<double>());
    if (px < 0 || py < 0 || px >= shot.width || py >= shot.height) continue;
    const unsigned char* p = shot.at(px, py);
    const std::string kind = v.meta["kinds"][v.kind[samples[k].segment]];
    // outer_perimeter is orange (255, 140, 26), inset yellow (250, 210, 60), skeleton violet.
    const bool orange = p[0] > 200 && p[1] > 100 && p[1] < 170 && p[2] < 80;
    const bool yellow = p[0] > 200 && p[1] > 170 && p[2] < 110;
    const bool violet = p[2] > 200 && p[0] > 130 && p[1] < 140;
    matching += kind == "outer_perimeter" ? orange
                : kind == "inset"         ? yellow
                : kind == "skeleton"      ? violet
                                          : false;
  }
  INFO(matching << " of " << samples.size());
  CHECK(matching >= 0.95 * samples.size());

  // Lines instead of beads draw far fewer pixels; travel moves add some.
  auto drawn = [&] {
    const RgbImage s = vgrade::test::decode_png(browser.screenshot_png());
    std::size_t n = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) n += classify(s.at(x, y)) != Shade::Background;
    return n;
  };
  const std::size_t beads = drawn();
  browser.evaluate("vgradeView.setBeads(false); 0");
  const std::size_t lines = drawn();
  browser.evaluate("vgradeView.setTravel(true); vgradeView.setCamera('iso'); 0");
  const std::size_t with_travel = drawn();
  browser.evaluate("vgradeView.setTravel(false); 0");
  const std::size_t without_travel = drawn();
  INFO("beads " << beads << ", lines " << lines << ", iso with travel " << with_travel
                << ", without " << without_travel);
  CHECK(lines < beads / 2);
  CHECK(with_travel > without_travel);
  CHECK(browser.console_errors().empty());
  CHECK(browser.evaluate("vgradeView.errors.length") == 0);
}

TEST_CASE("Benchy's page opens, shows the leaf on the hull in ESP 1.5 and reports its time",
          "[view][slow]") {
  if (!have_chromium()) return;
  const fs::path dir = vgrade::test::scratch_dir("browser-benchy") / "out";
  const auto r = vgrade::test::run_vgrade(
      "run " + quoted(vgrade::test::source_path("examples/emboss-benchy/job.json")) + " -o " +
      quoted(dir) + " --view --no-previews -q");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const fs::path page = dir / "view.html";
  const auto v = vgrade::test::decode_view_html(read_bytes(page));
  // The whole build: 112 012 segments with outlines simplified to 0.01 mm (136 633 at 0.005 mm,
  // 140 000+ before the covers read simplified sections).
  REQUIRE(v.segment_count() > 105000);
  CHECK(fs::file_size(page) < 3'000'000);
  Chromium browser(kWidth, kHeight);
  const auto info = open_view_page(browser, page_url(page, "camera=front&meshes=0&panel=0"));
  std::cout << "Benchy page (" << fs::file_size(page) << " bytes, " << v.segment_count()
            << " segments): first frame " << info["timing"]["first_frame_ms"]
            << " ms after navigation, timing " << info["timing"].dump() << "\n";
  // A generous bound: SwiftShader on shared CI cores; docs/view.md has the measured figures.
  CHECK(info["timing"]["first_frame_ms"].get<double>() < 60000);

  // The outer-perimeter segments in ESP 1.5 that face the front camera show warm.
  const int esp = v.channel("esp");
  std::vector<std::size_t> leaf;
  std::vector<vgrade::Vec3> points;
  for (std::size_t s = 0; s < v.segment_count() && points.size() < 4000; ++s)
    if ((v.flags[s] & 1) && v.kind[s] == 0 && v.channels[esp][s] == 1.5f &&
        std::abs(v.end[s].x - v.start[s].x) > 0.3) {
      leaf.push_back(s);
      // the bead's outer face toward -Y, mid-layer
      points.push_back({0.5 * (v.start[s].x + v.end[s].x), 0.5 * (v.start[s].y + v.end[s].y) - 0.2,
                        v.end[s].z - 0.1});
    }
  REQUIRE(leaf.size() > 100);
  const nlohmann::json pixels = project_points(browser, points);
  const RgbImage shot = vgrade::test::decode_png(browser.screenshot_png());
  std::size_t warm = 0;
  for (std::size_t k = 0; k < leaf.size(); ++k) {
    const int x = static_cast<int>(pixels[k][0].get<double>()),
              y = static_cast<int>(pixels[k][1].get<double>());
    if (x >= 0 && y >= 0 && x < shot.width && y < shot.height)
      warm += classify(shot.at(x, y)) == Shade::Warm;
  }
  INFO(warm << " of " << leaf.size() << " leaf segments warm");
  // Some of them face away from -Y round the hull's curve, or sit behind others.
  CHECK(warm > 0.5 * leaf.size());
  CHECK(browser.console_errors().empty());
}
