#include "render/raster.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace vgrade::render {

namespace {

// 5×7 glyphs, one byte per row, bit 4 = leftmost pixel.
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};

constexpr Glyph kFont[] = {
    {'0', {0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110}},
    {'1', {0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'2', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'3', {0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110}},
    {'4', {0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010}},
    {'5', {0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110}},
    {'6', {0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110}},
    {'7', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000}},
    {'8', {0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110}},
    {'9', {0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100}},
    {'A', {0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'B', {0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110}},
    {'C', {0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'D', {0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100}},
    {'E', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111}},
    {'F', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'G', {0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111}},
    {'H', {0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'I', {0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'J', {0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'K', {0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001}},
    {'L', {0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111}},
    {'M', {0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001}},
    {'N', {0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001}},
    {'O', {0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'P', {0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'Q', {0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101}},
    {'R', {0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001}},
    {'S', {0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110}},
    {'T', {0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'U', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'V', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'W', {0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010}},
    {'X', {0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001}},
    {'Y', {0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100}},
    {'Z', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111}},
    {' ', {0, 0, 0, 0, 0, 0, 0}},
    {'.', {0, 0, 0, 0, 0, 0b01100, 0b01100}},
    {',', {0, 0, 0, 0, 0b01100, 0b00100, 0b01000}},
    {'-', {0, 0, 0, 0b11111, 0, 0, 0}},
    {'+', {0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0}},
    {'_', {0, 0, 0, 0, 0, 0, 0b11111}},
    {':', {0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0}},
    {'/', {0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0}},
    {'%', {0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011}},
    {'(', {0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010}},
    {')', {0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000}},
    {'=', {0, 0, 0b11111, 0, 0b11111, 0, 0}},
    {'?', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100}},
};

const Glyph& glyph_for(char c) {
  if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  for (const Glyph& g : kFont)
    if (g.c == c) return g;
  return kFont[sizeof kFont / sizeof kFont[0] - 1];  // '?'
}

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return length(p - (a + ab * t));
}

std::uint8_t mix(std::uint8_t under, std::uint8_t over, double a) {
  return static_cast<std::uint8_t>(std::lround(under * (1.0 - a) + over * a));
}

// Pixel box [x0, x1) × [y0, y1) of everything within `pad` of the points, clipped to the canvas.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int w() const { return x1 - x0; }
  int h() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

template <class Points>
PixelBox box_of(const Points& points, double pad, int width, int height) {
  double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
  for (const Vec2& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    minx = std::min(minx, p.x);
    miny = std::min(miny, p.y);
    maxx = std::max(maxx, p.x);
    maxy = std::max(maxy, p.y);
  }
  PixelBox b;
  if (minx > maxx) return b;
  b.x0 = static_cast<int>(std::clamp(std::floor(minx - pad), 0.0, static_cast<double>(width)));
  b.y0 = static_cast<int>(std::clamp(std::floor(miny - pad), 0.0, static_cast<double>(height)));
  b.x1 = static_cast<int>(std::clamp(std::ceil(maxx + pad) + 1, 0.0, static_cast<double>(width)));
  b.y1 = static_cast<int>(std::clamp(std::ceil(maxy + pad) + 1, 0.0, static_cast<double>(height)));
  return b;
}

/// The columns [first, second) of pixel row y (centre y + 0.5), within [lo, hi), whose centres
/// can lie closer than `reach` to the segment a–b: per row only the capsule's span, not the
/// segment's whole bounding box (a long diagonal line touches O(length) pixels, not
/// O(length²)). A superset of the pixels in reach, so callers' per-pixel tests decide as before.
std::pair<int, int> capsule_row(Vec2 a, Vec2 b, double reach, int y, int lo, int hi) {
  if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y))
    return {0, 0};
  const double r = reach + 1e-6;  // rounding margin: stay a superset
  const double yc = y + 0.5, dy = b.y - a.y;
  double ta = 0.0, tb = 1.0;
  if (dy != 0.0) {
    double t0 = (yc - r - a.y) / dy, t1 = (yc + r - a.y) / dy;
    if (t0 > t1) std::swap(t0, t1);
    ta = std::max(0.0, t0);
    tb = std::min(1.0, t1);
    if (ta > tb) return {0, 0};
  } else if (std::fabs(yc - a.y) >= r) {
    return {0, 0};
  }
  const double xa = a.x + (b.x - a.x) * ta, xb = a.x + (b.x - a.x) * tb;
  const double first = std::floor(std::min(xa, xb) - r - 0.5);
  const double last = std::ceil(std::max(xa, xb) + r - 0.5) + 1.0;
  return {static_cast<int>(std::clamp(first, static_cast<double>(lo), static_cast<double>(hi))),
          static_cast<int>(std::clamp(last, static_cast<double>(lo), static_cast<double>(hi)))};
}

}  // namespace

View fit_view(Vec2 min_mm, Vec2 max_mm, int width_px, int height_px, int margin_px) {
  View v;
  v.min_mm = min_mm;
  v.height_px = height_px;
  const double w_mm = max_mm.x - min_mm.x, h_mm = max_mm.y - min_mm.y;
  const double avail_w = std::max(1, width_px - 2 * margin_px);
  const double avail_h = std::max(1, height_px - 2 * margin_px);
  if (!(w_mm > 0) && !(h_mm > 0)) {
    v.px_per_mm = 1.0;
  } else {
    const double sx = w_mm > 0 ? avail_w / w_mm : 1e300;
    const double sy = h_mm > 0 ? avail_h / h_mm : 1e300;
    v.px_per_mm = std::min(sx, sy);
  }
  v.offset_px = {margin_px + 0.5 * (avail_w - std::max(0.0, w_mm) * v.px_per_mm),
                 margin_px + 0.5 * (avail_h - std::max(0.0, h_mm) * v.px_per_mm)};
  return v;
}

Canvas::Canvas(int width_px, int height_px, Rgb background) {
  if (width_px <= 0 || height_px <= 0 || width_px > 16384 || height_px > 16384)
    throw InputError("canvas", "",
                     "size " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                         " is outside 1..16384");
  image_ = Image8(width_px, height_px, 3);
  for (std::size_t i = 0; i < image_.pixels.size(); i += 3) {
    image_.pixels[i] = background.r;
    image_.pixels[i + 1] = background.g;
    image_.pixels[i + 2] = background.b;
  }
}

Rgb Canvas::pixel(int x, int y) const {
  if (x < 0 || y < 0 || x >= width() || y >= height()) return {};
  const std::uint8_t* p = image_.at(x, y);
  return {p[0], p[1], p[2]};
}

void Canvas::set_pixel(int x, int y, Rgb color) {
  if (x < 0 || y < 0 || x >= width() || y >= height()) return;
  std::uint8_t* p = image_.at(x, y);
  p[0] = color.r;
  p[1] = color.g;
  p[2] = color.b;
}

void Canvas::blend_pixel(int x, int y, Rgb color, double coverage) {
  if (x < 0 || y < 0 || x >= width() || y >= height() || !(coverage > 0)) return;
  if (coverage >= 1.0) return set_pixel(x, y, color);
  std::uint8_t* p = image_.at(x, y);
  p[0] = mix(p[0], color.r, coverage);
  p[1] = mix(p[1], color.g, coverage);
  p[2] = mix(p[2], color.b, coverage);
}

void Canvas::fill_rect(int x0, int y0, int x1, int y1, Rgb color) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, width());
  y1 = std::min(y1, height());
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) set_pixel(x, y, color);
}

