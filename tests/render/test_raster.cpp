#include <catch2/catch.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "render/colormap.hpp"
#include "render/png_writer.hpp"
#include "render/raster.hpp"
#include "test_support.hpp"

using namespace vgrade;
using render::Rgb;

namespace {
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kBlack{0, 0, 0};

// Total ink of black drawn on white, in pixels (1 = one fully covered pixel).
double ink(const render::Canvas& c) {
  double sum = 0;
  for (int y = 0; y < c.height(); ++y)
    for (int x = 0; x < c.width(); ++x) sum += (255 - c.pixel(x, y).r) / 255.0;
  return sum;
}

// Relative luminance (Rec. 709 weights on sRGB-decoded values).
double luminance(Rgb c) {
  auto lin = [](std::uint8_t v) {
    const double s = v / 255.0;
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
  };
  return 0.2126 * lin(c.r) + 0.7152 * lin(c.g) + 0.0722 * lin(c.b);
}
}  // namespace

TEST_CASE("Thick lines cover the pixels within half the width", "[io][raster]") {
  render::Canvas c(64, 40, kWhite);
  c.draw_line({10.5, 20.5}, {50.5, 20.5}, 3.0, kBlack);
  for (int y : {19, 20, 21}) CHECK(c.pixel(30, y) == kBlack);  // distance ≤ 1 from the axis
  CHECK(c.pixel(30, 17) == kWhite);
  CHECK(c.pixel(30, 23) == kWhite);
  CHECK(c.pixel(5, 20) == kWhite);
  // Round caps: the end pixel is covered, 3 px beyond is not.
  CHECK(c.pixel(51, 20) == kBlack);
  CHECK(c.pixel(54, 20) == kWhite);
  // Area ≈ 40 × 3 + π 1.5² (capsule), within anti-aliasing error.
  CHECK(ink(c) == Approx(40 * 3 + M_PI * 1.5 * 1.5).margin(4.0));

  // A polyline with a sharp joint is not blended twice at the joint.
  render::Canvas a(40, 40, kWhite), b(40, 40, kWhite);
  const std::vector<Vec2> bent = {{5.5, 5.5}, {30.5, 5.5}, {30.5, 30.5}};
  a.draw_polyline(bent, 2.0, Rgb{100, 100, 100});
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) REQUIRE(a.pixel(x, y).r >= 100);  // never darker than the ink
  b.draw_line(bent[0], bent[1], 2.0, Rgb{100, 100, 100});
  CHECK(b.pixel(30, 15) == kWhite);
}

TEST_CASE("Polygon fill: exact area with anti-aliased edges, holes stay empty", "[io][raster]") {
  render::Canvas c(64, 48, kWhite);
  const std::vector<Polygon> rect = {{{10.25, 10.0}, {30.75, 10.0}, {30.75, 20.0}, {10.25, 20.0}}};
  c.fill_polygon(rect, kBlack);
  CHECK(ink(c) == Approx(20.5 * 10.0).margin(0.5));
  CHECK(c.pixel(20, 15) == kBlack);
  CHECK(c.pixel(10, 15).r == 64);  // 3/4 covered edge pixel: 255 · (1 − 0.75)
  CHECK(c.pixel(40, 15) == kWhite);

  render::Canvas t(64, 64, kWhite);
  const std::vector<Polygon> tri = {{{4, 4}, {60, 4}, {4, 60}}};
  t.fill_polygon(tri, kBlack);
  CHECK(ink(t) == Approx(0.5 * 56 * 56).margin(2.0));

  render::Canvas h(64, 64, kWhite);
  Polygon outer = {{8, 8}, {56, 8}, {56, 56}, {8, 56}};
  Polygon hole = {{24, 24}, {24, 40}, {40, 40}, {40, 24}};  // clockwise
  const std::vector<Polygon> ring = {outer, hole};
  h.fill_polygon(ring, kBlack);
  CHECK(h.pixel(32, 32) == kWhite);
  CHECK(h.pixel(12, 32) == kBlack);
  CHECK(ink(h) == Approx(48.0 * 48.0 - 16.0 * 16.0).margin(1.0));

  // Degenerate input draws nothing and does not crash: NaN vertices, rings off the canvas.
  render::Canvas n(16, 16, kWhite);
  const std::vector<Polygon> bad = {{{2, 2}, {std::nan(""), 9}, {9, 9}},
                                    {{-1e9, -1e9}, {-1e9 + 1, -1e9}, {-1e9, -1e9 + 1}}};
  n.fill_polygon(bad, kBlack);
  n.draw_line({std::nan(""), 0}, {5, 5}, 2.0, kBlack);
  CHECK(ink(n) < 50.0);
}

