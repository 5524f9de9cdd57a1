// Object File Format (ASCII OFF).
#include "core/error.hpp"
#include "io/mesh_reader_impl.hpp"

namespace vgrade::io::detail {

Soup parse_off(const std::string& file, std::string_view text) {
  Soup soup;
  LineReader lines(text);
  auto next_token = [&](const char* what) {
    while (true) {
      const std::string_view t = lines.token();
      if (!t.empty()) return t;
      if (!lines.next())
        throw InputError(file, lines.where(), std::string("truncated OFF: missing ") + what);
    }
  };
  if (!lines.next()) throw InputError(file, "", "empty OFF file");
  const std::string_view magic = next_token("the OFF header");
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF" ||
      magic.find('4') != std::string_view::npos || magic.find('n') != std::string_view::npos) {
    throw InputError(file, lines.where(),
                     "not an OFF file (header '" + std::string(magic.substr(0, 20)) + "')");
  }
  std::string_view first = next_token("the vertex count");
  if (first == "BINARY") throw InputError(file, lines.where(), "binary OFF is not supported");
  const long long n_vertices = parse_integer(file, lines, first, "the vertex count");
  const long long n_faces =
      parse_integer(file, lines, next_token("the face count"), "the face count");
  parse_integer(file, lines, next_token("the edge count"), "the edge count");
  if (n_vertices < 0 || n_faces < 0 || n_vertices > 0xfffffffeLL)
    throw InputError(file, lines.where(), "negative or too large element counts");

  // A vertex line takes at least 6 bytes ("0 0 0\n"): never reserve more than the file can
  // hold, whatever the header announces (a count of 4e9 would ask for ~100 GB).
  soup.points.reserve(std::min(static_cast<std::size_t>(n_vertices), text.size() / 6 + 1));
  for (long long i = 0; i < n_vertices; ++i) {
    // One vertex per line; anything after x y z (normal, colour, texture) is ignored.
    do {
      if (!lines.next()) {
        throw InputError(file, lines.where(),
                         "truncated OFF: header announces " + std::to_string(n_vertices) +
                             " vertices, file ends after " + std::to_string(i));
      }
    } while (lines.blank());
    soup.points.push_back(parse_point(file, lines));
  }
  std::vector<std::uint32_t> corners;
  for (long long i = 0; i < n_faces; ++i) {
    do {
      if (!lines.next()) {
        throw InputError(file, lines.where(),
                         "truncated OFF: header announces " + std::to_string(n_faces) +
                             " faces, file ends after " + std::to_string(i));
      }
    } while (lines.blank());
    const long long n = parse_integer(file, lines, lines.token(), "a corner count");
    if (n < 0) throw InputError(file, lines.where(), "negative corner count");
    corners.clear();
    for (long long k = 0; k < n; ++k) {
      const std::string_view t = lines.token();
      if (t.empty()) throw InputError(file, lines.where(), "face has fewer indices than its count");
      const long long index = parse_integer(file, lines, t, "a vertex index");
      if (index < 0 || index >= n_vertices) {
        throw InputError(file, lines.where(),
                         "vertex index " + std::to_string(index) + " out of range (" +
                             std::to_string(n_vertices) + " vertices)");
      }
      corners.push_back(static_cast<std::uint32_t>(index));
    }
    soup.add_polygon(corners);  // a trailing face colour is ignored
  }
  return soup;
}

}  // namespace vgrade::io::detail
