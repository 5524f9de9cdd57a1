#pragma once
/// \file png_writer.hpp
/// 8-bit PNG images (gray, RGB, RGBA) for previews and image fields, via libpng.
///
/// Output is deterministic: the same pixels give the same bytes (fixed zlib level and
/// filter, no tIME or text chunks).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vgrade::render {

/// An 8-bit image, rows top to bottom, pixels left to right, channels interleaved.
struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 3;                  ///< 1 (gray), 3 (RGB) or 4 (RGBA)
  std::vector<std::uint8_t> pixels;  ///< width * height * channels bytes

  Image8() = default;
  Image8(int w, int h, int c)
      : width(w),
        height(h),
        channels(c),
        pixels(
            static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * static_cast<std::size_t>(c),
            0) {}
  std::uint8_t* at(int x, int y) {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
};

/// Encodes `image` as PNG bytes. Throws InputError (source "png") when the image is
/// inconsistent (size mismatch, bad channel count, empty, larger than 65535 px a side).
std::string encode_png(const Image8& image);

/// Writes `image` to `path` atomically (temp name, then rename).
void write_png(const std::filesystem::path& path, const Image8& image);

/// Decodes PNG bytes to 8 bits per channel: palette and low-bit gray are expanded, 16-bit is
/// reduced, and the channel count follows the file (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA).
/// Throws InputError naming `source` on a corrupt or truncated file.
Image8 decode_png(const std::string& bytes, const std::string& source = "png");

/// Reads a PNG file (see decode_png). Throws InputError naming the file.
Image8 read_png(const std::filesystem::path& path);

}  // namespace vgrade::render