void Canvas::accumulate_segment(std::vector<float>& coverage, int x0, int y0, int w, int h, Vec2 a,
                                Vec2 b, double half_width) const {
  const std::array<Vec2, 2> ends{a, b};
  const PixelBox box = box_of(ends, half_width + 1.0, width(), height());
  for (int y = std::max(box.y0, y0); y < std::min(box.y1, y0 + h); ++y) {
    const auto [xs, xe] = capsule_row(a, b, half_width + 0.5, y, std::max(box.x0, x0),
                                      std::min(box.x1, x0 + w));
    for (int x = xs; x < xe; ++x) {
      const double d = distance_to_segment({x + 0.5, y + 0.5}, a, b);
      const float c = static_cast<float>(std::clamp(half_width + 0.5 - d, 0.0, 1.0));
      float& slot = coverage[static_cast<std::size_t>(y - y0) * w + (x - x0)];
      slot = std::max(slot, c);
    }
  }
}

void Canvas::blend_coverage(const std::vector<float>& coverage, int x0, int y0, int w, int h,
                            Rgb color) {
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      blend_pixel(x0 + x, y0 + y, color, coverage[static_cast<std::size_t>(y) * w + x]);
}

void Canvas::draw_line(Vec2 a, Vec2 b, double width_px, Rgb color) {
  draw_line(a, b, width_px, color, 0, height());
}

