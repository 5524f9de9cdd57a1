#pragma once
/// \file exr_io.hpp
/// Float OpenEXR images with any number of named channels and custom header attributes, used
/// to export field slices (one channel per parameter or distance, plus the plane's frame).
///
/// Pixel layout: row-major, row 0 at the top of the image (EXR's data window y grows
/// downwards), `width * height` floats per channel. Files are ZIP-compressed (lossless) and
/// written through a temporary name in the target folder, renamed into place on success.

#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "core/geometry.hpp"

namespace vgrade::io {

/// One named FLOAT channel, `width * height` values.
struct ExrChannel {
  std::string name;
  std::vector<float> values;
};

/// A custom header attribute value: int, double, string or 3-vector (stored as EXR int,
/// double, string and v3d).
using ExrAttribute = std::variant<int, double, std::string, Vec3>;
using ExrAttributes = std::map<std::string, ExrAttribute>;

/// What read_exr returns: the image size, channels in the order they were written, and the
/// custom attributes (the standard EXR header attributes are not listed).
struct ExrImage {
  int width = 0;
  int height = 0;
  std::vector<ExrChannel> channels;
  ExrAttributes attributes;

  /// The channel named `name`, or nullptr.
  const ExrChannel* find(const std::string& name) const;
};

/// Writes a float EXR. Throws InputError when sizes do not match, a channel name is empty or
/// repeated, an attribute name is a standard EXR attribute, or the file cannot be written
/// (the temporary is removed then).
void write_exr(const std::filesystem::path& path, int width, int height,
               const std::vector<ExrChannel>& channels, const ExrAttributes& attributes = {});

/// Reads an EXR written by write_exr (or any scanline/tiled EXR: every channel is converted
/// to float; attributes of other types than the four above are skipped). Throws InputError
/// naming the file when it is missing or not a valid EXR.
ExrImage read_exr(const std::filesystem::path& path);

}  // namespace vgrade::io
