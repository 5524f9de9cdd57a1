#pragma once
/// \file raster.hpp
/// A small RGB canvas for previews: anti-aliased thick lines, anti-aliased polygon fill, and
/// text in a built-in 5×7 bitmap font. Pure arithmetic, no global state, so the same drawing
/// calls give the same pixels (and, through png_writer, the same file bytes).
///
/// Pixel coordinates: x to the right, y downwards, pixel (i, j) covers [i, i+1) × [j, j+1), so
/// its centre is (i + 0.5, j + 0.5). Use View to map millimetres (y up) into pixels.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/geometry.hpp"
#include "render/png_writer.hpp"

namespace vgrade::render {

/// An 8-bit sRGB colour.
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  friend constexpr bool operator==(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
};

/// Maps a millimetre rectangle (y up) onto pixels (y down), keeping the aspect ratio.
struct View {
  Vec2 min_mm{};  ///< world point shown at the lower-left of the fitted area
  double px_per_mm = 1.0;
  Vec2 offset_px{};  ///< pixel position of min_mm before the y flip
  int height_px = 0;

  Vec2 to_px(Vec2 mm) const {
    return {offset_px.x + (mm.x - min_mm.x) * px_per_mm,
            height_px - (offset_px.y + (mm.y - min_mm.y) * px_per_mm)};
  }
};

/// The view that fits [min_mm, max_mm] into a width × height image with `margin_px` on every
/// side, centred, same scale on both axes. A degenerate rectangle gets 1 px/mm.
View fit_view(Vec2 min_mm, Vec2 max_mm, int width_px, int height_px, int margin_px = 8);

/// An RGB image being drawn on.
class Canvas {
 public:
  /// Font cell: glyphs are 5 × 7 pixels, advanced by 6 (times the scale).
  static constexpr int kGlyphWidth = 5;
  static constexpr int kGlyphHeight = 7;
  static constexpr int kGlyphAdvance = 6;

  Canvas(int width_px, int height_px, Rgb background = {255, 255, 255});

  int width() const { return image_.width; }
  int height() const { return image_.height; }
  Rgb pixel(int x, int y) const;
  /// Writes one pixel; outside the canvas it is ignored.
  void set_pixel(int x, int y, Rgb color);
  /// Mixes `color` over the pixel with weight `coverage` (clamped to 0..1).
  void blend_pixel(int x, int y, Rgb color, double coverage);
  /// Fills [x0, x1) × [y0, y1), clipped to the canvas.
  void fill_rect(int x0, int y0, int x1, int y1, Rgb color);

  /// A segment `width_px` wide with round caps, anti-aliased (coverage from the distance of
  /// each pixel centre to the segment). Endpoints in pixel coordinates.
  void draw_line(Vec2 a, Vec2 b, double width_px, Rgb color);
  /// The same, touching only pixel rows [row_begin, row_end). Drawing a picture band by band
  /// with the same calls in the same order gives the same pixels as drawing it whole, so bands
  /// may be drawn in parallel.
  void draw_line(Vec2 a, Vec2 b, double width_px, Rgb color, int row_begin, int row_end);
  /// Consecutive segments; joints are drawn once (no double blending where segments meet).
  void draw_polyline(std::span<const Vec2> points, double width_px, Rgb color, bool closed = false);
  /// Fills the rings with the even-odd rule (so holes given as further rings stay empty),
  /// anti-aliased by exact horizontal coverage on 4 sub-scanlines per pixel row.
  void fill_polygon(std::span<const Polygon> rings, Rgb color);

  /// Draws `text` with its top-left corner at (x, y), each font pixel `scale` × `scale`.
  /// Glyphs: 0-9, A-Z (lower case is drawn as upper case), space and . , - + _ : / % ( ) = ;
  /// anything else is drawn as '?'.
  void draw_text(int x, int y, std::string_view text, Rgb color, int scale = 1);
  /// Width in pixels of `text` drawn at `scale` (no trailing spacing).
  static int text_width(std::string_view text, int scale = 1);

  const Image8& image() const { return image_; }
  /// Writes the canvas as an RGB PNG (atomically).
  void write_png(const std::filesystem::path& path) const;

 private:
  // Coverage of a shape per pixel, combined by max before blending once.
  void blend_coverage(const std::vector<float>& coverage, int x0, int y0, int w, int h, Rgb color);
  void accumulate_segment(std::vector<float>& coverage, int x0, int y0, int w, int h, Vec2 a,
                          Vec2 b, double half_width) const;

  Image8 image_;
};

}  // namespace vgrade::render