void Canvas::draw_line(Vec2 a, Vec2 b, double width_px, Rgb color, int row_begin, int row_end) {
  // One segment cannot overlap itself, so it blends directly (no coverage buffer; previews
  // draw one call per toolpath segment).
  if (!(width_px > 0)) return;
  const double half = 0.5 * width_px;
  const std::array<Vec2, 2> ends{a, b};
  const PixelBox box = box_of(ends, half + 1.0, width(), height());
  const Vec2 ab = b - a;
  const double len2 = dot(ab, ab);
  const double inv_len2 = len2 > 0 ? 1.0 / len2 : 0.0;
  const double reach = half + 0.5;  // beyond this distance the coverage is 0
  const int y_end = std::min(box.y1, row_end);
  for (int y = std::max(box.y0, row_begin); y < y_end; ++y) {
    const auto [xs, xe] = capsule_row(a, b, reach, y, box.x0, box.x1);
    const std::uint8_t* row = image_.at(0, y);
    for (int x = xs; x < xe; ++x) {
      // Blending a colour over itself leaves it as it is: skip the arithmetic (a part's every
      // layer drawn onto one emboss map paints most pixels many times over).
      const std::uint8_t* px = row + 3 * static_cast<std::size_t>(x);
      if (px[0] == color.r && px[1] == color.g && px[2] == color.b) continue;
      const Vec2 ap{x + 0.5 - a.x, y + 0.5 - a.y};
      const double t = std::clamp(dot(ap, ab) * inv_len2, 0.0, 1.0);
      const Vec2 off = ap - ab * t;
      const double d2 = dot(off, off);
      if (!(d2 < reach * reach)) continue;
      blend_pixel(x, y, color, std::min(reach - std::sqrt(d2), 1.0));
    }
  }
}

void Canvas::draw_polyline(std::span<const Vec2> points, double width_px, Rgb color, bool closed) {
  if (points.empty() || !(width_px > 0)) return;
  const double half = 0.5 * width_px;
  const PixelBox box = box_of(points, half + 1.0, width(), height());
  if (box.empty()) return;
  std::vector<float> coverage(static_cast<std::size_t>(box.w()) * box.h(), 0.0f);
  for (std::size_t i = 0; i + 1 < points.size(); ++i)
    accumulate_segment(coverage, box.x0, box.y0, box.w(), box.h(), points[i], points[i + 1], half);
  if (points.size() == 1)
    accumulate_segment(coverage, box.x0, box.y0, box.w(), box.h(), points[0], points[0], half);
  if (closed && points.size() > 2)
    accumulate_segment(coverage, box.x0, box.y0, box.w(), box.h(), points.back(), points.front(),
                       half);
  blend_coverage(coverage, box.x0, box.y0, box.w(), box.h(), color);
}

void Canvas::fill_polygon(std::span<const Polygon> rings, Rgb color) {
  std::vector<Vec2> all;
  for (const Polygon& r : rings) all.insert(all.end(), r.begin(), r.end());
  const PixelBox box = box_of(all, 1.0, width(), height());
  if (box.empty()) return;
  constexpr int kSub = 4;
  std::vector<float> coverage(static_cast<std::size_t>(box.w()) * box.h(), 0.0f);
  std::vector<double> xs;
  for (int y = box.y0; y < box.y1; ++y) {
    float* row = coverage.data() + static_cast<std::size_t>(y - box.y0) * box.w();
    for (int s = 0; s < kSub; ++s) {
      const double yc = y + (s + 0.5) / kSub;
      xs.clear();
      for (const Polygon& ring : rings) {
        const std::size_t n = ring.size();
        if (n < 3) continue;
        for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
          const Vec2 p = ring[j], q = ring[i];
          if ((p.y <= yc) != (q.y <= yc)) {  // half-open: each vertex counted once
            const double x = p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y);
            if (std::isfinite(x)) xs.push_back(x);
          }
        }
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        const double xa =
            std::clamp(xs[k], static_cast<double>(box.x0), static_cast<double>(box.x1));
        const double xb =
            std::clamp(xs[k + 1], static_cast<double>(box.x0), static_cast<double>(box.x1));
        if (!(xb > xa)) continue;
        const int ia = static_cast<int>(std::floor(xa)), ib = static_cast<int>(std::floor(xb));
        const float w = 1.0f / kSub;
        if (ia == ib) {
          if (ia < box.x1) row[ia - box.x0] += static_cast<float>(xb - xa) * w;
          continue;
        }
        row[ia - box.x0] += static_cast<float>(ia + 1 - xa) * w;
        for (int i = ia + 1; i < ib; ++i) row[i - box.x0] += w;
        if (ib < box.x1) row[ib - box.x0] += static_cast<float>(xb - ib) * w;
      }
    }
  }
  blend_coverage(coverage, box.x0, box.y0, box.w(), box.h(), color);
}

void Canvas::draw_text(int x, int y, std::string_view text, Rgb color, int scale) {
  scale = std::max(scale, 1);
  int pen = x;
  for (char c : text) {
    const Glyph& g = glyph_for(c);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g.rows[static_cast<std::size_t>(row)] & (1u << (kGlyphWidth - 1 - col)))
          fill_rect(pen + col * scale, y + row * scale, pen + (col + 1) * scale,
                    y + (row + 1) * scale, color);
    pen += kGlyphAdvance * scale;
  }
}

int Canvas::text_width(std::string_view text, int scale) {
  scale = std::max(scale, 1);
  if (text.empty()) return 0;
  return static_cast<int>(text.size()) * kGlyphAdvance * scale -
         (kGlyphAdvance - kGlyphWidth) * scale;
}

void Canvas::write_png(const std::filesystem::path& path) const { render::write_png(path, image_); }

}  // namespace vgrade::render
