#pragma once
/// \file gray_image.hpp
/// A grayscale raster read from a PNG, for image fields.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vgrade::fields {

/// Row-major gray levels in [0, 1]; row 0 is the top of the image.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<float> gray;

  float at(int x, int y) const { return gray[static_cast<std::size_t>(y) * width + x]; }
  /// Bilinear over pixel centres at continuous pixel coordinates (px, py), edges clamped.
  double bilinear(double px, double py) const;
};

/// The largest image read (pixels); larger ones are refused before decoding.
inline constexpr std::uint64_t kMaxImagePixels = 64ull << 20;

/// Reads any PNG (gray, RGB, palette, with or without alpha; alpha is ignored, colour is
/// converted to luminance) as 8-bit gray. Throws InputError(file, field_path, ...) on failure and
/// for an image over kMaxImagePixels.
GrayImage read_gray_png(const std::filesystem::path& file, const std::string& field_path);

}  // namespace vgrade::fields