TEST_CASE("View maps millimetres onto pixels with y up", "[io][raster]") {
  const render::View v = render::fit_view({-10, 0}, {10, 5}, 220, 100, 10);
  // 200 px for 20 mm wide, 80 px for 5 mm high → 10 px/mm (width-bound), centred vertically.
  CHECK(v.px_per_mm == Approx(10.0));
  const Vec2 lo = v.to_px({-10, 0}), hi = v.to_px({10, 5});
  CHECK(lo.x == Approx(10.0));
  CHECK(hi.x == Approx(210.0));
  CHECK(lo.y > hi.y);  // y flipped
  CHECK(lo.y - hi.y == Approx(50.0));
  CHECK(0.5 * (lo.y + hi.y) == Approx(50.0));
}

TEST_CASE("Bitmap font draws known glyph pixels", "[io][raster]") {
  render::Canvas c(80, 20, kWhite);
  c.draw_text(0, 0, "0", kBlack);
  CHECK(c.pixel(0, 0) == kWhite);  // "0" top row is .###.
  CHECK(c.pixel(1, 0) == kBlack);
  CHECK(c.pixel(4, 0) == kWhite);
  CHECK(c.pixel(0, 1) == kBlack);
  CHECK(render::Canvas::text_width("ESP 1.5") == 7 * 6 - 1);
  CHECK(render::Canvas::text_width("-", 2) == 10);

  render::Canvas lower(40, 10, kWhite), upper(40, 10, kWhite);
  lower.draw_text(1, 1, "esp", kBlack);
  upper.draw_text(1, 1, "ESP", kBlack);
  CHECK(lower.image().pixels == upper.image().pixels);
  render::Canvas scaled(40, 20, kWhite);
  scaled.draw_text(0, 0, "-", kBlack, 2);
  CHECK(scaled.pixel(0, 6) == kBlack);  // row 3 of the glyph, scaled ×2
  CHECK(scaled.pixel(9, 7) == kBlack);
  CHECK(scaled.pixel(0, 5) == kWhite);
}

TEST_CASE("Colour maps: viridis endpoints and monotonic lightness, symmetric diverging",
          "[io][colormap]") {
  CHECK(render::viridis(0.0) == Rgb{68, 1, 84});
  CHECK(render::viridis(1.0) == Rgb{253, 231, 37});
  CHECK(render::viridis(-3.0) == render::viridis(0.0));
  CHECK(render::viridis(std::nan("")) == render::viridis(0.0));
  CHECK(render::viridis(5.0) == render::viridis(1.0));
  double previous = -1;
  for (int i = 0; i <= 64; ++i) {
    const double l = luminance(render::viridis(i / 64.0));
    REQUIRE(l > previous);
    previous = l;
  }
  CHECK(render::diverging(0.0) == Rgb{59, 76, 192});
  CHECK(render::diverging(1.0) == Rgb{180, 4, 38});
  CHECK(render::diverging(0.5) == Rgb{221, 221, 221});
  for (int i = 0; i < 32; ++i) {
    const double t = i / 64.0;
    CHECK(luminance(render::diverging(t)) <
          luminance(render::diverging(t + 1 / 64.0)));  // rising to the middle
    CHECK(luminance(render::diverging(t)) == Approx(luminance(render::diverging(1 - t))).epsilon(0.15));
  }

  const render::ColorScale sdf = render::signed_distance_scale(2.0);
  CHECK(sdf(0.0) == Rgb{221, 221, 221});
  CHECK(sdf(-2.0) == render::diverging(0.0));
  CHECK(sdf(-9.0) == render::diverging(0.0));
  CHECK(sdf(1.0) == render::diverging(0.75));
  CHECK(sdf(std::nan("")) == sdf.nan_color);
  render::ColorScale flat;
  flat.min_value = flat.max_value = 3.0;
  CHECK(flat.position(3.0) == 0.5);
}

TEST_CASE("Legend bar: max at the top, min at the bottom, labelled ticks", "[io][colormap]") {
  render::ColorScale scale;
  scale.min_value = 1.0;
  scale.max_value = 1.5;
  render::LegendOptions opts;
  opts.label = "esp";
  opts.ticks = 6;
  opts.decimals = 1;
  const int w = render::legend_width_px(scale, opts);
  CHECK(w == opts.bar_width_px + 7 + render::Canvas::text_width("1.0"));
  render::Canvas c(80, 140, kWhite);
  render::draw_legend(c, 10, 20, 100, scale, opts);
  CHECK(c.pixel(15, 20) == scale(1.5 - 0.5 * 0.5 / 100));
  CHECK(c.pixel(15, 119) == scale(1.0 + 0.5 * 0.5 / 100));
  // The middle of the bar is the middle of the map.
  const Rgb mid = c.pixel(15, 69);
  const Rgb expected = render::viridis(0.505);
  CHECK(std::abs(mid.g - expected.g) <= 2);
  // Tick labels to the right of the bar: some ink in the label column at the top tick.
  int dark = 0;
  for (int y = 14; y < 27; ++y)
    for (int x = 10 + opts.bar_width_px + 7; x < 10 + w; ++x) dark += c.pixel(x, y) == kBlack;
  CHECK(dark > 5);
  // Signed scales mark positive ticks with '+': the top label of [-2, 2] starts with a '+'
  // glyph (its centre column is inked on glyph row 1, where a '2' has a gap).
  render::LegendOptions signed_opts;
  signed_opts.decimals = 1;
  render::Canvas s(80, 140, kWhite);
  render::draw_legend(s, 10, 20, 100, render::signed_distance_scale(2.0), signed_opts);
  const int label_x = 10 + signed_opts.bar_width_px + 7;
  CHECK(s.pixel(label_x + 2, 20 - 3 + 1) == kBlack);
  CHECK(s.pixel(label_x + 2, 119 - 3 + 1) == kWhite);  // bottom label "-2.0": a bare minus
  CHECK(s.pixel(label_x + 2, 119 - 3 + 3) == kBlack);

  // Same drawing calls, same PNG bytes.
  render::Canvas d(80, 140, kWhite);
  render::draw_legend(d, 10, 20, 100, scale, opts);
  CHECK(render::encode_png(c.image()) == render::encode_png(d.image()));
}

namespace {
// draw_line as specified, pixel by pixel over the whole canvas: coverage min(r − d, 1) within
// r = width/2 + 0.5 of the segment, blended over what is there.
void reference_line(render::Canvas& c, Vec2 a, Vec2 b, double width_px, Rgb color) {
  const Vec2 ab = b - a;
  const double len2 = dot(ab, ab);
  const double inv_len2 = len2 > 0 ? 1.0 / len2 : 0.0;
  const double reach = 0.5 * width_px + 0.5;
  for (int y = 0; y < c.height(); ++y)
    for (int x = 0; x < c.width(); ++x) {
      const Vec2 ap{x + 0.5 - a.x, y + 0.5 - a.y};
      const double t = std::clamp(dot(ap, ab) * inv_len2, 0.0, 1.0);
      const Vec2 off = ap - ab * t;
      const double d2 = dot(off, off);
      if (d2 < reach * reach) c.blend_pixel(x, y, color, std::min(reach - std::sqrt(d2), 1.0));
    }
}
}  // namespace

TEST_CASE("Overdrawn lines match the per-pixel definition; bands drawn apart match the whole",
          "[io][raster]") {
  // Many overlapping strokes in few colours: most pixels get the same colour blended over
  // itself again, which draw_line skips; the pixels must not change for it.
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> pos(-5.0, 85.0), wid(0.3, 6.0);
  const std::array<Rgb, 3> colours{Rgb{205, 205, 205}, Rgb{20, 90, 200}, Rgb{205, 205, 205}};
  struct Stroke {
    Vec2 a, b;
    double w;
    Rgb c;
  };
  std::vector<Stroke> strokes;
  for (int i = 0; i < 600; ++i) {
    const Vec2 a{pos(rng), pos(rng)};
    const Vec2 b = i % 7 == 0 ? a : Vec2{a.x + 0.25 * (pos(rng) - 40), a.y + 0.25 * (pos(rng) - 40)};
    strokes.push_back({a, b, wid(rng), colours[static_cast<std::size_t>(i) % 3]});
  }
  render::Canvas fast(80, 70, kWhite), slow(80, 70, kWhite), banded(80, 70, kWhite);
  for (const Stroke& s : strokes) {
    fast.draw_line(s.a, s.b, s.w, s.c);
    reference_line(slow, s.a, s.b, s.w, s.c);
  }
  for (int y0 = 0; y0 < banded.height(); y0 += 9)  // band by band, each with every stroke
    for (const Stroke& s : strokes) banded.draw_line(s.a, s.b, s.w, s.c, y0, y0 + 9);
  CHECK(fast.image().pixels == slow.image().pixels);
  CHECK(banded.image().pixels == fast.image().pixels);
  // Not vacuous: both colours and blends show.
  std::set<std::array<std::uint8_t, 3>> seen;
  for (int y = 0; y < fast.height(); ++y)
    for (int x = 0; x < fast.width(); ++x) {
      const Rgb p = fast.pixel(x, y);
      seen.insert({p.r, p.g, p.b});
    }
  CHECK(seen.size() > 20);
}
